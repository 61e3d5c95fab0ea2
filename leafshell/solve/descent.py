"""Energy descent with a positive-definite model (Levenberg-Marquardt-shifted Newton).

Used to leave a saddle (an unstable equilibrium) for a nearby local minimum: Newton on an
indefinite Hessian is attracted back to the saddle; here each step solves
(H + sigma D) dx = -g, with D = diag(H) and sigma raised until the shifted matrix is
positive definite (checked by its inertia), then takes a backtracking (Armijo) line search
on the energy, so the energy decreases monotonically. sigma shrinks after good steps. The
result is only a starting point: the caller must polish it with Newton and check it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from leafshell.compat import dolfinx, function_vector
from leafshell.solve.direct import mumps_ksp
from leafshell.solve.stability import factor_inertia


@dataclass
class DescentResult:
    iterations: int
    energy: float
    gradient_norm: float
    sigma: float
    converged: bool


def _gradient(problem, b):
    problem.assemble_residual(b)
    dolfinx.fem.petsc.set_bc(b, problem.bcs, function_vector(problem.q), -1.0)  # zero on Dirichlet dofs
    return b


# A bolder start (1e-4, 0.1) saves a third of the iterations on a leaf past two folds, but
# its first, almost-Newton steps can leap into another basin (a seeded S-curl rolled into a
# C): the small first steps follow the energy downhill from where the state is.
SIGMA0 = 1e-2  # first shift, relative to diag(H)
SHRINK = 0.25  # sigma *= SHRINK after a full (alpha = 1) step, *= 2 after a shortened one


def minimize(problem, hessian, *, max_it=200, rtol=1e-6, sigma0=SIGMA0, shrink=SHRINK, report=None) -> DescentResult:
    """Decrease the energy of ``problem`` from its current state (collective).

    Stops when |g| <= rtol |g_0| with sigma below 1e-8, or after max_it iterations."""
    q = problem.q
    x = function_vector(q)
    b = x.duplicate()
    dx = x.duplicate()
    ksp = mumps_ksp(problem.comm, "cholesky")
    sigma = sigma0
    energy = problem.energy()
    g0 = _gradient(problem, b).norm()
    gnorm = g0
    it = 0
    shifted = None  # one matrix for every shift, so MUMPS reuses its symbolic analysis
    for it in range(1, max_it + 1):
        A = hessian.assemble()
        d = A.getDiagonal()
        d.abs()
        while True:  # shift until positive definite
            if shifted is None:
                shifted = A.copy()
            else:
                A.copy(shifted, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
            shifted.setDiagonal(_axpy_copy(A.getDiagonal(), sigma, d), addv=PETSc.InsertMode.INSERT_VALUES)
            if factor_inertia(ksp, shifted).stable:
                break
            sigma = max(10.0 * sigma, 1e-6)
        _gradient(problem, b)
        b.scale(-1.0)
        ksp.solve(b, dx)
        slope = -b.dot(dx)  # g . dx < 0
        q0 = q.x.array.copy()
        alpha, accepted = 1.0, False
        for _ in range(30):
            q.x.array[:] = q0
            x.axpy(alpha, dx)
            q.x.scatter_forward()
            e_new = problem.energy()
            if np.isfinite(e_new) and e_new <= energy + 1e-4 * alpha * slope:
                accepted = True
                break
            alpha *= 0.5
        d.destroy()
        if not accepted:
            q.x.array[:] = q0
            q.x.scatter_forward()
            sigma *= 10.0
            continue
        energy = e_new
        sigma = sigma * shrink if alpha == 1.0 else sigma * 2.0
        gnorm = _gradient(problem, b).norm()
        if report:
            report(it, energy, gnorm, sigma, alpha)
        if gnorm <= rtol * g0 and sigma < 1e-8:
            break
    for obj in (b, dx, ksp, shifted):
        if obj is not None:
            obj.destroy()
    return DescentResult(it, energy, gnorm, sigma, bool(gnorm <= rtol * max(g0, 1e-300)))


def _axpy_copy(y, a, x):
    """y + a x (y is modified and returned)."""
    y.axpy(a, x)
    return y
