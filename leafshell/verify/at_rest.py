"""Every verification case's unloaded, undeformed state must have no negative Hessian direction.

A negative direction at rest means the discretisation is not coercive there (e.g. an
under-penalised interior penalty on a compressed parameterisation): every answer of such
a problem is suspect, whatever its error against the reference.
"""

from __future__ import annotations

import time

from leafshell.solve.stability import Hessian
from leafshell.verify.result import compare


def at_rest(case: str, model: str, problem):
    """CaseResult: the number of negative directions of ``problem``'s Hessian at its current
    state, which the caller keeps at rest (q = 0; dead loads do not change the Hessian there).
    Passes at 0. Collective."""
    t0 = time.perf_counter()
    hessian = Hessian(problem)
    try:
        inertia = hessian.inertia()
    finally:
        hessian.destroy()
    return compare(f"{case}: negative directions at rest", model, inertia.negative, 0, 0, time.perf_counter() - t0,
                   scale=1.0, note=f"{inertia.zero} zero, {inertia.positive} positive pivots")
