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
    """The critical shrinkage of a leaf.

    Attributes:
        eps0_c: the critical eps0 (None when the flat state stayed stable up to eps0_max).
        bracket: (stable eps0, unstable eps0) around it (None with eps0_c).
        dofs: the mesh's number of unknowns.
        seconds: wall time of the search.
        B_v_over_B_l: the leaf's midvein stiffness ratio.
    """

    eps0_c: float | None
    bracket: tuple | None
    dofs: int
    seconds: float
    B_v_over_B_l: float


def critical_strain(config: LeafConfig, *, comm=None, step=None, rtol=1e-3, progress=False,
                    rod_options=None) -> CriticalStrain:
    """Follow the flat leaf from eps0 = 0 to config.eps0_max and bisect the first instability.

    Collective on ``comm``. No branch switch: the path stops at the first instability.

    Args:
        config: the LeafConfig (checked).
        comm: MPI communicator (None: COMM_WORLD).
        step: first continuation step in eps0 (None: config.step).
        rtol: relative tolerance of the bisection of eps0_c.
        progress: print the continuation's progress, a line per state.
        rod_options: see :func:`leafshell.leaf.build_leaf`.

    Returns:
        The CriticalStrain; the caller must check that eps0_c is not None.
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
