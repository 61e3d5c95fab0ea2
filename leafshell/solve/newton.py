"""Newton's method for a ShellProblem with PETSc SNES, the energy as objective, MUMPS.

Options live under a prefix (default ``leafshell_``): any ``-leafshell_snes_*``,
``-leafshell_ksp_*``, ``-leafshell_pc_*`` or ``-leafshell_mat_mumps_*`` option given on the
command line or in PETSc.Options() overrides the defaults set here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from leafshell.compat import apply_dirichlet, dolfinx, function_vector, petsc_matrix, petsc_vector

_PLACED = {}  # options-database entries put there by a NewtonSolver: {key: value as placed}

UNLIMITED_DIVERGENCE = 1e30  # a divergence tolerance that never triggers (every PETSc version)

# An update whose 2-norm is below this fraction of the mesh's size changes no coordinate
# beyond round-off: the state is converged however large the round-off residual is (a
# state at 0 has |dx| <= stol |x| never, and stiff problems' round-off can exceed atol)
ROUNDOFF_STEP = 1e-12

DEFAULTS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",  # full Newton steps; bt/cp (which see the objective) via options
    "snes_rtol": 1e-9,
    "snes_atol": 1e-10,
    "snes_stol": 1e-9,  # |dx| <= stol |x|: with quadratic convergence the error is then ~1e-18 |x|
    "snes_max_it": 40,
    "snes_divergence_tolerance": UNLIMITED_DIVERGENCE,  # off: overshooting first iterates are normal on shells
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
    "mat_mumps_icntl_7": 5,  # METIS ordering (fastest here, see benchmarks)
    "mat_mumps_icntl_14": 80,
    "mat_mumps_icntl_24": 1,  # null-pivot detection (also needed for the inertia)
}


def _mesh_size(mesh) -> float:
    """Diagonal of the mesh's bounding box (mesh units; collective)."""
    from mpi4py import MPI

    x = mesh.geometry.x
    lo = x.min(axis=0) if len(x) else np.full(x.shape[1], np.inf)
    hi = x.max(axis=0) if len(x) else np.full(x.shape[1], -np.inf)
    mesh.comm.Allreduce(MPI.IN_PLACE, lo, op=MPI.MIN)
    mesh.comm.Allreduce(MPI.IN_PLACE, hi, op=MPI.MAX)
    return float(np.linalg.norm(hi - lo))


class NotConverged(RuntimeError):
    """A Newton solve that did not converge; .result holds the details."""

    def __init__(self, result):
        super().__init__(f"Newton did not converge: {result.reason_name} after {result.iterations} iterations "
                         f"(residual {result.residual:.3e})")
        self.result = result


@dataclass
class NewtonResult:
    """Outcome of one solve. The caller must check ``converged`` (or use solve(check=True))."""

    converged: bool
    reason: int
    reason_name: str
    iterations: int
    residual: float
    linear_solves: int


_REASONS = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int) and not k.startswith("_")}


class NewtonSolver:
    """SNES Newton on ``problem`` (a ShellProblem). options: overrides of DEFAULTS (PETSc names
    without the prefix); command-line options under ``prefix`` win over both.

    max_update: if given, every Newton update is scaled down so that its largest entry is at
    most max_update (in the units of the unknowns: mm for displacements): a step-length limit
    that keeps Newton from leaping across the energy landscape from a poor predictor, where
    the linearisation means nothing; near the solution updates are small and untouched, so
    convergence stays quadratic.

    Convergence as PETSc's default test (|R| < atol; |R| <= rtol |R_0|; |dx| < stol |x|;
    divergence tolerance), and also when |dx| <= ROUNDOFF_STEP times the mesh's size (an
    update at the round-off of the coordinates; reported as CONVERGED_SNORM_RELATIVE)."""

    def __init__(self, problem, *, prefix: str = "leafshell_", options: dict | None = None,
                 max_update: float | None = None):
        self.problem = problem
        self.max_update = max_update
        self.limited_updates = 0
        self.prefix = prefix
        self.b = petsc_vector(problem.residual_form)
        self.A = petsc_matrix(problem.jacobian_form)
        self.x = function_vector(problem.q).duplicate()
        self.snes = PETSc.SNES().create(problem.comm)
        self.snes.setOptionsPrefix(prefix)
        self._set_options({**DEFAULTS, **(options or {})})
        self.snes.setFunction(self._residual, self.b)
        self.snes.setJacobian(self._jacobian, self.A)
        self.snes.setObjective(self._objective)
        self.roundoff_step = ROUNDOFF_STEP * _mesh_size(problem.mesh)
        self.snes.setConvergenceTest(self._converged)
        if max_update is not None:
            if not max_update > 0:
                raise ValueError(f"max_update must be positive, got {max_update!r}")
            self.snes.setLineSearchPreCheck(self._limit_update)
        self.snes.setFromOptions()
        self.snes.getKSP().setFromOptions()
        self.snes.getKSP().getPC().setFromOptions()
        for k in self._ours:  # this solver's SNES settings must not leak into the next one's
            if k.startswith("snes_"):  # (factor options stay: MUMPS reads them at factorisation)
                PETSc.Options().delValue(self.prefix + k)
                _PLACED.pop(self.prefix + k, None)
        self.assembly_count = 0

    def _set_options(self, opts):
        """Put opts into the options database where the user has not set them (remembered in
        self._ours; the SNES ones are removed again once the solver has read them). An entry
        an earlier solver placed (and nobody changed since) is not the user's: it is replaced."""
        db = PETSc.Options()
        self._ours = []
        for k, v in opts.items():
            key = self.prefix + k
            if db.hasName(key) and _PLACED.get(key) != db.getString(key):
                continue  # the user's
            db[key] = v
            _PLACED[key] = db.getString(key)
            self._ours.append(k)

    # SNES callbacks ---------------------------------------------------------
    def _converged(self, snes, it, norms):
        """PETSc's default convergence test (SNESConvergedDefault) plus the round-off step."""
        xnorm, ynorm, fnorm = norms
        rtol, atol, stol, max_it = snes.getTolerances()
        reason = PETSc.SNES.ConvergedReason
        if it == 0:
            self._fnorm0 = fnorm
        if not math.isfinite(fnorm):
            return reason.DIVERGED_FNORM_NAN
        if fnorm < atol:
            return reason.CONVERGED_FNORM_ABS
        if it > 0:
            if fnorm <= rtol * self._fnorm0:
                return reason.CONVERGED_FNORM_RELATIVE
            if ynorm < stol * xnorm or ynorm <= self.roundoff_step:
                return reason.CONVERGED_SNORM_RELATIVE
            dtol = snes.getDivergenceTolerance()
            if 0 < dtol < UNLIMITED_DIVERGENCE and fnorm > dtol * self._fnorm0:
                return reason.DIVERGED_DTOL
        return reason.DIVERGED_MAX_IT if it >= max_it else reason.ITERATING

    def _update(self, x):
        u = self.problem.q
        x.copy(function_vector(u))
        u.x.scatter_forward()

    def _limit_update(self, x, y):
        """Line-search pre-check: scale the update y (collective)."""
        size = y.norm(PETSc.NormType.INFINITY)
        if size > self.max_update:
            y.scale(self.max_update / size)
            self.limited_updates += 1

    def _objective(self, snes, x):
        self._update(x)
        return self.problem.energy()

    def _residual(self, snes, x, b):
        self._update(x)
        with b.localForm() as bl:
            bl.set(0.0)
        dolfinx.fem.petsc.assemble_vector(b, self.problem.residual_form)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        self.problem.add_point_forces(b)
        dolfinx.fem.petsc.set_bc(b, self.problem.bcs, x, -1.0)

    def _jacobian(self, snes, x, A, P):
        self._update(x)
        A.zeroEntries()
        dolfinx.fem.petsc.assemble_matrix(A, self.problem.jacobian_form, bcs=self.problem.bcs)
        A.assemble()
        self.assembly_count += 1

    # ------------------------------------------------------------------------
    def solve(self, *, check: bool = True, divergence_test: bool = True) -> NewtonResult:
        """Solve from the current state problem.q. Dirichlet values are imposed on the initial
        guess. divergence_test=False switches SNES's divergence tolerance off for this solve.
        Raises NotConverged when check and SNES did not converge (the state is then whatever
        the last iterate was: the caller must restore it if needed)."""
        q = self.problem.q
        apply_dirichlet(q.x.array, self.problem.bcs)
        q.x.scatter_forward()
        function_vector(q).copy(self.x)
        dtol = self.snes.getDivergenceTolerance()
        if not divergence_test:
            self.snes.setDivergenceTolerance(UNLIMITED_DIVERGENCE)
        try:
            self.snes.solve(None, self.x)
        finally:
            self.snes.setDivergenceTolerance(dtol)
        self._update(self.x)
        reason = self.snes.getConvergedReason()
        res = NewtonResult(
            converged=reason > 0,
            reason=int(reason),
            reason_name=_REASONS.get(reason, str(reason)),
            iterations=self.snes.getIterationNumber(),
            residual=float(self.snes.getFunctionNorm()),
            linear_solves=self.snes.getLinearSolveIterations(),
        )
        if check and not res.converged:
            raise NotConverged(res)
        return res

    def destroy(self):
        for obj in (self.snes, self.A, self.b, self.x):
            obj.destroy()
