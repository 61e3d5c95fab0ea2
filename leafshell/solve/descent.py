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
saddle's basin. With negative_curvature (descent_method = curvature) the descent also finds
the Hessian's most negative direction v (SLEPc, with the Hessian's own factor: one more
factorisation, at the first iterate and where the shift had to be raised); there the step is
the curvilinear x + a^2 dx + a tau v (More and Sorensen's negative-curvature search,
g . v <= 0, |v|_D = tau max(|dx|_D, |x|_D / 100), tau from 0.1 doubled after full steps up to
10 and halved after cut ones). With multipliers (leafshell.solve.saddle) they are set to their optimum before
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


def _line_search(problem, hessian, x, dx, energy, slope, v=None):
    """Backtracking (Armijo) along dx from the current state (x: its PETSc vector): returns
    (alpha, energy there) with the state moved by alpha dx, or (None, None) with the state
    restored when 30 halvings found no sufficient decrease (collective). With ``v`` the path
    is Moré and Sorensen's curvilinear x + alpha^2 dx + alpha v, ``slope`` the decrease
    g . dx + v^T H v / 2 < 0 and the test alpha^2 slope."""
    q = problem.q
    q0 = q.x.array.copy()
    alpha = 1.0
    for _ in range(30):
        q.x.array[:] = q0
        t = alpha if v is None else alpha * alpha
        x.axpy(t, dx)
        if v is not None:
            x.axpy(alpha, v)
        q.x.scatter_forward()
        hessian.relax_multipliers()
        e_new = problem.energy()
        if np.isfinite(e_new) and e_new <= energy + 1e-4 * t * slope:
            return alpha, e_new
        alpha *= 0.5
    q.x.array[:] = q0
    q.x.scatter_forward()
    return None, None


def _negative_direction(hessian, d, x, dx, minus_g):
    """The Hessian's most negative eigenvector (its inertia and SLEPc's shift-invert with its own
    factor: one factorisation; with multipliers the energy's, leafshell.solve.saddle), oriented
    downhill (minus_g: -g; g . v <= 0) and scaled to |v|_D = max(|dx|_D, |x|_D / 100) on the
    displacement (a length also at a saddle, where dx vanishes), with its curvature
    lambda |v|^2; (None, 0.0) when H has no negative direction (collective)."""
    inertia = hessian.inertia()
    if inertia.negative == 0:
        return None, 0.0
    value, mode = hessian.lowest_modes(1, assemble=False, tol=1e-6, n_negative=inertia.negative)[0]
    if not value < 0.0:
        return None, 0.0
    v, w, dm = dx.duplicate(), dx.duplicate(), d.copy()
    try:
        if hessian.multipliers:
            dm.pointwiseMult(dm, hessian.multiplier_mask())
        v.array[:] = mode[: v.getLocalSize()]
        sizes = []
        for y in (v, dx, x):
            w.pointwiseMult(dm, y)
            sizes.append(y.dot(w))
        vdv, length = sizes[0], max(sizes[1], 1e-4 * sizes[2])
        if not vdv > 0.0:
            v.destroy()
            return None, 0.0
        v.copy(w)
        if hessian.multipliers:
            w.pointwiseMult(w, hessian.multiplier_mask())
        scale = math.sqrt(length / vdv) * (-1.0 if v.dot(minus_g) < 0.0 else 1.0)
        v.scale(scale)
        return v, value * w.dot(w) * scale * scale
    finally:
        w.destroy()
        dm.destroy()


def _step(problem, hessian, x, b, dx, d, energy, tau):
    """One step along dx (b = -g): the curvilinear one when tau is set and H has a negative
    direction, else the line search. Returns (alpha, energy, curvilinear)."""
    if tau is not None:
        v, vhv = _negative_direction(hessian, d, x, dx, b)
        if v is not None:
            v.scale(tau)
            alpha, e_new = _line_search(problem, hessian, x, dx, energy, -b.dot(dx) + 0.5 * vhv * tau * tau, v)
            v.destroy()
            return alpha, e_new, True
    alpha, e_new = _line_search(problem, hessian, x, dx, energy, slope=-b.dot(dx))  # g . dx < 0
    return alpha, e_new, False


def minimize(problem, hessian, *, max_it=200, rtol=1e-6, sigma0=SIGMA0, shrink=SHRINK, report=None,
             negative_curvature=False) -> DescentResult:
    """Decrease the energy of ``problem`` from its current state (collective). ``hessian``: the
    problem's leafshell.solve.stability.Hessian (its shifted factorisation keeps one
    symbolic analysis for every shift and every call). negative_curvature: take curvilinear
    steps along the Hessian's negative direction where it has one (descent_method =
    curvature).

    Stops when |g| <= rtol |g_0| (negative_curvature: the largest |g| met) with sigma below
    1e-8, or after max_it iterations, or when the energy, the gradient or the Hessian is not finite (converged False)."""
    q = problem.q
    x = function_vector(q)
    b = x.duplicate()
    dx = x.duplicate()
    sigma = sigma0
    tau = 0.1 if negative_curvature else None
    hessian.relax_multipliers()  # (a saddle point) the energy of the displacement, not a Lagrangian
    energy = problem.energy()
    g0 = _gradient(problem, b).norm()
    gnorm = g0
    it = factorisations = 0
    finite = math.isfinite(energy) and math.isfinite(g0)
    for it in range(1, max_it + 1):
        if not finite:
            break
        sigma_before = sigma
        sigma, d = _shift_until_definite(hessian, sigma)
        factorisations += 1
        if sigma is None:
            finite = False
            break
        _gradient(problem, b)
        b.scale(-1.0)
        hessian.solve_shifted(b, dx)
        alpha, e_new, curved = _step(problem, hessian, x, b, dx, d, energy, tau if it == 1 or sigma > sigma_before else None)
        d.destroy()
        if curved:
            tau = min(2.0 * tau, 10.0) if alpha == 1.0 else max(0.5 * tau, 0.01)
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
        if tau is not None:  # from a saddle g_0 is round-off: the largest gradient met is the scale
            g0 = max(g0, gnorm)
        if gnorm <= rtol * g0 and sigma < 1e-8:
            break
    for obj in (b, dx):
        obj.destroy()
    return DescentResult(it, energy, gnorm, sigma, bool(finite and gnorm <= rtol * max(g0, 1e-300)), factorisations)
