"""Leaving an unstable equilibrium along a critical mode onto a stable branch.

From the unstable state q_u with critical mode v, the energy along q_u + a v is searched
(a doubled from a_min to a_max, both signs); from the best point an energy descent with a
positive-definite model (leafshell.solve.descent) moves downhill, away from the saddle,
and Newton polishes the result. It is accepted only if Newton converged, the state has no
negative direction and its energy is below E(q_u). Each attempt is reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leafshell.solve.descent import SIGMA0, minimize
from leafshell.solve.newton import NotConverged


@dataclass
class SwitchAttempt:
    """One try of switch_branch: a mode, a sign, a descent and Newton.

    Attributes:
        mode: the mode's index in the modes given.
        eigenvalue: its eigenvalue (negative).
        sign: +1 or -1, the direction along the mode.
        amplitude: the amplitude the descent started from (length units, along the mode).
        converged: whether Newton converged after the descent.
        negative: the negative directions of the state reached (-1 if Newton failed).
        energy: its energy (NaN if Newton failed).
        accepted: converged, stable, of lower energy than the unstable state and coercive.
        reason: "accepted", why not, or Newton's reason name when it failed.
    """

    mode: int
    eigenvalue: float
    sign: int
    amplitude: float
    converged: bool
    negative: int
    energy: float
    accepted: bool
    reason: str


def energy_along(problem, q_u, v, amplitudes, relax=None):
    """Energies at q_u + a v for each a (state left at q_u); relax(): called at each before its
    energy (a saddle point's Hessian.relax_multipliers)."""
    out = []
    for a in amplitudes:
        problem.q.x.array[:] = q_u + a * v
        if relax is not None:
            relax()
        out.append(problem.energy())
    problem.q.x.array[:] = q_u
    return np.array(out)


def best_amplitude(problem, q_u, v, a_min, a_max, relax=None):
    """The amplitude a in [a_min, a_max] (doubling) with the lowest finite energy along
    q_u + a v (a non-finite energy, e.g. of a degenerate surface, is never chosen; a_min if
    none is finite)."""
    amps = [a_min]
    while amps[-1] * 2 <= a_max:
        amps.append(amps[-1] * 2)
    energies = energy_along(problem, q_u, v, amps, relax)
    finite = np.where(np.isfinite(energies), energies, np.inf)
    i = int(np.argmin(finite))
    return amps[i], float(energies[i])


DESCENT_CHUNK = 60  # descent iterations before each Newton polish
DESCENT_CHUNKS = 4  # at most this many (a thin leaf's valley from the saddle can be long)


def descend_and_polish(problem, solver, hessian, e_u):
    """Energy descent from the current state, then Newton; when Newton fails from a descent
    that is still going downhill below e_u, the descent goes on from where it stopped (up to
    DESCENT_CHUNKS chunks). Returns (NewtonResult, converged). On a thin leaf the valley from
    the saddle is long and shallow: 60 descent iterations took the energy 0.7 % of the way
    down and Newton from there converged or not with the rounding of the machine."""
    sigma0 = SIGMA0
    for _ in range(DESCENT_CHUNKS):
        d = minimize(problem, hessian, max_it=DESCENT_CHUNK, rtol=1e-3, sigma0=sigma0)
        q_d = problem.q.x.array.copy()
        try:
            return solver.solve(divergence_test=False), True  # a polish from a descent
        except NotConverged as exc:
            res = exc.result
        if d.converged or not (np.isfinite(d.energy) and d.energy < e_u):
            break  # a converged descent Newton cannot polish, or one that went nowhere
        problem.q.x.array[:] = q_d  # go on downhill with the shift the descent had reached
        problem.q.x.scatter_forward()
        sigma0 = d.sigma
    return res, False


def switch_branch(problem, solver, hessian, modes, *, a_min, a_max, energy_tol=0.0, report=None):
    """Try each (eigenvalue, mode) and both signs; returns (accepted, attempts).

    An attempt is accepted when Newton converged, the state has no negative (or zero)
    direction, a lower energy than q_u and an elastic energy not below -energy_tol (a
    negative one means the discretisation is not coercive there). On acceptance problem.q
    holds the new stable state; otherwise it is restored to q_u.
    """
    q_u = problem.q.x.array.copy()
    e_u = problem.energy()
    attempts = []
    for k, (lam_k, v) in enumerate(modes):
        if lam_k >= 0:
            continue
        for sign in (1, -1):
            a, _ = best_amplitude(problem, q_u, sign * v, a_min, a_max, hessian.relax_multipliers)
            problem.q.x.array[:] = q_u + sign * a * v
            res, converged = descend_and_polish(problem, solver, hessian, e_u)
            if converged:
                inertia = hessian.inertia()
                energy = problem.energy()
                coercive = problem.elastic_energy() >= -energy_tol
                ok = inertia.stable and energy < e_u and coercive
                why = "accepted" if ok else ("negative elastic energy" if not coercive else
                                             "still unstable" if not inertia.stable else "energy not lower")
                att = SwitchAttempt(k, lam_k, sign, a, True, inertia.negative, energy, ok, why)
            else:
                att = SwitchAttempt(k, lam_k, sign, a, False, -1, float("nan"), False, res.reason_name)
            attempts.append(att)
            if report:
                report(att)
            if att.accepted:
                return True, attempts
            problem.q.x.array[:] = q_u
    problem.q.x.array[:] = q_u
    return False, attempts
