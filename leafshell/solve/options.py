"""The options of a continuation (leafshell.solve.continuation.Continuation)."""

from __future__ import annotations

from dataclasses import dataclass

DESCENT_METHODS = ("shifted", "flow", "curvature")


@dataclass
class ContinuationOptions:
    """Options of a Continuation. Parameter-valued options are in the parameter's units.

    Attributes:
        step: the first step.
        min_step: the smallest step, relative: a step cut below min_step times the distance
            travelled from the start (times the first step at the start) ends the path.
        max_step: bound on the step.
        max_step_rel: if set, no step exceeds this multiple of the distance from the start.
        target_its: Newton iterations per step aimed at (the step adapts to the count).
        max_steps: bound on accepted steps.
        stations: parameter values the path lands on exactly, besides its adaptive steps.
        stability: check the inertia at every state (off: no state is reported stable).
        bisect_rtol: relative bracket width to which a critical parameter is located.
        stop_at_instability: end the path once the first critical parameter is located (the
            last reported state is then the last stable one).
        switch: switch branch at instabilities.
        n_modes: critical modes computed for the switch.
        switch_amplitude: (min, max) amplitudes tried along a normalised mode (length units).
        switch_offset: a switch starts at parameter_c + switch_offset (parameter_c - start), then
            4 and 16 times as far if no stable branch is found (never past the step that crossed it).
        method: 'natural' (Newton at a fixed parameter; branch switching) or 'arclength'
            (pseudo-arclength through limit points; states past one are reported unstable;
            critical points are recorded, not switched at).
        descent: when Newton fails on a step, try an energy descent from the last state before
            cutting the step (finds the state a fold of the branch snaps to).
        descent_max_it: the most factorisations of one descent, shifted or flow (the default
            leaf's snap near eps0 = 0.027 takes 122; the thin rod leaf's at h/W = 1e-3,
            B_v/B_l = 100, eps0 = 0.0238 takes 499).
        descent_step: if set, the descent is tried only for steps up to this size.
        descent_method: 'shifted' (leafshell.solve.descent: Levenberg-Marquardt-shifted Newton
            with a line search), 'curvature' (the same with curvilinear steps along the
            Hessian's negative direction where it has one) or 'flow' (leafshell.solve.release:
            the pseudo-transient flow), each up to descent_max_it factorisations, all polished
            by Newton.
        newton_max_it: Newton iterations per solve before it counts as failed
            (-leafshell_snes_max_it overrides).
        newton_divergence: Newton fails as soon as its residual norm exceeds this multiple of
            its first one (None: off).
        newton_stall: Newton fails once this many iterations in a row lowered its residual norm
            below none before them (None: off; see NewtonSolver).
        newton_max_update: limit on the largest entry of each Newton update (units of the
            unknowns; None: off; see NewtonSolver).
        mode_search_reuse: SLEPc's shift-invert at 0 uses the Hessian's factor (False: its own).
        release_at: if set, the path follows its first branch up to this parameter (a station)
            with no bisection, switch or energy descent, its unstable states reported as such,
            then lets the state go (leafshell.solve.release: a random perturbation of
            release_amplitude, then the pseudo-transient flow, Newton, the inertia) and goes
            on from there as set (switching, stability). Natural method only.
        release_amplitude: the perturbation's largest |u_z| (length units; > 0 with release_at).
        checkpoint_dir: where to write a checkpoint after every accepted state (and before
            every move that is not a regular step from it, see Decision); None: none.
        progress: print a line per state and the progress notes (rank 0).

    Where each option was measured to pay: docs/solver.md, "The options kept". With the
    stability check off, the tangent predictor solves with the factor of the last Newton
    iterate, one update from the converged state, instead of factoring the converged state:
    one assembly and factorisation fewer per step.
    """

    step: float = 0.01
    min_step: float = 1e-6
    max_step: float = 0.05
    target_its: int = 5
    stability: bool = True
    bisect_rtol: float = 1e-3
    switch: bool = True
    n_modes: int = 2
    switch_amplitude: tuple = (1e-4, 1.0)
    checkpoint_dir: str | None = None
    progress: bool = True
    stop_at_instability: bool = False
    method: str = "natural"
    max_steps: int = 1000
    descent: bool = True
    descent_max_it: int = 1000
    descent_step: float | None = None
    descent_method: str = "shifted"
    stations: tuple = ()
    newton_max_it: int = 25
    newton_divergence: float | None = None
    newton_stall: int | None = None
    newton_max_update: float | None = None
    switch_offset: float = 0.25
    max_step_rel: float | None = None
    mode_search_reuse: bool = True
    release_at: float | None = None
    release_amplitude: float = 0.0

    def __post_init__(self):
        if self.descent_method not in DESCENT_METHODS:
            raise ValueError(f"descent_method must be one of {', '.join(DESCENT_METHODS)}, got {self.descent_method!r}")
