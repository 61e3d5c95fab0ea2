"""Where a ShellProblem is held and where its point forces act: a mixin of ShellProblem.

The Dirichlet conditions of the boundary conditions (leafshell.shell.conditions), the 3-2-1
pins of a free-floating body, the dofs of the point forces, and look-ups of mesh vertices.
The methods use the problem's mesh, comm, model, V, ctx, conditions, loads, facet_tags and
edge_mean.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from leafshell.runtime.compat import dolfinx
from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.loads import PointForce


class SupportsMixin:
    """Dirichlet conditions, free-floating pins, point-force dofs and vertex look-ups of a ShellProblem."""

    def _dirichlet(self):
        fdim = self.mesh.topology.dim - 1
        bcs = []
        zero = dolfinx.default_scalar_type(0.0)
        self.support_dofs = []
        for c in self.conditions:
            if isinstance(c, FreeFloating):
                bcs += self._rigid_mode_pins(c)
                continue
            facets = self.facet_tags.find(c.tag)
            if isinstance(c, (Clamped, SimplySupported)):
                comps = (0, 1, 2)
            elif isinstance(c, Symmetry):
                m = np.asarray(c.normal, dtype=float)
                axis = int(np.argmax(np.abs(m)))
                if not np.isclose(abs(m[axis]), np.linalg.norm(m)) or np.linalg.norm(m) == 0:
                    raise ValueError(f"symmetry plane normal {c.normal} must be a coordinate axis")
                comps = (axis,)
            elif isinstance(c, FixedComponents):
                comps = tuple(c.components)
            else:
                raise TypeError(f"unsupported condition {c!r}")
            subs = [self.model.displacement_subspace(self.V, i) for i in comps]
            subs += self.model.rotation_dirichlet(self.V, c, self.ctx, self.edge_mean)
            for S in subs:
                dofs = dolfinx.fem.locate_dofs_topological(S, fdim, facets)
                bcs.append(dolfinx.fem.dirichletbc(zero, dofs, S))
        return bcs

    def nearest_vertex(self, point):
        """The mesh vertex nearest to ``point``, the same on every rank (collective).

        Of vertices equally near (to 1e-9 relative: a symmetric mesh has such ties) the one with
        the smallest (x, y), so that neither round-off, the units nor the number of ranks decide.

        Args:
            point: (x, y) in the parameter plane (mesh length units).

        Returns:
            Coordinates (2,) of the vertex.
        """
        x = self.mesh.geometry.x[:, :2]
        d = np.hypot(x[:, 0] - point[0], x[:, 1] - point[1]) if len(x) else np.array([np.inf])
        nearest = self.comm.allreduce(float(d.min()), op=MPI.MIN)
        tie = 1e-9 * max(nearest, 1e-6 * self._size())
        candidates = [tuple(v) for v in x[d <= nearest + tie]]
        return np.array(min(c for part in self.comm.allgather(candidates) for c in part))

    def _size(self) -> float:
        """The mesh's bounding-box diagonal (collective; computed once)."""
        if not hasattr(self, "_mesh_size"):
            from leafshell.meshing.extent import mesh_size

            self._mesh_size = mesh_size(self.mesh)
        return self._mesh_size

    def vertex_entities(self, point):
        """Local vertex indices (owned or ghost) at ``point`` (to 1e-10 of the mesh's size).

        Collective on the first call of a problem (it measures the mesh).

        Args:
            point: (x, y) in the parameter plane (mesh length units).

        Returns:
            int32 array of this rank's vertices there, empty if none: the caller checks.
        """
        self.mesh.topology.create_connectivity(0, self.mesh.topology.dim)
        tol = 1e-10 * self._size()
        return dolfinx.mesh.locate_entities(self.mesh, 0, lambda x: np.hypot(x[0] - point[0], x[1] - point[1]) < tol)

    def _rigid_mode_pins(self, c):
        pins = [(c.origin, (0, 1, 2)), (c.axis_point, (1, 2)), (c.side_point, (2,))]
        pts = [self.nearest_vertex(p) for p, _ in pins]
        a, b, s = (np.asarray(p) for p in pts)
        cross = abs((b - a)[0] * (s - a)[1] - (b - a)[1] * (s - a)[0])
        if cross < 1e-12 * max(1.0, np.linalg.norm(b - a) * np.linalg.norm(s - a)) or np.allclose(a, b) or np.allclose(a, s):
            raise ValueError(f"free-floating support points {pts} must be three distinct, non-collinear vertices")
        bcs = []
        zero = dolfinx.default_scalar_type(0.0)
        for p, (_, comps) in zip(pts, pins):
            verts = self.vertex_entities(p)
            for i in comps:
                S = self.model.displacement_subspace(self.V, i)
                dofs = dolfinx.fem.locate_dofs_topological(S, 0, verts)
                bcs.append(dolfinx.fem.dirichletbc(zero, dofs, S))
                self.support_dofs.append(dofs)
        self.support_points = pts
        return bcs

    def _locate_point_forces(self):
        """(local dof, force component) pairs for point forces, on the rank owning each dof."""
        out = []
        size_local = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        for ld in (ld for ld in self.loads if isinstance(ld, PointForce)):
            p = np.asarray(ld.point, dtype=float)
            verts = self.vertex_entities(p)
            for i, f in enumerate(ld.force):
                dofs = dolfinx.fem.locate_dofs_topological(self.model.displacement_subspace(self.V, i), 0, verts)
                owned = dofs[dofs < size_local]
                if self.comm.allreduce(len(owned)) != 1:
                    raise ValueError(f"point force at {ld.point}: the point must be a mesh vertex")
                out += [(int(d), float(f)) for d in owned if f != 0.0]
        return out
