"""Energy descent with a positive-definite model (Levenberg-Marquardt-shifted Newton).

Used to leave a saddle (an unstable equilibrium) for a nearby local minimum: Newton on an
indefinite Hessian is attracted back to the saddle; here each step solves
(H + sigma D) dx = -g, with D = diag(H) and sigma raised until the shifted matrix is
positive definite (checked by its inertia), then takes a backtracking (Armijo) line search
on the energy, so the energy decreases monotonically. sigma shrinks after good steps. An
energy, gradient or Hessian that is not finite ends the descent (never a step taken). Every
step factors its own state's shifted Hessian: reusing an earlier state's factor as the model
(any positive-definite one gives a descent direction) saved a quarter of the factorisations
on a coarse leaf's branch switch but crept, and on the thin Fig. 6 leaf never left the
saddle's basin. With multipliers (leafshell.solve.saddle) they are set to their optimum before
every energy, so the descent is that of the displacement's energy. The result is only a
starting point: the caller must polish it with Newton and check it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from leafshell.runtime.compat import dolfinx, function_vector


@dataclass
class DescentResult:
    """Outcome of minimize; the caller must polish the state with Newton and check it.

    Attributes:
        iterations: the descent iterations taken.
        energy: the energy at the final state.
        gradient_norm: the final gradient's 2-norm (force units).
        sigma: the shift reached (relative to diag(H)).
        converged: everything finite and |g| <= rtol |g_0|.
        factorisations: the iterations that sought a positive-definite shift (one count each,
            however many shifts it factored).
    """

    iterations: int
    energy: float
    gradient_norm: float
    sigma: float
    converged: bool
    factorisations: int = 0


def _gradient(problem, b):
    problem.assemble_residual(b)
    dolfinx.fem.petsc.set_bc(b, problem.bcs, function_vector(problem.q), -1.0)  # zero on Dirichlet dofs
    return b


# A bolder start (1e-4, 0.1) saves a third of the iterations on a leaf past two folds, but
# its first, almost-Newton steps can leap into another basin (a seeded S-curl rolled into a
# C): the small first steps follow the energy downhill from where the state is.
SIGMA0 = 1e-2  # first shift, relative to diag(H)
SHRINK = 0.25  # sigma *= SHRINK after a full (alpha = 1) step, *= 2 after a shortened one
SIGMA_MAX = 1e12  # a shift this large that still leaves H + sigma D indefinite ends the descent


def _shift_until_definite(hessian, sigma):
    """Factor H + sigma |diag H| at the current state, raising sigma until it is positive
    definite. Returns (sigma, d) or (None, None) when H is not finite or no shift helps."""
    A = hessian.assemble()
    d = A.getDiagonal()
    d.abs()
    if not math.isfinite(d.norm(PETSc.NormType.INFINITY)):
        d.destroy()
        return None, None
    while not hessian.shifted_inertia(sigma, d).stable:
        sigma = max(10.0 * sigma, 1e-6)
        if sigma > SIGMA_MAX:  # diag(H) has zeros where H is not positive: no shift helps
            d.destroy()
            return None, None
    return sigma, d


def _line_search(problem, hessian, x, dx, energy, slope):
    """Backtracking (Armijo) along dx from the current state (x: its PETSc vector): returns
    (alpha, energy there) with the state moved by alpha dx, or (None, None) with the state
    restored when 30 halvings found no sufficient decrease (collective)."""
    q = problem.q
    q0 = q.x.array.copy()
    alpha = 1.0
    for _ in range(30):
        q.x.array[:] = q0
        x.axpy(alpha, dx)
        q.x.scatter_forward()
        hessian.relax_multipliers()
        e_new = problem.energy()
        if np.isfinite(e_new) and e_new <= energy + 1e-4 * alpha * slope:
            return alpha, e_new
        alpha *= 0.5
    q.x.array[:] = q0
    q.x.scatter_forward()
    return None, None


def minimize(problem, hessian, *, max_it=200, rtol=1e-6, sigma0=SIGMA0, shrink=SHRINK, report=None) -> DescentResult:
    """Decrease the energy of ``problem`` from its current state (collective). ``hessian``: the
    problem's leafshell.solve.stability.Hessian (its shifted factorisation keeps one
    symbolic analysis for every shift and every call).

    Stops when |g| <= rtol |g_0| with sigma below 1e-8, or after max_it iterations, or when
    the energy, the gradient or the Hessian is not finite (converged False)."""
    q = problem.q
    x = function_vector(q)
    b = x.duplicate()
    dx = x.duplicate()
    sigma = sigma0
    hessian.relax_multipliers()  # (a saddle point) the energy of the displacement, not a Lagrangian
    energy = problem.energy()
    g0 = _gradient(problem, b).norm()
    gnorm = g0
    it = factorisations = 0
    finite = math.isfinite(energy) and math.isfinite(g0)
    for it in range(1, max_it + 1):
        if not finite:
            break
        sigma, d = _shift_until_definite(hessian, sigma)
        factorisations += 1
        if sigma is None:
            finite = False
            break
        _gradient(problem, b)
        b.scale(-1.0)
        hessian.solve_shifted(b, dx)
        alpha, e_new = _line_search(problem, hessian, x, dx, energy, slope=-b.dot(dx))  # g . dx < 0
        d.destroy()
        if alpha is None:
            sigma *= 10.0
            continue
        energy = e_new
        sigma = sigma * shrink if alpha == 1.0 else sigma * 2.0
        gnorm = _gradient(problem, b).norm()
        if not math.isfinite(gnorm):
            finite = False
            break
        if report:
            report(it, energy, gnorm, sigma, alpha)
        if gnorm <= rtol * g0 and sigma < 1e-8:
            break
    for obj in (b, dx):
        obj.destroy()
    return DescentResult(it, energy, gnorm, sigma, bool(finite and gnorm <= rtol * max(g0, 1e-300)), factorisations)
