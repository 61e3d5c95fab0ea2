"""The continuation settings of a leaf run, from its LeafConfig (one mapping for every caller)."""

from __future__ import annotations

from leafshell.leaf.config import LeafConfig
from leafshell.solve.continuation import ContinuationOptions

SWITCH_MIN_OVER_H = 0.01  # the smallest branch-switch amplitude, in thicknesses
SWITCH_MAX_OVER_W = 0.5  # the largest, in widths
TARGET_NEWTON_ITS = 8  # the adaptive step aims at this many Newton iterations per step
RELEASE_OVER_H = 1e-3  # the release's random perturbation (release_eps0): its largest |w|, in thicknesses


def continuation_options(config: LeafConfig, **overrides) -> ContinuationOptions:
    """The ContinuationOptions of a leaf run.

    Args:
        config: the LeafConfig: steps, method, stations, bisection tolerance, the Newton step
            limit (a fraction of W), iteration cap, divergence and stall tests, the factor
            reuses, the descent policy, the release (release_eps0); the branch-switch
            amplitudes and the release's perturbation come from h and W.
        **overrides: any ContinuationOptions field, set on top.

    Returns:
        The ContinuationOptions.

    Raises:
        TypeError: an override that is no ContinuationOptions field.
    """
    options = dict(step=config.step, max_step=config.max_step, target_its=TARGET_NEWTON_ITS,
                   switch_amplitude=(SWITCH_MIN_OVER_H * config.h, SWITCH_MAX_OVER_W * config.W), method=config.continuation,
                   switch=config.branch_switch,
                   stations=tuple(float(v) for v in config.eps0_stations), bisect_rtol=config.bisect_rtol,
                   newton_max_update=config.newton_step_limit * config.W or None,
                   newton_max_it=config.newton_max_it, newton_divergence=config.newton_divergence or None,
                   newton_stall=config.newton_stall or None,
                   descent_step=config.descent_step or None, descent_method=config.descent_method,
                   descent_max_it=config.descent_max_it,
                   max_step_rel=config.max_step_rel or None,
                   mode_search_reuse=config.mode_search_reuse, release_at=config.release_eps0 or None,
                   release_amplitude=RELEASE_OVER_H * config.h)
    options.update(overrides)
    return ContinuationOptions(**options)
