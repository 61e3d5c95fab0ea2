"""Mesh convergence on a smooth problem: the end-moment cantilever at M = M_max / 2.

The exact solution is an arc (smooth), so the tip error should fall at the element's rate.
Three meshes; the observed order log2(e_k / e_{k+1}) must be at least ``MIN_ORDER``.
"""

from __future__ import annotations

import time

import numpy as np

from leafshell.verify import cantilever
from leafshell.verify.result import CaseResult

MIN_ORDER = 1.8  # P2 elements: 2 expected for the displacement at a point, often more


def observed_orders(errors):
    """The observed orders of errors on meshes halved each time.

    Args:
        errors: the errors on the successive meshes.

    Returns:
        log2(e_k / e_{k+1}), one fewer than the errors.
    """
    e = np.asarray(errors)
    return np.log2(e[:-1] / e[1:])


def run(model, quick=True):
    """The observed order of the cantilever's tip error on three meshes. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows (none for fvk); the caller checks ``passed`` (or ``regressed``).
    """
    if model == "fvk":
        return []  # small-slope model: the rolled cantilever is outside its range
    t0 = time.perf_counter()
    base = 8 if quick else 16
    errs = [cantilever.tip_errors(model, base * 2**k, 1, [0.5], steps_per_unit=10)[0][0] for k in range(3)]
    orders = observed_orders(errs)
    secs = time.perf_counter() - t0
    note = "tip errors/L " + ", ".join(f"{e:.2e}" for e in errs) + " on nx = " + ", ".join(
        str(base * 2**k) for k in range(3))
    return [CaseResult("convergence: observed order (cantilever M=Mmax/2)", model, float(orders[-1]), 2.0,
                       abs(orders[-1] - 2.0) / 2.0, bool(orders.min() >= MIN_ORDER), secs, MIN_ORDER, note)]
