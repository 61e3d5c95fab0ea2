"""The critical shrinkage eps0_c of a leaf: where its flat state first loses stability.

The flat branch is followed with the stability check (no branch switch) until the Hessian
has a negative direction; eps0_c is then bisected to a relative tolerance (default 1e-3).
The paper's scaling (eq. CritStrainScaling) is eps0_c ~ (h/W)^2 at fixed R/h.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from leafshell.leaf.config import LeafConfig
from leafshell.leaf.scenario import build_leaf
from leafshell.leaf.options import continuation_options
from leafshell.solve.continuation import Continuation


@dataclass
class CriticalStrain:
    """eps0_c (None when the flat state stayed stable up to eps0_max), its bracket, the mesh
    size (dofs) and wall seconds."""

    eps0_c: float | None
    bracket: tuple | None
    dofs: int
    seconds: float
    B_v_over_B_l: float


def critical_strain(config: LeafConfig, *, comm=None, step=None, rtol=1e-3, progress=False,
                    rod_options=None) -> CriticalStrain:
    """Follow the flat leaf from eps0 = 0 to config.eps0_max and bisect the first instability.

    step: first continuation step (default config.step); rod_options: see build_leaf. The
    caller must check eps0_c is not None.
    """
    t0 = time.perf_counter()
    leaf = build_leaf(config, comm, rod_options=rod_options)
    step = step or config.step
    opts = continuation_options(config, step=step, max_step=max(step, config.max_step), bisect_rtol=rtol,
                                stations=(), switch=False, stop_at_instability=True, progress=progress)
    with Continuation(leaf.problem, leaf.eps0, options=opts, name="eps0") as cont:
        path = cont.run(config.eps0_max)
    crit = path.critical[0] if path.critical else None
    return CriticalStrain(crit["parameter"] if crit else None, tuple(crit["bracket"]) if crit else None,
                          leaf.problem.num_dofs, time.perf_counter() - t0, leaf.stiffness_ratio)
