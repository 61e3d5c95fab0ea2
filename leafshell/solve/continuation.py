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
from leafshell.solve.locate import CriticalBracket
from leafshell.solve.newton import NewtonSolver, NotConverged, mesh_size
from leafshell.solve.progress import Progress
from leafshell.solve.stability import Hessian


# an elastic energy below -ENERGY_TOL_REL times the problem's energy scale (force scale x
# mesh size: the membrane stiffness integrated over the surface) is not round-off
ENERGY_TOL_REL = 1e-14

SWITCH_TRIES = 3  # switch points past a critical one: switch_offset, 4 and 16 times it


class ContinuationError(RuntimeError):
    """The path could not go on (minimum step reached); .path holds the records so far."""

    def __init__(self, message, path):
        super().__init__(message)
        self.path = path


class DiscretisationError(ContinuationError):
    """A state the discretisation cannot be trusted at: negative elastic energy, a stress-free
    start with negative Hessian directions (not coercive), or a non-finite energy."""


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
    """A move the driver makes next that is not a regular step from the last accepted state:
    the method ``_<action>(**args, **arrays)`` (arrays: full dof arrays it starts from), at
    ``parameter`` from ``state`` if given (e.g. the branch switch past a located critical
    point). It goes into the checkpoint before it is taken, so a restart makes the same move
    from the same states instead of stepping afresh."""

    action: str
    args: dict = field(default_factory=dict)
    arrays: dict = field(default_factory=dict)
    parameter: float | None = None
    state: np.ndarray | None = None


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
    a figure), besides its adaptive steps; min_step: a step cut below min_step times the
    distance travelled from the start (times the first step at the start) ends the path;
    switch_offset: a branch switch starts at parameter_c + switch_offset (parameter_c -
    start), just past the located critical point, where few directions are negative and the
    buckled branch is near, then 4 and 16 times as far if no stable branch is found there
    (never past the step that crossed it); max_step_rel: if set,
    no step exceeds this multiple of the distance from the start (steps then grow
    geometrically from a critical point near the start, whatever its scale); newton_reuse:
    Newton solves with the last Hessian factor as a preconditioner (False: a factorisation
    per Newton iteration); mode_search_reuse: SLEPc's shift-invert at 0 uses the Hessian's
    factor (False: its own); predictor: 'tangent' (dq/dparameter from the state's factor, when
    the stability check made it) or 'secant' (through the last two states of the branch)."""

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
    switch_offset: float = 0.25
    max_step_rel: float | None = None
    newton_reuse: bool = True
    mode_search_reuse: bool = True
    predictor: str = "tangent"


@dataclass
class Path:
    """The followed path: records (accepted states), critical parameters and switch attempts."""

    records: list = field(default_factory=list)
    critical: list = field(default_factory=list)
    switches: list = field(default_factory=list)

    def as_dict(self):
        return {"records": [asdict(r) for r in self.records], "critical": self.critical,
                "switches": [asdict(s) for s in self.switches]}

    def work_by_kind(self) -> dict:
        """{record kind: {"states", "assemblies", "factorisations", ...}} summed over the records
        (the work spent reaching each), steps reached by an energy descent as kind "descent"."""
        out = {}
        for r in self.records:
            kind = "descent" if r.kind == "step" and "energy descent" in r.note else r.kind
            row = out.setdefault(kind, {"states": 0})
            row["states"] += 1
            for k, v in r.extra.get("work", {}).items():
                row[k] = row.get(k, 0) + v
        return out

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
        self.hessian = Hessian(problem, reuse_for_modes=self.opts.mode_search_reuse)
        self.solver = NewtonSolver(problem, hessian=self.hessian, options={**newton, **(newton_options or {})},
                                   max_update=self.opts.newton_max_update, reuse=self.opts.newton_reuse)
        scale = problem.force_scale() * mesh_size(problem.mesh)
        self.energy_tol = ENERGY_TOL_REL * scale  # elastic energies below -energy_tol are not coercive
        self.path = Path()
        self._t0 = time.perf_counter()
        self._previous = self._last = None
        self.stopped = False  # True when the path ended at an instability (stop_at_instability)
        if self.opts.predictor not in ("tangent", "secant"):
            raise ValueError(f"unknown predictor {self.opts.predictor!r} (tangent or secant)")
        if self.opts.method not in ("natural", "arclength"):
            raise ValueError(f"unknown continuation method {self.opts.method!r} (natural or arclength)")
        self.arclength = ArclengthSolver(problem, parameter, self.solver) if self.opts.method == "arclength" else None
        self._tangent = self._ds = self._ds0 = None

    # --------------------------------------------------------------- helpers
    def counts(self) -> dict:
        """Work done so far: accepted states, Hessian assemblies and LDL^T factorisations (those
        of the energy descents' shifted matrices apart), Jacobian actions (Krylov products) and
        Newton iterations. Every rank has the same numbers."""
        h, s = self.hessian, self.solver
        return {"accepted_states": len(self.path.records), "assemblies": h.assemblies,
                "factorisations": h.factorisations, "shifted_factorisations": h.shifted_factorisations,
                "jacobian_actions": s.action.count if s.action is not None else 0,
                "newton_iterations": s.iterations_total}

    @property
    def value(self) -> float:
        return float(self.parameter.value)

    def _set(self, v):
        self.parameter.value = v

    def _record(self, kind, its, inertia, note="", extra=None) -> StepRecord:
        """The record of the current (converged) state; raises DiscretisationError for a
        non-finite energy or a negative elastic energy, which no reported state may have."""
        neg, zero = (inertia.negative, inertia.zero) if inertia is not None else (-1, -1)
        energy, elastic = self.problem.energy(), self.problem.elastic_energy()
        if not (np.isfinite(energy) and np.isfinite(elastic)):
            raise DiscretisationError(f"non-finite energy ({energy}) at {self.name} = {self.value:.6g}", self.path)
        if elastic < -self.energy_tol:
            raise DiscretisationError(
                f"negative elastic energy {elastic:.4g} at {self.name} = {self.value:.6g}: the discretisation is "
                f"not coercive here (koiter/fvk: raise the interior penalty, option penalty; or refine the mesh)",
                self.path)
        stable = inertia is not None and inertia.stable
        rec = StepRecord(len(self.path.records), kind, self.value, its, neg, zero, energy,
                         max_deflection(self.problem), stable, time.perf_counter() - self._t0, note, extra or {})
        return rec

    def _accept(self, rec, branch_changed=False, then: Decision | None = None):
        """Report ``rec`` (the current state) and checkpoint it, with ``then`` if the driver's
        next move is not a regular step from it."""
        work = {k: v for k, v in self.counts().items() if k != "accepted_states"}
        mark = getattr(self, "_work_mark", {k: 0 for k in work})
        rec.extra["work"] = {k: work[k] - mark.get(k, 0) for k in work}  # spent since the previous state
        self._work_mark = work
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
        have: the path, the next step, the predictor's previous state, the arclength tangent,
        the Hessian's Dirichlet diagonal and ``then``, the move it makes next (if not a
        regular step)."""
        if not self.opts.checkpoint_dir:
            return
        value, state = self._last if self._last is not None else (self.value, self.problem.q.x.array)
        meta = {"parameter": value, "step": self.step, "path": self.path.as_dict(), "start": self.start,
                "previous_parameter": None if self._previous is None else self._previous[0],
                "hessian_diag": self.hessian.diag}
        extra = {} if self._previous is None else {"previous": self._previous[1]}
        if self._tangent is not None:
            meta["arclength"] = {"ds": self._ds, "ds0": self._ds0, "c2": self.arclength.c2, "t_lam": self._tangent.lam}
            extra["tangent"] = self._tangent.q
        if then is not None:
            meta["then"] = {"action": then.action, "args": then.args, "parameter": then.parameter,
                            "arrays": sorted(then.arrays)}
            extra.update({f"then_{k}": a for k, a in then.arrays.items()})
            if then.state is not None:
                extra["then_state"] = then.state
        checkpoint.save(self.opts.checkpoint_dir, self.problem, meta, extra, state=state)

    def _take(self, d: Decision):
        """Make move ``d``: from its state and parameter (if given), ``_<action>(**args, **arrays)``."""
        if d.state is not None:
            self._set(d.parameter)
            self.problem.q.x.array[:] = d.state
            self.problem.q.x.scatter_forward()
        getattr(self, "_" + d.action)(**d.args, **d.arrays)

    def _decide(self, d: Decision):
        """Checkpoint move ``d``, then make it."""
        self._checkpoint(then=d)
        self._take(d)

    @staticmethod
    def _decision(meta) -> Decision | None:
        """The move a checkpoint's meta says comes next (None: a regular step)."""
        t = meta.get("then")
        if t is None:
            return None
        ex = meta["extra"]
        return Decision(t["action"], t["args"], {k: ex[f"then_{k}"] for k in t["arrays"]}, t["parameter"],
                        ex.get("then_state"))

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
        options.checkpoint_dir, resume after its last accepted state, making first the move it
        holds (if any). Returns the Path."""
        o = self.opts
        self.step = o.step
        resumed = restart and o.checkpoint_dir and checkpoint.exists(o.checkpoint_dir)
        self.start = self.value
        then = None
        if resumed:
            meta = checkpoint.load(o.checkpoint_dir, self.problem)
            self._set(meta["parameter"])
            self.step = meta["step"]
            self.path = Path.from_dict(meta["path"])
            self.start = meta.get("start", self.path.records[0].parameter if self.path.records else self.start)
            self._last = (self.value, self.problem.q.x.array.copy()) if self.path.records else None
            self._t0 = time.perf_counter() - (self.path.records[-1].seconds if self.path.records else 0.0)
            if meta.get("hessian_diag") is not None:
                self.hessian.diag = meta["hessian_diag"]
            then = self._decision(meta)
            if meta.get("previous_parameter") is not None:
                self._previous = (meta["previous_parameter"], meta["extra"]["previous"])
            if "arclength" in meta and self.arclength is not None:
                a = meta["arclength"]
                self._ds, self._ds0, self.arclength.c2 = a["ds"], a["ds0"], a["c2"]
                self._tangent = Tangent(meta["extra"]["tangent"], a["t_lam"])
        self.progress = Progress(self.problem.comm, self.start, stop,
                                 name=self.name, enabled=o.progress)
        try:
            if resumed:
                if meta["note"]:
                    self.progress.message(f"      {meta['note']}")
                then_text = f"; then {then.action}" if then else ""
                self.progress.message(f"resumed from checkpoint at {self.name} = {self.value:.6g} "
                                      f"({len(self.path.records)} states{then_text})")
                self.problem.after_step()
                # the uninterrupted run's next Newton solve preconditions with this state's
                # factor (its stability check): factor it again, so the resumed path is the same
                self._inertia()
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
                self._check_coercive_start(inertia)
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
        """The state Newton starts from at ``trial``: the tangent predictor q + (trial - value)
        dq/dparameter when the Hessian's factor is of the current state (after its stability
        check: dq/dparameter costs two residuals and one solve, and gets the membrane stresses
        right to first order, so the lagged factor stays a good preconditioner); else the secant
        through the last two accepted states of the current branch; else the current state."""
        q = self.problem.q.x.array.copy()
        if self.opts.predictor == "tangent" and self.hessian.factor_is_current:
            return q + (trial - self.value) * self._tangent_q()
        if self._previous is None:
            return q
        lam_prev, q_prev = self._previous
        lam = self.value
        if lam == lam_prev:
            return q
        return q + (trial - lam) / (lam - lam_prev) * (q - q_prev)

    def _tangent_q(self):
        """dq/dparameter = -H^-1 dR/dparameter at the current state (a full dof array), with the
        current factor; dR/dparameter by a central difference."""
        from leafshell.compat import dolfinx

        prob, lam = self.problem, self.value
        d = 1e-6 * max(abs(lam), abs(self.opts.step))
        rp = prob.assemble_residual(None)
        self._set(lam + d)
        prob.assemble_residual(rp)
        self._set(lam - d)
        rm = prob.assemble_residual(None)
        self._set(lam)
        rp.axpy(-1.0, rm)
        rp.scale(-1.0 / (2 * d))
        rp.array[self.hessian.dirichlet_rows] = 0.0
        t = dolfinx.fem.Function(prob.V)
        self.hessian.solve(rp, t.x.petsc_vec)
        t.x.scatter_forward()
        for v in (rp, rm):
            v.destroy()
        return t.x.array.copy()

    def _advance(self, stop):
        o = self.opts
        lam = self.value
        q_lo = self.problem.q.x.array.copy()
        was_stable = not self.path.records or self.path.records[-1].stable
        self.step = self._capped(self.step)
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
            if self.step < self._min_step():
                raise ContinuationError(f"minimum step {self._min_step():.3g} reached at {self.name} = {lam:.6g}",
                                        self.path) from exc
            return
        inertia = self._inertia()
        # the next step is chosen before the state is accepted, so the checkpoint holds it
        self.step = self._capped(float(np.clip(self.step * step_factor(res.iterations, o.target_its),
                                               self._min_step(), o.max_step)))
        if inertia is not None and was_stable and inertia.negative > 0 and (o.switch or o.stop_at_instability):
            self._bifurcate(lam, q_lo, trial, res)
        elif inertia is not None and inertia.negative > 0 and o.switch:  # still unstable: try again further along
            self._decide(Decision("switch", {"its": res.iterations}, parameter=trial,
                                  state=self.problem.q.x.array.copy()))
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
        """Stability lost between lo (stable, state q_lo) and hi: locate the critical parameter
        (leafshell.solve.locate: regula falsi on the eigenvalue nearest zero, inside the
        inertia's bracket), then switch branch."""
        o = self.opts
        q_trial, trial, its_trial = self.problem.q.x.array.copy(), hi, res_hi.iterations
        q_hi = q_trial
        mu_hi = self._nearest_zero_eigenvalue(negative=True)
        self._set(lo)
        self.problem.q.x.array[:] = q_lo
        inertia_lo = self.hessian.inertia()
        bracket = CriticalBracket(lo, hi, o.bisect_rtol, self._nearest_zero_eigenvalue(negative=False), mu_hi)
        while not bracket.done():
            point = bracket.next_point()
            try:
                self._solve_at(point, q_lo + (point - lo) / (hi - lo) * (q_hi - q_lo))
            except NotConverged:
                try:
                    self._solve_at(point, q_lo)
                except NotConverged:
                    self.progress.message(f"      critical point search stopped: Newton failed at {self.name} = {point:.6g}")
                    break
            inertia = self.hessian.inertia()
            stable = inertia.negative == 0
            bracket.update(point, stable, self._nearest_zero_eigenvalue(negative=not stable))
            if stable:
                lo, q_lo, inertia_lo = point, self.problem.q.x.array.copy(), inertia
            else:
                hi, q_hi = point, self.problem.q.x.array.copy()
        critical = 0.5 * (lo + hi)
        self.path.critical.append({"parameter": critical, "bracket": [lo, hi], "kind": "bifurcation",
                                   "bisected": bool(bracket.done()), "evaluations": bracket.evaluations})
        self.progress.message(f"      stability lost: critical {self.name} = {critical:.6g} (bracket [{lo:.6g}, {hi:.6g}], "
                              f"{bracket.evaluations} states)")
        # the stable side is a valid state: report it (its inertia is the one computed there)
        self._set(lo)
        self.problem.q.x.array[:] = q_lo
        self.problem.q.x.scatter_forward()
        then = None if o.stop_at_instability else Decision(
            "switch_past", {"critical": critical, "hi": hi, "trial": trial, "its_trial": its_trial},
            {"q_hi": q_hi, "q_trial": q_trial})
        self._accept(self._record("bisect", 0, inertia_lo, note="last stable before instability"),
                     branch_changed=True, then=then)
        if o.stop_at_instability:
            self.stopped = True
            return
        self._take(then)

    def _nearest_zero_eigenvalue(self, negative: bool):
        """The Hessian's eigenvalue nearest zero of the given sign at the current state (None
        if the mode search returns none)."""
        modes = self.hessian.lowest_modes(1, n_negative=1 if negative else None)
        values = [m[0] for m in modes if (m[0] < 0) == negative]
        if not values:
            return None
        return max(values) if negative else min(values)

    def _switch_past(self, critical, hi, q_hi, trial, q_trial, its_trial):
        """Switch branch from just past ``critical``: at critical + f (critical - start) for f =
        switch_offset, 4 and 16 times it in turn, until one switch succeeds (never before hi,
        the bracket's unstable end, nor past trial, the end of the step that crossed it; each
        from the unstable state there, by Newton from the state at hi). Close past the critical
        point few directions are negative and the new branch follows the critical mode, but in
        a thin shell its energy is then barely below the unstable state's; further on the
        separation is clear. The last point tried is recorded if none succeeds."""
        o = self.opts
        dist = abs(critical - self.start)
        offsets = [o.switch_offset * 4**k for k in range(SWITCH_TRIES)]
        for k, offset in enumerate(offsets):
            lam_s = min(trial, max(hi, critical + offset * dist))
            last = lam_s >= trial or k == len(offsets) - 1
            its = its_trial
            if lam_s < trial:
                try:
                    its = self._solve_at(lam_s, q_hi).iterations
                except NotConverged:
                    lam_s, last = trial, True
            if lam_s >= trial:
                self._set(trial)
                self.problem.q.x.array[:] = q_trial
                self.problem.q.x.scatter_forward()
            if self._attempt_switch():
                self._accept_switch(its)
                return
            if last:
                self._accept(self._record("step", its, self.hessian.inertia(), note="UNSTABLE: no stable branch found"))
                return
            self.progress.message(f"      no stable branch at {self.name} = {lam_s:.6g}; trying further past the critical point")

    def _capped(self, step: float) -> float:
        """``step`` within max_step_rel times the distance from the start (when set and away
        from the start)."""
        dist = abs(self.value - self.start)
        if self.opts.max_step_rel is None or dist == 0:
            return step
        return min(step, self.opts.max_step_rel * dist)

    def _min_step(self) -> float:
        """The smallest step before the path gives up: min_step relative to the distance from
        the start (to the first step at the start)."""
        return self.opts.min_step * (abs(self.value - self.start) or self.opts.step)

    def _check_coercive_start(self, inertia):
        """A stress-free start (no elastic energy) with a negative direction means the
        discretisation is not coercive: DiscretisationError, never a path from it."""
        if inertia is None or inertia.negative == 0:
            return
        if self.problem.elastic_energy() <= self.energy_tol:
            raise DiscretisationError(
                f"the stress-free start ({self.name} = {self.value:.6g}) has {inertia.negative} negative Hessian "
                f"direction(s): the discretisation is not coercive (koiter/fvk: raise the interior penalty, option "
                f"penalty; check the parameterisation of the reference surface)", self.path)

    def _bifurcate_at_start(self, rec):
        self.progress.message(f"      start state unstable ({rec.negative} negative directions): switching")
        self._decide(Decision("switch", {"its": rec.newton_its}, parameter=self.value,
                              state=self.problem.q.x.array.copy()))

    def _switch(self, its):
        """Try to leave the current unstable state for a stable branch; record the outcome."""
        if self._attempt_switch():
            self._accept_switch(its)
        else:
            self._accept(self._record("step", its, self.hessian.inertia(), note="UNSTABLE: no stable branch found"))

    def _accept_switch(self, its):
        self.step = self._capped(self.opts.step)  # the new branch's slope is unknown: start it with the first step
        self._accept(self._record("switch", its, self.hessian.inertia(), note="switched onto a stable branch"),
                     branch_changed=True)

    def _attempt_switch(self) -> bool:
        """Branch switching from the current unstable state along its negative modes (see
        branch_switch); True with the stable state in problem.q, else the state is restored."""
        o = self.opts
        n_neg = self.hessian.inertia().negative
        modes = [m for m in self.hessian.lowest_modes(o.n_modes, n_negative=n_neg) if m[0] < 0][: o.n_modes]
        self.progress.message("      critical modes: " + ", ".join(f"{m[0]:.3e}" for m in modes))

        def report(att):
            self.path.switches.append(att)
            self.progress.message(f"      switch mode {att.mode} sign {att.sign:+d} amplitude {att.amplitude:.3g}: "
                                  f"{att.reason} (negative {att.negative}, energy {att.energy:.7g})")

        ok, _ = switch_branch(self.problem, self.solver, self.hessian, modes, a_min=o.switch_amplitude[0],
                              a_max=o.switch_amplitude[1], energy_tol=self.energy_tol, report=report)
        return ok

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
