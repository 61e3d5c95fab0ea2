"""Newton's method for a ShellProblem with PETSc SNES, the energy as objective, one LDL^T factor.

Every linear solve goes through the problem's Hessian (leafshell.solve.stability): its MUMPS
LDL^T factorisation is both Newton's solver and the stability check of the converged state.
Every Newton iteration assembles and factors (exact Newton): Newton-Krylov preconditioned by
the factor of an earlier state cost more in Jacobian actions than the factorisations it saved
on the default leaf and on the semi-cylinder (docs/performance.md).
Options live under a prefix (default ``leafshell_``): any ``-leafshell_snes_*`` or
``-leafshell_ksp_*`` option given on the command line or in PETSc.Options() overrides the
defaults set here; the factorisation's options are the Hessian's (``-leafshell_hessian_*``).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

from petsc4py import PETSc

from leafshell.meshing.extent import mesh_size
from leafshell.runtime.compat import apply_dirichlet, dolfinx, function_vector, petsc_vector
from leafshell.solve.direct import place_defaults, remove_placed

UNLIMITED_DIVERGENCE = 1e30  # a divergence tolerance that never triggers (every PETSc version)

# An update whose 2-norm is below this fraction of the mesh's size changes no coordinate
# beyond round-off: the state is converged however large the round-off residual is (a
# state at 0 has |dx| <= stol |x| never, and stiff problems' round-off can exceed atol)
ROUNDOFF_STEP = 1e-12

# The absolute residual tolerance, relative to the problem's force scale (ShellProblem.
# force_scale: int E h dS over the mesh size): a residual at this level is round-off of the
# membrane forces in any units (an absolute 1e-10 "converged" an E = 1 shell after one step)
ATOL_REL = 1e-15

DEFAULTS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",  # full Newton steps; bt/cp (which see the objective) via options
    "snes_rtol": 1e-9,
    "snes_stol": 1e-9,  # |dx| <= stol |x|: with quadratic convergence the error is then ~1e-18 |x|
    "snes_max_it": 40,
    "snes_divergence_tolerance": UNLIMITED_DIVERGENCE,  # off: overshooting first iterates are normal on shells
}


def _weak(method):
    """``method`` (a bound method) as a callback that holds its object weakly.

    A SNES keeps its callbacks in PETSc's C object, out of Python's garbage collector's
    sight: a strong bound method there makes solver -> SNES -> callback -> solver a cycle
    that is never freed, and with it the problem, its mesh and the MPI communicators dolfinx
    holds for them (enough solvers in one process exhaust MPI's communicators)."""
    ref = weakref.WeakMethod(method)

    def call(*args, **kwargs):
        target = ref()
        if target is None:
            raise RuntimeError("a SNES callback outlived its NewtonSolver")
        return target(*args, **kwargs)

    return call


class NotConverged(RuntimeError):
    """A Newton solve that did not converge.

    Args:
        result: its NewtonResult (as ``.result``: reason, iterations, residual).
    """

    def __init__(self, result):
        super().__init__(f"Newton did not converge: {result.reason_name} after {result.iterations} iterations "
                         f"(residual {result.residual:.3e})")
        self.result = result


@dataclass
class NewtonResult:
    """Outcome of one solve. The caller must check ``converged`` (or use solve(check=True)).

    Attributes:
        converged: SNES converged (reason > 0).
        reason: PETSc's SNES converged reason.
        reason_name: its name ("DIVERGED_STALLED" for the stall test).
        iterations: Newton iterations of this solve.
        residual: the final residual's 2-norm (force units).
        linear_solves: linear (Krylov) iterations, one per Newton iteration here.
    """

    converged: bool
    reason: int
    reason_name: str
    iterations: int
    residual: float
    linear_solves: int


_REASONS = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int) and not k.startswith("_")}


class _FactorPC:
    """PETSc python PC: apply the Hessian's current LDL^T factor."""

    def __init__(self, hessian):
        self.hessian = hessian

    def apply(self, pc, x, y):
        self.hessian.solve(x, y)


class NewtonSolver:
    """SNES Newton on a ShellProblem, every iteration a new LDL^T factorisation of its Hessian.

    Args:
        problem: the ShellProblem; its state problem.q is the unknown.
        hessian: a leafshell.solve.stability.Hessian of the same problem (a private one if
            None): its factor solves every Newton iteration.
        prefix: PETSc options prefix; command-line options under it win over ``options``.
        options: overrides of DEFAULTS (PETSc names without the prefix).
        max_update: if given, every Newton update is scaled down so that its largest entry is
            at most max_update (units of the unknowns: mm for displacements): a step-length
            limit that keeps Newton from leaping across the energy landscape from a poor
            predictor; near the solution updates are small and untouched, so convergence
            stays quadratic.
        stall: if given (an int >= 1), see below.

    Raises:
        ValueError: for a stall or max_update that is not positive, or a line search that
            sees the objective on a problem with multipliers.

    Convergence as PETSc's default test (|R| < atol; |R| <= rtol |R_0|; |dx| < stol |x|;
    divergence tolerance) with atol = ATOL_REL times the problem's force scale unless
    snes_atol is given, and also when |dx| <= ROUNDOFF_STEP times the mesh's size (an update at
    the round-off of the coordinates; reported as CONVERGED_SNORM_RELATIVE). A non-finite
    residual ends the solve as DIVERGED_FNORM_NAN. stall: if given (an int >= 1), the solve
    fails (DIVERGED_STALLED) once that many iterations in a row brought no residual below the
    smallest one before them: past a fold of the path there is no equilibrium nearby and the
    residual bounces at 1e-5..1e-2 until the iteration cap (docs/performance.md); off with
    divergence_test=False, like the divergence tolerance."""

    def __init__(self, problem, *, hessian=None, prefix: str = "leafshell_", options: dict | None = None,
                 max_update: float | None = None, stall: int | None = None):
        from leafshell.solve.stability import Hessian

        self.problem = problem
        self.hessian = hessian if hessian is not None else Hessian(problem)
        self.max_update = max_update
        if stall is not None and not (isinstance(stall, int) and stall >= 1):
            raise ValueError(f"stall must be a positive number of iterations, got {stall!r}")
        self.stall = stall
        self.stalled = False  # the last solve ended by the stall test (per-solve state: see solve)
        self.limited_updates = 0
        self.prefix = prefix
        self.b = petsc_vector(problem.residual_form)
        self.x = function_vector(problem.q).duplicate()
        self.snes = PETSc.SNES().create(problem.comm)
        self.snes.setOptionsPrefix(prefix)
        opts = {**DEFAULTS, **(options or {})}
        if getattr(problem, "multipliers", 0) and opts.get("snes_linesearch_type") not in ("basic", None):
            raise ValueError(f"snes_linesearch_type {opts['snes_linesearch_type']!r} sees the objective, which for a "
                             "state with multipliers is a Lagrangian (a saddle), not an energy: use basic")
        if "snes_atol" not in opts:
            opts["snes_atol"] = ATOL_REL * problem.force_scale()
        ours = place_defaults(prefix, opts)
        self.snes.setFunction(_weak(self._residual), self.b)
        self.J = self.hessian.A
        self.snes.setJacobian(_weak(self._jacobian), self.J, self.J)
        self.snes.setObjective(_weak(self._objective))
        self.roundoff_step = ROUNDOFF_STEP * mesh_size(problem.mesh)
        self.snes.setConvergenceTest(_weak(self._converged))
        if max_update is not None:
            if not max_update > 0:
                raise ValueError(f"max_update must be positive, got {max_update!r}")
            self.snes.setLineSearchPreCheck(_weak(self._limit_update))
        ksp = self.snes.getKSP()
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("python")
        pc.setPythonContext(_FactorPC(self.hessian))
        self.snes.setFromOptions()
        ksp.setFromOptions()
        # this solver's SNES settings must not leak into the next one's
        remove_placed(prefix, ours)
        self._fnorm0 = None
        self.iterations_total = 0  # Newton iterations over every solve

    # SNES callbacks ---------------------------------------------------------
    def _converged(self, snes, it, norms):
        """PETSc's default convergence test (SNESConvergedDefault) plus the round-off step."""
        xnorm, ynorm, fnorm = norms
        rtol, atol, stol, max_it = snes.getTolerances()
        reason = PETSc.SNES.ConvergedReason
        if it == 0 and self._fnorm0 is None:
            self._fnorm0 = fnorm
        if self._fmin is None or fnorm < self._fmin:
            self._fmin, self._it_fmin = fnorm, it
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
            if self._stall_on and it - self._it_fmin >= self.stall:
                self.stalled = True
                return reason.DIVERGED_MAX_IT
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

    def _jacobian(self, snes, x, J, P):
        self._update(x)
        self.hessian.factor()  # assembles and factors this iterate's Hessian

    # ------------------------------------------------------------------------
    def solve(self, *, check: bool = True, divergence_test: bool = True) -> NewtonResult:
        """Solve from the current state problem.q (Dirichlet values imposed on it first); collective.

        Args:
            check: raise NotConverged if SNES did not converge.
            divergence_test: False switches the divergence tolerance and the stall test off
                for this solve (e.g. a polish from a descent's tiny residual).

        Returns:
            The NewtonResult; problem.q holds the last iterate. With check=False the caller
            must check ``converged``.

        Raises:
            NotConverged: when check and SNES did not converge (the state is then the last
                iterate: the caller must restore it if needed).
        """
        q = self.problem.q
        apply_dirichlet(q.x.array, self.problem.bcs)
        q.x.scatter_forward()
        function_vector(q).copy(self.x)
        dtol = self.snes.getDivergenceTolerance()
        if not divergence_test:
            self.snes.setDivergenceTolerance(UNLIMITED_DIVERGENCE)
        self._stall_on = self.stall is not None and divergence_test
        self.stalled = False
        self._fmin = self._it_fmin = self._fnorm0 = None
        try:
            self.snes.solve(None, self.x)
            its = self.snes.getIterationNumber()
            linear = self.snes.getLinearSolveIterations()
            reason = self.snes.getConvergedReason()
        finally:
            self.snes.setDivergenceTolerance(dtol)
        self._update(self.x)
        self.iterations_total += its
        res = NewtonResult(
            converged=reason > 0,
            reason=int(reason),
            reason_name="DIVERGED_STALLED" if self.stalled else _REASONS.get(reason, str(reason)),
            iterations=its,
            residual=float(self.snes.getFunctionNorm()),
            linear_solves=linear,
        )
        if check and not res.converged:
            raise NotConverged(res)
        return res

    def destroy(self):
        """Free the SNES and its vectors (collective); the Hessian is the caller's."""
        for obj in (self.snes, self.b, self.x):
            obj.destroy()
