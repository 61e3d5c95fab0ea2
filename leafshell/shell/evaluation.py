"""What a ShellProblem evaluates at its current state: energies, the residual, the support reactions."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.runtime.compat import dolfinx
from leafshell.shell import fields

KINDS = ("stretching", "bending", "shear", "external")


class EvaluationMixin:
    """Assembled quantities of :class:`leafshell.shell.ShellProblem` (every method collective)."""

    def force_scale(self) -> float:
        """The problem's own force scale. Collective.

        Returns:
            The membrane stiffness integrated over the reference surface, int E h dS, divided by
            the mesh's bounding-box diagonal (force units). Absolute tolerances on the residual
            are relative to it, so they hold in any units.
        """
        stiffness = self.comm.allreduce(dolfinx.fem.assemble_scalar(self._scale_form))
        return abs(stiffness) / self._size()

    def elastic_energy(self) -> float:
        """The stored elastic energy at the current state. Collective.

        Returns:
            Stretching + bending + shear (no load work), force x length; never negative for a
            coercive discretisation.
        """
        self._weights.value[:] = 1.0
        self._weights.value[KINDS.index("external")] = 0.0
        try:
            return self.comm.allreduce(dolfinx.fem.assemble_scalar(self.split_form))
        finally:
            self._weights.value[:] = 1.0

    def point_work(self) -> float:
        """Work of the point forces at unit load factor (collective).

        Returns:
            sum of force . displacement over the point forces (force x length).
        """
        x = self.q.x.array
        return self.comm.allreduce(sum(f * x[d] for d, f in self._point_dofs))

    def add_point_forces(self, b):
        """Subtract load_factor * point forces from an assembled residual (owned entries).

        Args:
            b: PETSc vector of the residual, changed in place.
        """
        if self._point_dofs:
            lam = float(self.load_factor.value)
            arr = b.getArray()
            for d, f in self._point_dofs:
                arr[d] -= lam * f

    def assemble_residual(self, b=None):
        """Residual vector dE/dq at the current state, point forces included. Collective.

        Args:
            b: PETSc vector to assemble into (None: a new one).

        Returns:
            The vector (force units), Dirichlet rows not touched. The caller destroys it.
        """
        from leafshell.runtime.compat import petsc_vector

        b = petsc_vector(self.residual_form) if b is None else b
        with b.localForm() as bl:
            bl.set(0.0)
        dolfinx.fem.petsc.assemble_vector(b, self.residual_form)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        self.add_point_forces(b)
        return b

    def support_reactions(self) -> tuple[float, float]:
        """Reactions of the free-floating support at the current state. Collective.

        Returns:
            (max |reaction| at the support dofs, max |residual| over all dofs), both in force
            units. At a true equilibrium of a free body the first is at round-off level of the
            second's scale: the caller compares them.
        """
        b = self.assemble_residual()
        arr = b.getArray(readonly=True)
        n = len(arr)
        local = max([float(np.max(np.abs(arr[d[d < n]]))) for d in self.support_dofs if np.any(d < n)] or [0.0])
        scale = self.comm.allreduce(float(np.max(np.abs(arr))) if n else 0.0, op=MPI.MAX)
        b.destroy()
        return self.comm.allreduce(local, op=MPI.MAX), scale

    def energy(self) -> float:
        """Total potential energy at the current state (collective; ghosts must be up to date).

        Returns:
            Elastic energy minus load_factor times the work of the loads (force x length).
        """
        e = self.comm.allreduce(dolfinx.fem.assemble_scalar(self.energy_form))
        return e - float(self.load_factor.value) * self.point_work()

    def energies(self) -> dict:
        """The energy split by kind and region at the current state. Collective.

        Returns:
            {kind: {region: value, 'total': value}} (force x length), kinds stretching, bending,
            shear (naghdi only) and external (minus the work of the loads, point forces as
            region 'points'); regions named by ``region_names`` ('all' without cell tags), and
            'midvein' for a rod.
        """
        out = {}
        kinds = [k for k in KINDS if k != "shear" or self.model.has_shear]
        saved_chi = self._chi.x.array.copy()
        regions = [(r, tag, None) for r, tag in self._region_tags.items()] + [(r, None, r) for r in self._term_regions]
        try:
            for region, tag, term_region in regions:
                if term_region is None:
                    self._chi.x.array[:] = fields.indicator(self.mesh, self.cell_tags, tag).x.array
                else:
                    self._chi.x.array[:] = 0.0
                for name, c in self._term_regions.items():
                    c.value = 1.0 if name == term_region else 0.0
                for k in kinds:
                    self._weights.value[:] = 0.0
                    self._weights.value[KINDS.index(k)] = 1.0
                    val = self.comm.allreduce(dolfinx.fem.assemble_scalar(self.split_form))
                    part = out.setdefault(k, {})
                    part[region] = part.get(region, 0.0) + val
        finally:
            self._weights.value[:] = 1.0
            self._chi.x.array[:] = saved_chi
            for c in self._term_regions.values():
                c.value = 1.0
        if self._point_dofs:
            out["external"]["points"] = -float(self.load_factor.value) * self.point_work()
        for k in out:
            out[k]["total"] = sum(out[k].values())
        return out
