"""Path following in one scalar parameter with a stability check at every converged state.

The parameter is any dolfinx Constant the energy depends on (the shrinkage eps0, or a
problem's load_factor). The driver (Continuation) starts the path, hands each step to its
stepper (natural: Newton at a fixed parameter with bisection and branch switching,
leafshell.solve.natural; or pseudo-arclength through limit points, leafshell.solve.arclength),
computes the inertia of the constrained Hessian at every converged state, records and
checkpoints the states, and refuses states it cannot trust (DiscretisationError). An
unstable state is never reported as stable.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from leafshell.solve import checkpoint
from leafshell.solve.arclength import ArclengthStepper
from leafshell.solve.descent import minimize
from leafshell.solve.natural import NaturalStepper
from leafshell.meshing.extent import mesh_size
from leafshell.solve.newton import NewtonSolver, NotConverged
from leafshell.solve.path import (ContinuationError, Decision, DiscretisationError, Path, StepRecord,
                                  max_deflection)
from leafshell.solve.progress import Progress
from leafshell.solve.stability import Hessian

import numpy as np
from mpi4py import MPI

__all__ = ["Continuation", "ContinuationError", "ContinuationOptions", "Decision", "DiscretisationError", "Path",
           "StepRecord", "max_deflection"]

# an elastic energy below -ENERGY_TOL_REL times the problem's energy scale (force scale x
# mesh size: the membrane stiffness integrated over the surface) is not round-off
ENERGY_TOL_REL = 1e-14


@dataclass
class ContinuationOptions:
    """Options of a Continuation. Parameter-valued options are in the parameter's units.

    Attributes:
        step, min_step, max_step: first step, and bounds; a step cut below min_step times the
            distance travelled from the start (times the first step at the start) ends the path.
        max_step_rel: if set, no step exceeds this multiple of the distance from the start.
        target_its: Newton iterations per step aimed at (the step adapts to the count).
        max_steps: bound on accepted steps.
        stations: parameter values the path lands on exactly, besides its adaptive steps.
        stability: check the inertia at every state (off: no state is reported stable).
        bisect_rtol: relative bracket width to which a critical parameter is located.
        stop_at_instability: end the path once the first critical parameter is located (the
            last reported state is then the last stable one).
        switch: switch branch at instabilities; n_modes: critical modes computed for it.
        switch_amplitude: (min, max) amplitudes tried along a normalised mode (length units).
        switch_offset: a switch starts at parameter_c + switch_offset (parameter_c - start), then
            4 and 16 times as far if no stable branch is found (never past the step that crossed it).
        method: 'natural' (Newton at a fixed parameter; branch switching) or 'arclength'
            (pseudo-arclength through limit points; states past one are reported unstable;
            critical points are recorded, not switched at).
        descent: when Newton fails on a step, try an energy descent from the last state before
            cutting the step (finds the state a fold of the branch snaps to); descent_max_it:
            its iterations (crossing a fold of the default leaf took 122); descent_step: if
            set, only for steps up to this size.
        newton_max_it: Newton iterations per solve before it counts as failed
            (-leafshell_snes_max_it overrides).
        newton_divergence: Newton fails as soon as its residual norm exceeds this multiple of
            its first one (None: off).
        newton_stall: Newton fails once this many iterations in a row lowered its residual norm
            below none before them (None: off; see NewtonSolver).
        newton_max_update: limit on the largest entry of each Newton update (units of the
            unknowns; None: off; see NewtonSolver).
        newton_reuse: Newton preconditions with the last Hessian factor (False, the default:
            a factorisation per Newton iteration, measured faster on the leaf and the semi-cylinder).
        mode_search_reuse: SLEPc's shift-invert at 0 uses the Hessian's factor (False: its own).
        predictor: 'tangent' (dq/dparameter from the state's factor: the stability check's, or
            factored for it past a branch's first state) or 'secant' (through the last two
            states of the branch); see NaturalStepper.predict.
        tangent_reuse: with the stability check off, the tangent predictor solves with the
            factor of the last Newton iterate (one update from the converged state) instead of
            factoring the converged state: one assembly and factorisation fewer per step; the
            tangent is that much off (the semi-cylinder: the same steps, 90 assemblies against
            98; the rolled strip of tests/test_continuation.py: tangents 0.2 % off, one step
            more, 64 against 68). False: the converged state's own factor. With the check on,
            the converged state's factor is there anyway (no change).
        checkpoint_dir: where to write a checkpoint after every accepted state (and before
            every move that is not a regular step from it, see Decision); None: none.
        progress: print a line per state.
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
    descent_max_it: int = 200
    descent_step: float | None = None
    stations: tuple = ()
    newton_max_it: int = 25
    newton_divergence: float | None = None
    newton_stall: int | None = None
    newton_max_update: float | None = None
    switch_offset: float = 0.25
    max_step_rel: float | None = None
    newton_reuse: bool = False
    mode_search_reuse: bool = True
    predictor: str = "tangent"
    tangent_reuse: bool = True



class Continuation:
    """Follow ``problem`` as ``parameter`` (a dolfinx Constant) goes from its value to ``stop``.

    Args:
        problem: a ShellProblem (or any problem with its interface).
        parameter: the dolfinx Constant followed (e.g. a leaf's eps0 or problem.load_factor).
        options: ContinuationOptions (default: its defaults).
        on_state: called as on_state(problem, record) at every accepted state; a dict it
            returns goes into record.extra (measurements go there).
        newton_options: PETSc options for the Newton solver (prefix leafshell_).
        name: the parameter's name in progress lines and messages.

    Call run(stop) for the Path. The caller must read each record's ``stable`` (and the
    path's ``critical`` points): a reported state is converged, but not always stable.
    """

    def __init__(self, problem, parameter, *, options: ContinuationOptions | None = None, on_state=None,
                 newton_options=None, name="parameter"):
        self.problem = problem
        self.parameter = parameter
        self.opts = options or ContinuationOptions()
        self.on_state = on_state
        self.name = name
        if self.opts.predictor not in ("tangent", "secant"):
            raise ValueError(f"unknown predictor {self.opts.predictor!r} (tangent or secant)")
        if self.opts.method not in ("natural", "arclength"):
            raise ValueError(f"unknown continuation method {self.opts.method!r} (natural or arclength)")
        newton = {"snes_max_it": self.opts.newton_max_it}
        if self.opts.newton_divergence is not None:
            newton["snes_divergence_tolerance"] = self.opts.newton_divergence
        self.hessian = Hessian(problem, reuse_for_modes=self.opts.mode_search_reuse)
        self.solver = NewtonSolver(problem, hessian=self.hessian, options={**newton, **(newton_options or {})},
                                   max_update=self.opts.newton_max_update, reuse=self.opts.newton_reuse,
                                   stall=self.opts.newton_stall)
        scale = problem.force_scale() * mesh_size(problem.mesh)
        self.energy_tol = ENERGY_TOL_REL * scale  # elastic energies below -energy_tol are not coercive
        self.path = Path()
        self.step = self.opts.step  # the next step (in the parameter)
        self.start = self.value  # the parameter at the path's start
        self.stopped = False  # True when the path ended at an instability (stop_at_instability)
        self.progress = Progress(problem.comm, self.start, self.start, name=name, enabled=False)
        self.stepper = ArclengthStepper(self) if self.opts.method == "arclength" else NaturalStepper(self)
        self._t0 = time.perf_counter()
        self._last = None  # (parameter, state) of the last accepted state
        self._work_mark = None  # counts() at the last accepted state
        self._solved = None  # (state key, factor key) at the end of the last converged Newton solve
        self.tangent_reuses = 0  # tangent predictors solved with a converged solve's last factor

    def destroy(self):
        """Free the PETSc objects of the Newton solver and the Hessian (collective); the path's
        records stay. Under MPI call it when done with the continuation (or use it as a context
        manager): objects on a communicator of more than one rank wait in PETSc's garbage, and
        with them the problem, its mesh and their MPI communicators."""
        from petsc4py import PETSc

        arclength = getattr(self.stepper, "solver", None)
        if arclength is not None:
            arclength.destroy()
        self.solver.destroy()
        self.hessian.destroy()
        PETSc.garbage_cleanup(self.problem.comm)  # what else waits there (collective)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()
        return False

    # --------------------------------------------------------------- state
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
        """The parameter's current value."""
        return float(self.parameter.value)

    def set_value(self, v):
        self.parameter.value = v

    def set_state(self, value, state):
        """Put the problem at parameter ``value`` and state ``state`` (a full local dof array,
        ghosts included, e.g. a copy of problem.q.x.array)."""
        self.set_value(value)
        self.problem.q.x.array[:] = state
        self.problem.q.x.scatter_forward()

    def inertia(self):
        """The Hessian's inertia at the current state (None with options.stability off)."""
        return self.hessian.inertia() if self.opts.stability else None

    def record(self, kind, its, inertia, note="", extra=None) -> StepRecord:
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
        return StepRecord(len(self.path.records), kind, self.value, its, neg, zero, energy,
                          max_deflection(self.problem), stable, time.perf_counter() - self._t0, note, extra or {})

    def accept(self, rec, branch_changed=False, then: Decision | None = None):
        """Report ``rec`` (the current state) and checkpoint it, with ``then`` if the driver's
        next move is not a regular step from it."""
        work = {k: v for k, v in self.counts().items() if k != "accepted_states"}
        mark = self._work_mark or {k: 0 for k in work}
        rec.extra["work"] = {k: work[k] - mark.get(k, 0) for k in work}  # spent since the previous state
        self._work_mark = work
        self.stepper.accepted(self._last, branch_changed)
        self._last = (self.value, self.problem.q.x.array.copy())
        self.problem.after_step()
        if self.on_state is not None:
            extra = self.on_state(self.problem, rec)
            if extra:
                rec.extra.update(extra)
        self.path.records.append(rec)
        self.progress.line(rec)
        self.checkpoint(then)

    def checkpoint(self, then: Decision | None = None):
        """Checkpoint the last accepted state with all the driver needs to go on as it would
        have: the path, the next step, the stepper's state (predictor, tangent), the Hessian's
        Dirichlet diagonal and ``then``, the move it makes next (if not a regular step)."""
        if not self.opts.checkpoint_dir:
            return
        value, state = self._last if self._last is not None else (self.value, self.problem.q.x.array)
        meta = {"parameter": value, "step": self.step, "path": self.path.as_dict(), "start": self.start,
                "hessian_diag": self.hessian.diag}
        extra = {}
        self.stepper.save(meta, extra)
        if self._tangent_factor_valid() and self.problem.comm.allreduce(
                bool(np.array_equal(state, self.problem.q.x.array)), op=MPI.LAND):
            extra["tangent_iterate"] = self.hessian.factored_state  # restart: the same tangent
        if then is not None:
            meta["then"] = {"action": then.action, "args": then.args, "parameter": then.parameter,
                            "arrays": sorted(then.arrays)}
            extra.update({f"then_{k}": a for k, a in then.arrays.items()})
            if then.state is not None:
                extra["then_state"] = then.state
        checkpoint.save(self.opts.checkpoint_dir, self.problem, meta, extra, state=state)

    def take(self, d: Decision):
        """Make move ``d``: from its state and parameter (if given), the stepper's
        ``<action>(**args, **arrays)``."""
        if d.state is not None:
            self.set_state(d.parameter, d.state)
        getattr(self.stepper, d.action)(**d.args, **d.arrays)

    def decide(self, d: Decision):
        """Checkpoint move ``d``, then make it."""
        self.checkpoint(then=d)
        self.take(d)

    @staticmethod
    def _decision(meta) -> Decision | None:
        """The move a checkpoint's meta says comes next (None: a regular step)."""
        t = meta.get("then")
        if t is None:
            return None
        ex = meta["extra"]
        return Decision(t["action"], t["args"], {k: ex[f"then_{k}"] for k in t["arrays"]}, t["parameter"],
                        ex.get("then_state"))

    # --------------------------------------------------------------- solves
    def solve_at(self, value, q_start, divergence_test=True):
        """Newton at ``value`` from q_start; returns NewtonResult or raises NotConverged (state restored)."""
        self.problem.q.x.array[:] = q_start
        self.set_value(value)
        self._solved = None
        try:
            res = self.solver.solve(divergence_test=divergence_test)
        except NotConverged:
            self.problem.q.x.array[:] = q_start
            raise
        if res.iterations > 0 and not self.solver.reuse and self.opts.tangent_reuse:
            # exact Newton factored at every iterate: the factor is the last one's
            self._solved = (self.problem.state_key(), self.hessian.factor_key)
        return res

    def factor_for_tangent(self):
        """Have a factor for the tangent predictor at the current state: the Hessian's there
        (no work after a stability check), or, with options.tangent_reuse, the one of the last
        iterate of the Newton solve that ended here, if nothing changed since (one update,
        within Newton's tolerance, away: a predictor, never an inertia). Collective."""
        if not self.hessian.factor_is_current and self._tangent_factor_valid():
            self.tangent_reuses += 1
            return
        self.hessian.factor()

    def _tangent_factor_valid(self) -> bool:
        """Whether the factor is the last Newton iterate's and the state that solve's end (collective)."""
        mark = self._solved  # the same (None or not) on every rank
        return mark is not None and self.hessian.factor_is_of(mark[1], mark[0])

    def _restore_tangent_factor(self, iterate):
        """Factor at a checkpoint's last Newton iterate, as the uninterrupted run had it."""
        state = self.problem.q.x.array.copy()
        self.set_state(self.value, iterate)
        self.hessian.factor()
        self.set_state(self.value, state)
        self._solved = (self.problem.state_key(), self.hessian.factor_key)

    def descend_at(self, value, q_start):
        """Energy descent (leafshell.solve.descent) from q_start at ``value``, polished by Newton.
        Finds the local minimum the state falls into, also past a fold of the followed branch
        (a snap). Returns the Newton result (iterations include the descent's) or raises
        NotConverged with the state restored."""
        self.problem.q.x.array[:] = q_start
        self.set_value(value)
        d = minimize(self.problem, self.hessian, max_it=self.opts.descent_max_it, rtol=1e-6)
        # no divergence test: from the descent's tiny residual any wobble would read as 100-fold growth
        try:
            res = self.solve_at(value, self.problem.q.x.array.copy(), divergence_test=False)
        except NotConverged:
            self.set_state(value, q_start)  # not the descent's end: it is no state of the path
            raise
        res.iterations += d.iterations
        return res

    def capped(self, step: float) -> float:
        """``step`` within max_step_rel times the distance from the start (when set and away
        from the start)."""
        dist = abs(self.value - self.start)
        if self.opts.max_step_rel is None or dist == 0:
            return step
        return min(step, self.opts.max_step_rel * dist)

    def min_step(self) -> float:
        """The smallest step before the path gives up: min_step relative to the distance from
        the start (to the first step at the start)."""
        return self.opts.min_step * (abs(self.value - self.start) or self.opts.step)

    # --------------------------------------------------------------- driver
    def run(self, stop, *, restart=False) -> Path:
        """Follow the path to ``stop`` and return it (also self.path).

        With restart=True and a checkpoint in options.checkpoint_dir, resume after its last
        accepted state, making first the move it holds (if any). Raises ContinuationError
        when the step falls below the minimum or max_steps is reached (its .path holds the
        states so far), DiscretisationError at a state that cannot be trusted."""
        o = self.opts
        self.step = o.step
        resumed = restart and o.checkpoint_dir and checkpoint.exists(o.checkpoint_dir)
        self.start = self.value
        then = None
        if resumed:
            meta = checkpoint.load(o.checkpoint_dir, self.problem)
            self.set_value(meta["parameter"])
            self.step = meta["step"]
            self.path = Path.from_dict(meta["path"])
            self.start = meta.get("start", self.path.records[0].parameter if self.path.records else self.start)
            self._last = (self.value, self.problem.q.x.array.copy()) if self.path.records else None
            self._t0 = time.perf_counter() - (self.path.records[-1].seconds if self.path.records else 0.0)
            if meta.get("hessian_diag") is not None:
                self.hessian.diag = meta["hessian_diag"]
            then = self._decision(meta)
            self.stepper.restore(meta)
        self.progress = Progress(self.problem.comm, self.start, stop, name=self.name, enabled=o.progress)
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
                self.inertia()
                if "tangent_iterate" in meta["extra"] and self.opts.tangent_reuse:
                    self._restore_tangent_factor(meta["extra"]["tangent_iterate"])
                if then is not None:
                    self.take(then)
            else:
                self._start()
            for target in sorted(s for s in o.stations if self.value < s < stop) + [stop]:
                while not self.stopped and self.value < target * (1 - 1e-12) - 1e-15:
                    if len(self.path.records) >= o.max_steps:
                        raise ContinuationError(f"{o.max_steps} steps reached at {self.name} = {self.value:.6g} "
                                                f"before {stop:g}", self.path)
                    self.stepper.advance(target)
        finally:
            self.progress.close()
        return self.path

    def _start(self):
        """Converge the start state (by energy descent if Newton fails), check it, hand it to the stepper."""
        note = ""
        q_start = self.problem.q.x.array.copy()
        try:
            res = self.solve_at(self.value, q_start)
        except NotConverged:
            if not self.opts.descent:
                raise
            res = self.descend_at(self.value, q_start)
            note = "reached by energy descent (Newton alone failed)"
        inertia = self.inertia()
        rec = self.record("start", res.iterations, inertia, note=note)
        self._check_coercive_start(inertia)
        self.stepper.start(rec)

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
