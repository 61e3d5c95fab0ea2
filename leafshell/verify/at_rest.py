"""Every verification case's unloaded, undeformed state must have no negative (and, when
supported, no zero) Hessian direction.

A negative direction at rest means the discretisation is not coercive there (e.g. an
under-penalised interior penalty on a compressed parameterisation): every answer of such
a problem is suspect, whatever its error against the reference.
"""

from __future__ import annotations

import time

from leafshell.solve.stability import Hessian
from leafshell.verify.result import compare


FREE_SHIFT = 1e-8  # of the Hessian's diagonal: lifts a free body's rigid modes, not a real negative direction


def at_rest(case: str, model: str, problem, *, free=False):
    """The negative and zero directions of a problem's Hessian at rest. Collective.

    Args:
        case: the case's name (the row reads 'CASE: negative or zero directions at rest').
        model: the model name.
        problem: the ShellProblem, which the caller keeps at rest (q = 0 at load factor 0).
        free: a body without supports, whose rigid modes are exact null pivots with any sign
            in LDL^T; then the negative directions of H + FREE_SHIFT diag(H) are counted.

    Returns:
        The CaseResult: the count, passed at 0.
    """
    t0 = time.perf_counter()
    hessian = Hessian(problem)
    try:
        if free:
            d = hessian.assemble().getDiagonal()
            inertia = hessian.shifted_inertia(FREE_SHIFT, d)
            d.destroy()
        else:
            inertia = hessian.inertia()
    finally:
        hessian.destroy()
    # a supported shell has no zero direction either (a mechanism); a free one's are lifted
    count = inertia.negative + (0 if free else inertia.zero)
    return compare(f"{case}: negative or zero directions at rest", model, count, 0, 0, time.perf_counter() - t0,
                   scale=1.0, note=f"{inertia.negative} negative, {inertia.zero} zero, {inertia.positive} positive pivots")
