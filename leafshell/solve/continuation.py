"""Path following in one scalar parameter with a stability check at every converged state.

The parameter is any dolfinx Constant the energy depends on (the shrinkage eps0, or a
problem's load_factor). Each step: Newton (SNES) from the last state; on failure the step is
halved and retried (the reason printed); the step adapts to the Newton iteration count.
At every converged state the inertia of the constrained Hessian is computed. When the number
of negative directions grows from zero, the critical parameter is bracketed and bisected to
a relative tolerance, the critical modes are computed (SLEPc) and the path switches onto a
stable branch along them (see branch_switch). An unstable state is never reported as stable.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from leafshell.solve import checkpoint
from leafshell.solve.arclength import ArclengthSolver, Tangent
from leafshell.solve.branch_switch import switch_branch
from leafshell.solve.descent import minimize
from leafshell.solve.newton import NewtonSolver, NotConverged
from leafshell.solve.progress import Progress
from leafshell.solve.stability import Hessian


class ContinuationError(RuntimeError):
    """The path could not go on (minimum step reached); .path holds the records so far."""

    def __init__(self, message, path):
        super().__init__(message)
        self.path = path


@dataclass
class StepRecord:
    """One reported state. kind: 'start', 'step', 'bisect', 'switch'. stable is True only when
    the state is converged and has no negative (or zero) Hessian direction."""

    step: int
    kind: str
    parameter: float
    newton_its: int
    negative: int
    zero: int
    energy: float
    max_deflection: float
    stable: bool
    seconds: float
    note: str = ""
    extra: dict = field(default_factory=dict)


@dataclass
class Decision:
    """A step the driver takes next from a state other than the last accepted one: the method
    ``_<action>(**args)`` at ``parameter`` from ``state`` (e.g. the branch switch after a
    bisection). It goes into the checkpoint before it is taken, so a restart takes the same
    decision from the same state instead of stepping afresh."""

    action: str
    parameter: float
    state: np.ndarray
    args: dict = field(default_factory=dict)


@dataclass
class ContinuationOptions:
    """step: first step; min_step/max_step: bounds; target_its: Newton iterations aimed at;
    stability: check inertia; bisect_rtol: relative bracket width for critical parameters;
    switch: switch branch at instabilities; n_modes: critical modes computed;
    switch_amplitude: (min, max) amplitudes tried along a normalised mode (length units);
    checkpoint_dir: where to write a checkpoint after every accepted step (and before every
    move that is not a regular step from it, see Decision);
    stop_at_instability: end the path once the first critical parameter is bisected (the last
    reported state is then the last stable one), e.g. to measure eps0_c alone;
    method: 'natural' (Newton at fixed parameter; branch switching) or 'arclength'
    (pseudo-arclength, passes limit points; states past one are reported unstable, and
    critical points are recorded but not switched at); max_steps: bound on accepted steps;
    descent: when Newton fails on a step, try an energy descent from the last state before
    cutting the step (finds the state a fold of the branch snaps to); descent_step: if set,
    only for steps up to this size, longer failed steps being halved first (on the Fig. 3
    leaf that stalled near a fold at eps0 = 0.042, where tiny steps leave the descent too
    little to go on: off by default); newton_max_it: Newton iterations per step before it
    counts as failed (-leafshell_snes_max_it overrides); newton_divergence: Newton counts as
    failed as soon as its residual norm exceeds this multiple of its first one (None: off;
    on the leaves the failed attempts before an energy descent grow their residual 1e2-1e5
    fold, converging ones never grow it); newton_max_update: step-length limit
    of each Newton update (largest entry, units of the unknowns; None: off; see
    NewtonSolver); stations: parameter values the path lands on exactly (e.g. the strains of
    a figure), besides its adaptive steps."""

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
    descent_max_it: int = 60
    descent_step: float | None = None
    stations: tuple = ()
    newton_max_it: int = 25
    newton_divergence: float | None = None
    newton_max_update: float | None = None


@dataclass
class Path:
    """The followed path: records (accepted states), critical parameters and switch attempts."""

    records: list = field(default_factory=list)
    critical: list = field(default_factory=list)
    switches: list = field(default_factory=list)

    def as_dict(self):
        return {"records": [asdict(r) for r in self.records], "critical": self.critical,
                "switches": [asdict(s) for s in self.switches]}

    @staticmethod
    def from_dict(d):
        from leafshell.solve.branch_switch import SwitchAttempt

        return Path([StepRecord(**r) for r in d["records"]], list(d["critical"]),
                    [SwitchAttempt(**s) for s in d["switches"]])


def max_deflection(problem) -> float:
    """max |u_z| over the displacement dofs (length units; collective)."""
    from mpi4py import MPI

    S = problem.model.displacement_subspace(problem.V, 2)
    _, dofs = S.collapse()
    vals = problem.q.x.array[np.asarray(dofs)]
    return problem.comm.allreduce(float(np.max(np.abs(vals))) if vals.size else 0.0, op=MPI.MAX)


def step_factor(iterations: int, target: int) -> float:
    """Step growth from the Newton iteration count: x2 when far below target, x1.25 up to it,
    /1.25 a little above, /2 far above."""
    if iterations <= target - 2:
        return 2.0
    if iterations <= target:
        return 1.25
    if iterations <= target + 2:
        return 0.8
    return 0.5


class Continuation:
    """Follow ``problem`` as ``parameter`` (a dolfinx Constant) goes from its value to ``stop``.

    on_state(problem, record) is called at every accepted state (measurements go there).
    newton_options: PETSc options for the Newton solver (prefix leafshell_).
    """

    def __init__(self, problem, parameter, *, options: ContinuationOptions | None = None, on_state=None,
                 newton_options=None, name="parameter"):
        self.problem = problem
        self.parameter = parameter
        self.opts = options or ContinuationOptions()
        self.on_state = on_state
        self.name = name
        newton = {"snes_max_it": self.opts.newton_max_it}
        if self.opts.newton_divergence is not None:
            newton["snes_divergence_tolerance"] = self.opts.newton_divergence
        self.solver = NewtonSolver(problem, options={**newton, **(newton_options or {})},
                                   max_update=self.opts.newton_max_update)
        self.hessian = Hessian(problem)
        self.path = Path()
        self._t0 = time.perf_counter()
        self._previous = self._last = None
        self.stopped = False  # True when the path ended at an instability (stop_at_instability)
        if self.opts.method not in ("natural", "arclength"):
            raise ValueError(f"unknown continuation method {self.opts.method!r} (natural or arclength)")
        self.arclength = ArclengthSolver(problem, parameter, self.solver) if self.opts.method == "arclength" else None
        self._tangent = self._ds = self._ds0 = None

    # --------------------------------------------------------------- helpers
    @property
    def value(self) -> float:
        return float(self.parameter.value)

    def _set(self, v):
        self.parameter.value = v

    def _record(self, kind, its, inertia, note="", extra=None) -> StepRecord:
        neg, zero = (inertia.negative, inertia.zero) if inertia is not None else (-1, -1)
        stable = inertia is not None and inertia.stable
        rec = StepRecord(len(self.path.records), kind, self.value, its, neg, zero, self.problem.energy(),
                         max_deflection(self.problem), stable, time.perf_counter() - self._t0, note, extra or {})
        return rec

    def _accept(self, rec, branch_changed=False, then: Decision | None = None):
        """Report ``rec`` (the current state) and checkpoint it, with ``then`` if the driver's
        next move is not a regular step from it."""
        self._previous = None if branch_changed or not self.path.records else self._last
        self._last = (self.value, self.problem.q.x.array.copy())
        self.problem.after_step()
        if self.on_state is not None:
            extra = self.on_state(self.problem, rec)
            if extra:
                rec.extra.update(extra)
        self.path.records.append(rec)
        self.progress.line(rec)
        self._checkpoint(then)

    def _checkpoint(self, then: Decision | None = None):
        """Checkpoint the last accepted state with all the driver needs to go on as it would
        have: the path, the next step, the predictor's previous state, the arclength tangent
        and ``then``, the decision it takes next (if not a regular step)."""
        if not self.opts.checkpoint_dir:
            return
        value, state = self._last if self._last is not None else (self.value, self.problem.q.x.array)
        meta = {"parameter": value, "step": self.step, "path": self.path.as_dict(), "start": self._start,
                "previous_parameter": None if self._previous is None else self._previous[0]}
        extra = {} if self._previous is None else {"previous": self._previous[1]}
        if self._tangent is not None:
            meta["arclength"] = {"ds": self._ds, "ds0": self._ds0, "c2": self.arclength.c2, "t_lam": self._tangent.lam}
            extra["tangent"] = self._tangent.q
        if then is not None:
            meta["then"] = {"action": then.action, "parameter": then.parameter, "args": then.args}
            extra["then_state"] = then.state
        checkpoint.save(self.opts.checkpoint_dir, self.problem, meta, extra, state=state)

    def _take(self, d: Decision):
        """Take decision ``d``: from its state and parameter, call ``_<action>(**args)``."""
        self._set(d.parameter)
        self.problem.q.x.array[:] = d.state
        self.problem.q.x.scatter_forward()
        getattr(self, "_" + d.action)(**d.args)

    def _decide(self, d: Decision):
        """Checkpoint decision ``d``, then take it."""
        self._checkpoint(then=d)
        self._take(d)

    def _inertia(self):
        return self.hessian.inertia() if self.opts.stability else None

    def _solve_at(self, value, q_start, divergence_test=True):
        """Newton at ``value`` from q_start; returns NewtonResult or raises NotConverged (state restored)."""
        self.problem.q.x.array[:] = q_start
        self._set(value)
        try:
            return self.solver.solve(divergence_test=divergence_test)
        except NotConverged:
            self.problem.q.x.array[:] = q_start
            raise

    # --------------------------------------------------------------- driver
    def run(self, stop, *, restart=False):
        """Follow the path to ``stop``. With restart=True and a checkpoint in
        options.checkpoint_dir, resume after its last accepted state, taking first the
        decision it holds (if any). Returns the Path."""
        o = self.opts
        self.step = o.step
        resumed = restart and o.checkpoint_dir and checkpoint.exists(o.checkpoint_dir)
        start = self._start = self.value
        then = None
        if resumed:
            meta = checkpoint.load(o.checkpoint_dir, self.problem)
            self._set(meta["parameter"])
            self.step = meta["step"]
            self.path = Path.from_dict(meta["path"])
            start = self._start = meta.get("start", self.path.records[0].parameter if self.path.records else start)
            self._last = (self.value, self.problem.q.x.array.copy()) if self.path.records else None
            self._t0 = time.perf_counter() - (self.path.records[-1].seconds if self.path.records else 0.0)
            if "then" in meta:
                t = meta["then"]
                then = Decision(t["action"], t["parameter"], meta["extra"]["then_state"], t["args"])
            if meta.get("previous_parameter") is not None:
                self._previous = (meta["previous_parameter"], meta["extra"]["previous"])
            if "arclength" in meta and self.arclength is not None:
                a = meta["arclength"]
                self._ds, self._ds0, self.arclength.c2 = a["ds"], a["ds0"], a["c2"]
                self._tangent = Tangent(meta["extra"]["tangent"], a["t_lam"])
        self.progress = Progress(self.problem.comm, start, stop, name=self.name, enabled=o.progress)
        try:
            if resumed:
                if meta["note"]:
                    self.progress.message(f"      {meta['note']}")
                then_text = f"; then {then.action}" if then else ""
                self.progress.message(f"resumed from checkpoint at {self.name} = {self.value:.6g} "
                                      f"({len(self.path.records)} states{then_text})")
                self.problem.after_step()
                if then is not None:
                    self._take(then)
            else:
                note = ""
                q_start = self.problem.q.x.array.copy()
                try:
                    res = self._solve_at(self.value, q_start)
                except NotConverged:
                    if not o.descent:
                        raise
                    res = self._descend_at(self.value, q_start)
                    note = "reached by energy descent (Newton alone failed)"
                inertia = self._inertia()
                rec = self._record("start", res.iterations, inertia, note=note)
                if inertia is not None and inertia.negative > 0 and o.switch and o.method == "natural":
                    self._bifurcate_at_start(rec)
                else:
                    self._accept(rec)
            advance = self._advance_arclength if o.method == "arclength" else self._advance
            for target in sorted(s for s in o.stations if self.value < s < stop) + [stop]:
                while not self.stopped and self.value < target * (1 - 1e-12) - 1e-15:
                    if len(self.path.records) >= o.max_steps:
                        raise ContinuationError(f"{o.max_steps} steps reached at {self.name} = {self.value:.6g} "
                                                f"before {stop:g}", self.path)
                    advance(target)
        finally:
            self.progress.close()
        return self.path

    def _predict(self, trial):
        """Secant predictor from the last two accepted states of the current branch."""
        q = self.problem.q.x.array.copy()
        if self._previous is None:
            return q
        lam_prev, q_prev = self._previous
        lam = self.value
        if lam == lam_prev:
            return q
        return q + (trial - lam) / (lam - lam_prev) * (q - q_prev)

    def _advance(self, stop):
        o = self.opts
        lam = self.value
        q_lo = self.problem.q.x.array.copy()
        was_stable = not self.path.records or self.path.records[-1].stable
        trial = min(lam + self.step, stop)
        note = ""
        try:
            try:
                res = self._solve_at(trial, self._predict(trial))
            except NotConverged:
                if not o.descent or (o.descent_step is not None and trial - lam > o.descent_step * (1 + 1e-9)):
                    raise
                res = self._descend_at(trial, q_lo)  # globalised: energy descent, then Newton
                note = "reached by energy descent (Newton alone failed)"
        except NotConverged as exc:
            self._set(lam)
            self.step *= 0.5
            self.progress.message(f"      step to {trial:.6g} failed ({exc.result.reason_name}); "
                                  f"step halved to {self.step:.3g}")
            if self.step < o.min_step:
                raise ContinuationError(f"minimum step {o.min_step:g} reached at {self.name} = {lam:.6g}",
                                        self.path) from exc
            return
        inertia = self._inertia()
        # the next step is chosen before the state is accepted, so the checkpoint holds it
        self.step = float(np.clip(self.step * step_factor(res.iterations, o.target_its), o.min_step, o.max_step))
        if inertia is not None and was_stable and inertia.negative > 0 and (o.switch or o.stop_at_instability):
            self._bifurcate(lam, q_lo, trial, res)
        elif inertia is not None and inertia.negative > 0 and o.switch:  # still unstable: try again further along
            self._decide(Decision("switch", trial, self.problem.q.x.array.copy(), {"its": res.iterations}))
        else:
            self._accept(self._record("step", res.iterations, inertia, note=note))

    def _descend_at(self, value, q_start):
        """Energy descent (leafshell.solve.descent) from q_start at ``value``, polished by Newton.
        Finds the local minimum the state falls into, also past a fold of the followed branch
        (a snap). Returns the Newton result (iterations include the descent's) or raises
        NotConverged with the state restored."""
        self.problem.q.x.array[:] = q_start
        self._set(value)
        d = minimize(self.problem, self.hessian, max_it=self.opts.descent_max_it, rtol=1e-6)
        # no divergence test: from the descent's tiny residual any wobble would read as 100-fold growth
        res = self._solve_at(value, self.problem.q.x.array.copy(), divergence_test=False)
        res.iterations += d.iterations
        return res

    def _bifurcate(self, lo, q_lo, hi, res_hi):
        """Stability lost between lo (stable, state q_lo) and hi: bisect, then switch branch."""
        o = self.opts
        q_trial, trial, its_trial = self.problem.q.x.array.copy(), hi, res_hi.iterations
        q_hi = q_trial
        while (hi - lo) > o.bisect_rtol * abs(hi):
            mid = 0.5 * (lo + hi)
            try:
                res = self._solve_at(mid, 0.5 * (q_lo + q_hi))
            except NotConverged:
                try:
                    res = self._solve_at(mid, q_lo)
                except NotConverged:
                    self.progress.message(f"      bisection stopped: Newton failed at {self.name} = {mid:.6g}")
                    break
            inertia = self.hessian.inertia()
            if inertia.negative == 0:
                lo, q_lo = mid, self.problem.q.x.array.copy()
            else:
                hi, q_hi = mid, self.problem.q.x.array.copy()
        critical = 0.5 * (lo + hi)
        self.path.critical.append({"parameter": critical, "bracket": [lo, hi], "kind": "bifurcation",
                                   "bisected": bool((hi - lo) <= o.bisect_rtol * abs(hi))})
        self.progress.message(f"      stability lost: critical {self.name} = {critical:.6g} (bracket [{lo:.6g}, {hi:.6g}])")
        # the stable side is a valid state: report it
        # then switch from the end of the step, further past the critical point than hi, where
        # the critical eigenvalue is clearly negative and the buckled branch clearly lower
        then = None if o.stop_at_instability else Decision("switch", trial, q_trial, {"its": its_trial})
        self._set(lo)
        self.problem.q.x.array[:] = q_lo
        self._accept(self._record("bisect", 0, self.hessian.inertia(), note="last stable before instability"),
                     branch_changed=True, then=then)
        if o.stop_at_instability:
            self.stopped = True
            return
        self._take(then)

    def _bifurcate_at_start(self, rec):
        self.progress.message(f"      start state unstable ({rec.negative} negative directions): switching")
        self._decide(Decision("switch", self.value, self.problem.q.x.array.copy(), {"its": rec.newton_its}))

    def _switch(self, its):
        o = self.opts
        n_neg = self.hessian.inertia().negative
        modes = [m for m in self.hessian.lowest_modes(o.n_modes, n_negative=n_neg) if m[0] < 0][: o.n_modes]
        self.progress.message("      critical modes: " + ", ".join(f"{m[0]:.3e}" for m in modes))

        def report(att):
            self.path.switches.append(att)
            self.progress.message(f"      switch mode {att.mode} sign {att.sign:+d} amplitude {att.amplitude:.3g}: "
                                  f"{att.reason} (negative {att.negative}, energy {att.energy:.7g})")

        ok, _ = switch_branch(self.problem, self.solver, self.hessian, modes, a_min=o.switch_amplitude[0],
                              a_max=o.switch_amplitude[1], report=report)
        inertia = self.hessian.inertia()
        if ok:
            self.step = o.step  # the new branch's slope is unknown: start it with the first step
            self._accept(self._record("switch", its, inertia, note="switched onto a stable branch"), branch_changed=True)
        else:
            self._accept(self._record("step", its, inertia, note="UNSTABLE: no stable branch found"))

    # --------------------------------------------------------------- pseudo-arclength
    def _advance_arclength(self, stop):
        """One pseudo-arclength step; lands exactly on ``stop`` with a Newton solve at fixed parameter."""
        o, al = self.opts, self.arclength
        if self._tangent is None:
            self._tangent = al.tangent(None)
            self._ds = self._ds0 = al.parameter_length(self._tangent, self.step)
        # step bounds in arclength, in the ratio of the parameter bounds to the first step
        ds_min, ds_max = self._ds0 * o.min_step / o.step, self._ds0 * o.max_step / o.step
        lam0, q0, t = self.value, self.problem.q.x.array.copy(), self._tangent
        prev = self.path.records[-1]
        if t.lam > 0 and lam0 + self._ds * t.lam >= stop:
            s = (stop - lam0) / t.lam
            try:
                res = self._solve_at(stop, q0 + s * t.q)
                self._finish_arclength(res, lam0, t, prev, s, q0)
                return
            except NotConverged as exc:
                self._set(lam0)
                self._ds = 0.5 * s
                self.progress.message(f"      final step to {stop:.6g} failed ({exc.result.reason_name}); "
                                      f"arclength step halved")
                return
        res = al.correct(q0, lam0, t, self._ds)
        if not res.converged:
            self._ds *= 0.5
            self.progress.message(f"      arclength step from {self.name} = {lam0:.6g} failed ({res.reason_name}); "
                                  f"step halved")
            if self._ds < ds_min:
                raise ContinuationError(f"minimum arclength step reached at {self.name} = {lam0:.6g}", self.path)
            return
        ds = self._ds
        self._ds = float(np.clip(ds * step_factor(res.iterations, o.target_its), ds_min, ds_max))
        self._finish_arclength(res, lam0, t, prev, ds, q0)

    def _locate_limit(self, lam0, q0, t, ds, t_end, tol=1e-9, max_it=12):
        """(parameter, located) at the limit point between (lam0, q0) and the current state: the
        zero of dlam/ds along the step by the secant (Illinois) method on s in [0, ds], to solver
        tolerance (located True); if a corrector fails, the estimate with dlam/ds linear in s
        (located False). The current state is restored."""
        q_end, lam_end = self.problem.q.x.array.copy(), self.value
        a, fa, b, fb = 0.0, t.lam, ds, t_end.lam
        best = lam0 + 0.5 * t.lam * ds * t.lam / (t.lam - t_end.lam)
        refined = False
        for _ in range(max_it):
            s = (a * fb - b * fa) / (fb - fa)
            res = self.arclength.correct(q0, lam0, t, s)
            if not res.converged:
                refined = False
                break
            best, refined = self.value, True
            f = self.arclength.tangent(t).lam
            if abs(f) <= tol * abs(t.lam) or abs(b - a) <= tol * ds:
                break
            if f * fb < 0:
                a, fa = b, fb
            else:
                fa *= 0.5  # Illinois: keep the retained end from stalling
            b, fb = s, f
        self.problem.q.x.array[:] = q_end
        self.problem.q.x.scatter_forward()
        self._set(lam_end)
        return best, refined

    def _finish_arclength(self, res, lam0, t, prev, ds, q0):
        """Inertia, new tangent, limit-point and stability-change bookkeeping; accept the state."""
        inertia = self._inertia()
        new_t = self.arclength.tangent(t)
        lam = self.value
        notes = []
        if new_t.lam * t.lam < 0:
            lam_star, refined = self._locate_limit(lam0, q0, t, ds, new_t)
            kind = "limit (maximum)" if t.lam > 0 else "limit (minimum)"
            self.path.critical.append({"parameter": lam_star, "bracket": sorted([lam0, lam]), "kind": kind,
                                       "located": refined})
            notes.append(f"{kind} passed near {self.name} = {lam_star:.6g}")
        elif inertia is not None and prev.negative >= 0 and inertia.negative != prev.negative:
            self.path.critical.append({"parameter": 0.5 * (lam0 + lam), "bracket": sorted([lam0, lam]),
                                       "kind": "bifurcation"})
            notes.append("stability changed without a limit point (bifurcation; not switched in arclength mode)")
        if inertia is not None and inertia.negative > 0:
            notes.append("UNSTABLE")
        self._tangent = new_t
        self._accept(self._record("step", res.iterations, inertia, note="; ".join(notes)))
