"""What a continuation's stepper sees of the driver (StepContext) and what its moves return
(StepResult).

The driver (leafshell.solve.continuation.Continuation) owns one StepContext: the problem, the
followed parameter, the Newton solver and the Hessian, the options, the path's start, the
next step and the last reported record, and the solves a step is made of (Newton at a
parameter, an energy descent, the factor for a tangent predictor). A stepper
(leafshell.solve.natural, leafshell.solve.arclength) reads the context, moves the problem's
state, and returns a StepResult; the driver applies it: it records critical points and
switch attempts, sets the next step, reports and checkpoints the state, checkpoints and makes
the next move, or ends the path. No stepper changes the driver's state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from leafshell.solve.descent import minimize
from leafshell.solve.newton import NotConverged
from leafshell.solve.path import Decision, StepRecord
from leafshell.solve.release import flow, mass_metric

FLOW_NOTE_EVERY = 50  # a flow descent (descent_method = flow) notes its progress this often (factorisations)


@dataclass
class StepResult:
    """The outcome of one move of a stepper, applied by the driver in this order.

    Attributes:
        critical: critical points found ({"parameter", "bracket", "kind", ...}), for Path.critical.
        switches: branch-switch attempts made (SwitchAttempt), for Path.switches.
        failure: the path cannot go on: the driver raises ContinuationError with this message.
        step: the next step (parameter units); None: unchanged.
        record: the state the problem now holds, to report and checkpoint (None: nothing to
            report, e.g. a failed step, the problem back at the last reported state).
        branch_changed: the reported state starts a new branch (no predictor history).
        then: the move made next (checkpointed first, with the reported state if any).
        stop: end the path after this move (stop_at_instability).
    """

    critical: list = field(default_factory=list)
    switches: list = field(default_factory=list)
    failure: str | None = None
    step: float | None = None
    record: StepRecord | None = None
    branch_changed: bool = False
    then: Decision | None = None
    stop: bool = False


class StepContext:
    """The driver's state and solves, as its stepper may use them (see the module docstring).

    Args:
        problem: the ShellProblem followed.
        parameter: the dolfinx Constant followed.
        solver: the NewtonSolver of the problem (it solves with ``hessian``).
        hessian: the problem's Hessian (leafshell.solve.stability.Hessian).
        options: the ContinuationOptions.
        name: the parameter's name, for messages.
        energy_tol: elastic energies below -energy_tol are not coercive (energy units).
        record: record(kind, newton_its, inertia, note="") -> StepRecord of the current state
            (the driver's; raises DiscretisationError for a state no path may report).
        message: message(text): a progress note.

    The driver sets ``start`` (the parameter at the path's start), ``step`` (the next step)
    and ``last`` (the last reported StepRecord, None before the first); a stepper reads them.
    """

    def __init__(self, problem, parameter, solver, hessian, options, *, name, energy_tol, record, message):
        self.problem, self.parameter, self.solver, self.hessian = problem, parameter, solver, hessian
        self.options, self.name, self.energy_tol = options, name, energy_tol
        self.record, self.message = record, message
        self.start = self.value
        self.step = options.step
        self.last = None
        self._solved = None  # (state key, factor key) at the end of the last converged Newton solve
        self.tangent_reuses = 0  # tangent predictors solved with a converged solve's last factor
        self.descent_report = None  # called with each descent iteration's numbers (a benchmark's trace)

    # ------------------------------------------------------------------ state
    @property
    def value(self) -> float:
        """The parameter's current value."""
        return float(self.parameter.value)

    def set_value(self, value):
        """Set the parameter to ``value`` (the state is left as it is)."""
        self.parameter.value = value

    def set_state(self, value, state):
        """Put the problem at parameter ``value`` and state ``state`` (a full local dof array,
        ghosts included, e.g. a copy of problem.q.x.array)."""
        self.set_value(value)
        self.problem.q.x.array[:] = state
        self.problem.q.x.scatter_forward()

    def inertia(self):
        """The Hessian's inertia at the current state (None with options.stability off:
        the caller must then report no state as stable). Collective."""
        return self.hessian.inertia() if self.options.stability else None

    def capped(self, step: float) -> float:
        """``step`` within max_step_rel times the distance from the start (when set and away
        from the start)."""
        dist = abs(self.value - self.start)
        if self.options.max_step_rel is None or dist == 0:
            return step
        return min(step, self.options.max_step_rel * dist)

    def min_step(self) -> float:
        """The smallest step before the path gives up: min_step relative to the distance from
        the start (to the first step at the start)."""
        return self.options.min_step * (abs(self.value - self.start) or self.options.step)

    # ------------------------------------------------------------------ solves
    def solve_at(self, value, q_start, divergence_test=True):
        """Newton at parameter ``value`` from the state ``q_start``.

        Returns:
            The converged NewtonResult (the problem at the solution).

        Raises:
            NotConverged: with the state back at q_start (the parameter at ``value``).
        """
        self.problem.q.x.array[:] = q_start
        self.set_value(value)
        self._solved = None
        try:
            res = self.solver.solve(divergence_test=divergence_test)
        except NotConverged:
            self.problem.q.x.array[:] = q_start
            raise
        if res.iterations > 0:  # exact Newton factored at every iterate: the factor is the last one's
            self._solved = (self.problem.state_key(), self.hessian.factor_key)
        return res

    def descend_at(self, value, q_start):
        """Energy descent from q_start at ``value`` (options.descent_method: the shifted Newton of
        leafshell.solve.descent or the pseudo-transient flow of leafshell.solve.release),
        polished by Newton. Finds the local minimum the state falls into, also past a fold of
        the followed branch (a snap).

        Returns:
            The Newton result, its iterations including the descent's (for the flow, its
            accepted and rejected steps).

        Raises:
            NotConverged: with the state restored to q_start.
        """
        self.problem.q.x.array[:] = q_start
        self.set_value(value)
        its = self._descend()
        # no divergence test: from the descent's tiny residual any wobble would read as 100-fold growth
        try:
            res = self.solve_at(value, self.problem.q.x.array.copy(), divergence_test=False)
        except NotConverged:
            self.set_state(value, q_start)  # not the descent's end: it is no state of the path
            raise
        res.iterations += its
        return res

    def _descend(self) -> int:
        """The descent of options.descent_method from the current state; its iterations."""
        if self.options.descent_method == "flow":
            f = self.flow(report=self.descent_report or self._flow_progress())
            self.message(f"      flow: {f.steps} steps, {f.rejected} rejected, energy {f.energy:.7g}")
            return f.steps + f.rejected
        return minimize(self.problem, self.hessian, max_it=self.options.descent_max_it, rtol=1e-6,
                        report=self.descent_report,
                        negative_curvature=self.options.descent_method == "curvature").iterations

    def flow(self, report=None):
        """The pseudo-transient flow (leafshell.solve.release.flow) from the current state, its
        metric built and destroyed here, updates capped at options.newton_max_update, at most
        options.descent_max_it factorisations.
        Collective.

        Args:
            report: the flow's report callback (None: silent).

        Returns:
            The FlowResult; the caller must polish the state with Newton and check it.
        """
        metric = mass_metric(self.problem, self.hessian)
        try:
            return flow(self.problem, self.hessian, metric, max_update=self.options.newton_max_update,
                        max_it=self.options.descent_max_it, report=report)
        finally:
            metric.destroy()

    def _flow_progress(self):
        """A flow's report: a progress note every FLOW_NOTE_EVERY factorisations."""
        count = [0]

        def report(steps, energy, gradient_norm, shift, accepted):
            count[0] += 1
            if count[0] % FLOW_NOTE_EVERY == 0:
                self.message(f"      flow: {count[0]} factorisations, {steps} steps, energy {energy:.7g}, "
                             f"residual {gradient_norm:.3e}, 1/dt {shift:.3g}")
        return report

    def factor_for_tangent(self):
        """Have a factor for the tangent predictor at the current state: the Hessian's there
        (no work after a stability check), or the one of the last iterate of the Newton solve
        that ended here, if nothing changed since (one update,
        within Newton's tolerance, away: a predictor, never an inertia). Collective."""
        if not self.hessian.factor_is_current and self.tangent_factor_valid():
            self.tangent_reuses += 1
            return
        self.hessian.factor()

    def tangent_factor_valid(self) -> bool:
        """Whether the factor is the last Newton iterate's and the state that solve's end (collective)."""
        mark = self._solved  # the same (None or not) on every rank
        return mark is not None and self.hessian.factor_is_of(mark[1], mark[0])

    def restore_tangent_factor(self, iterate):
        """Factor at a checkpoint's last Newton iterate ``iterate`` (a full dof array), as the
        uninterrupted run had it; the state is left as it was."""
        state = self.problem.q.x.array.copy()
        self.set_state(self.value, iterate)
        self.hessian.factor()
        self.set_state(self.value, state)
        self._solved = (self.problem.state_key(), self.hessian.factor_key)
