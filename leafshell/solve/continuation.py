"""Path following in one scalar parameter with a stability check at every converged state.

The parameter is any dolfinx Constant the energy depends on (the shrinkage eps0, or a
problem's load_factor). The driver (Continuation) starts the path, hands each step to its
stepper (natural: Newton at a fixed parameter with bisection and branch switching,
leafshell.solve.natural; or pseudo-arclength through limit points, leafshell.solve.arclength),
computes the inertia of the constrained Hessian at every converged state, records and
checkpoints the states, and refuses states it cannot trust (DiscretisationError). An
unstable state is never reported as stable. A stepper sees the driver only through a
StepContext and answers each move with a StepResult, which the driver applies
(leafshell.solve.stepping).
"""

from __future__ import annotations

import time

import numpy as np
from mpi4py import MPI

from leafshell.meshing.extent import mesh_size
from leafshell.solve import checkpoint
from leafshell.solve.arclength import ArclengthStepper
from leafshell.solve.natural import NaturalStepper
from leafshell.solve.newton import NewtonSolver, NotConverged
from leafshell.solve.observer import ContinuationObserver, StateCallback, WorkCounter
from leafshell.solve.options import ContinuationOptions
from leafshell.solve.path import (ContinuationError, Decision, DiscretisationError, Path, StepRecord,
                                  max_deflection)
from leafshell.solve.progress import Progress
from leafshell.solve.stability import Hessian
from leafshell.solve.stepping import StepContext, StepResult

__all__ = ["Continuation", "ContinuationError", "ContinuationOptions", "Decision", "DiscretisationError", "Path",
           "StepRecord", "max_deflection"]

# an elastic energy below -ENERGY_TOL_REL times the problem's energy scale (force scale x
# mesh size: the membrane stiffness integrated over the surface) is not round-off
ENERGY_TOL_REL = 1e-14


class Continuation:
    """Follow ``problem`` as ``parameter`` (a dolfinx Constant) goes from its value to ``stop``.

    Args:
        problem: a ShellProblem (or any problem with its interface).
        parameter: the dolfinx Constant followed (e.g. a leaf's eps0 or problem.load_factor).
        options: ContinuationOptions (default: its defaults).
        observers: ContinuationObservers (leafshell.solve.observer), told of every state,
            checkpoint, decision and note, in this order, after the driver's work counter.
        on_state: shorthand for an observer with only on_state: called as
            on_state(problem, record) at every accepted state, before the observers; a dict it
            returns goes into record.extra (measurements go there).
        newton_options: PETSc options for the Newton solver (prefix leafshell_).
        name: the parameter's name in progress lines and messages.

    Raises:
        ValueError: for an unknown options.method, or options.release_at without the natural
            method and a positive release_amplitude.

    Call run(stop) for the Path. The caller must read each record's ``stable`` (and the
    path's ``critical`` points): a reported state is converged, but not always stable.
    """

    def __init__(self, problem, parameter, *, options: ContinuationOptions | None = None, observers=(),
                 on_state=None, newton_options=None, name="parameter"):
        self.problem = problem
        self.parameter = parameter
        self.opts = options or ContinuationOptions()
        self.name = name
        if self.opts.method not in ("natural", "arclength"):
            raise ValueError(f"unknown continuation method {self.opts.method!r} (natural or arclength)")
        if self.opts.release_at is not None and not (self.opts.method == "natural" and self.opts.release_amplitude > 0):
            raise ValueError("release_at needs the natural method and a release_amplitude > 0")
        newton = {"snes_max_it": self.opts.newton_max_it}
        if self.opts.newton_divergence is not None:
            newton["snes_divergence_tolerance"] = self.opts.newton_divergence
        self.hessian = Hessian(problem, reuse_for_modes=self.opts.mode_search_reuse)
        self.solver = NewtonSolver(problem, hessian=self.hessian, options={**newton, **(newton_options or {})},
                                   max_update=self.opts.newton_max_update, stall=self.opts.newton_stall)
        scale = problem.force_scale() * mesh_size(problem.mesh)
        self.energy_tol = ENERGY_TOL_REL * scale  # elastic energies below -energy_tol are not coercive
        self.path = Path()
        self.stopped = False  # True when the path ended at an instability (stop_at_instability)
        self.observers: list[ContinuationObserver] = [
            WorkCounter(self.counts), *([StateCallback(on_state)] if on_state is not None else []), *observers,
            Progress(problem.comm, enabled=self.opts.progress)]
        self.context = StepContext(problem, parameter, self.solver, self.hessian, self.opts, name=name,
                                   energy_tol=self.energy_tol, record=self.record,
                                   message=lambda text: self._notify("on_message", text))
        self.stepper = (ArclengthStepper if self.opts.method == "arclength" else NaturalStepper)(self.context)
        self._t0 = time.perf_counter()
        self._last = None  # (parameter, state) of the last accepted state

    def destroy(self):
        """Free the PETSc objects of the Newton solver, the Hessian and the stepper
        (collective); the path's records stay. Under MPI call it when done with the
        continuation (or use it as a context manager): objects on a communicator of more than
        one rank wait in PETSc's garbage, and with them the problem, its mesh and their MPI
        communicators."""
        from petsc4py import PETSc

        self.stepper.destroy()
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
        """Work done so far, the same numbers on every rank.

        Returns:
            {"accepted_states", "assemblies" (Hessian), "factorisations" (its LDL^T),
            "shifted_factorisations" (the energy descents' shifted matrices),
            "newton_iterations"}: counts since construction.
        """
        h = self.hessian
        return {"accepted_states": len(self.path.records), "assemblies": h.assemblies,
                "factorisations": h.factorisations, "shifted_factorisations": h.shifted_factorisations,
                "newton_iterations": self.solver.iterations_total}

    @property
    def value(self) -> float:
        """The parameter's current value (parameter units)."""
        return float(self.parameter.value)

    def record(self, kind, its, inertia, note="", extra=None) -> StepRecord:
        """The record of the current (converged) state, numbered as the next one of the path.

        Args:
            kind: 'start', 'step', 'bisect', 'switch' or 'release'.
            its: the Newton iterations that reached it.
            inertia: its Hessian's Inertia (None: not checked; the record is then not stable).
            note: a remark for the progress line and path.h5.
            extra: measurements for record.extra.

        Returns:
            The StepRecord (energy in the problem's units, seconds since the run's start).

        Raises:
            DiscretisationError: for a non-finite energy or a negative elastic energy, which no
                reported state may have.
        """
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

    def _accept(self, rec, branch_changed=False, then: Decision | None = None):
        """Report ``rec`` (the current state) and checkpoint it, with ``then`` if the driver's
        next move is not a regular step from it."""
        self.stepper.accepted(None if self._last is None else self._last[0], branch_changed)
        self._last = (self.value, self.problem.q.x.array.copy())
        self.context.last = rec
        self.problem.after_step()
        for observer in self.observers:
            extra = observer.on_state(self.problem, rec)
            if extra:
                rec.extra.update(extra)
        self.path.records.append(rec)
        self._checkpoint(then)

    def _notify(self, event: str, *args):
        """Call ``event`` (a ContinuationObserver method) of every observer."""
        for observer in self.observers:
            getattr(observer, event)(*args)

    def _checkpoint(self, then: Decision | None = None):
        """Checkpoint the last accepted state with all the driver needs to go on as it would
        have: the path, the next step, the stepper's state (predictor, tangent), the Hessian's
        Dirichlet diagonal and ``then``, the move it makes next (if not a regular step)."""
        if not self.opts.checkpoint_dir:
            return
        c = self.context
        value, state = self._last if self._last is not None else (self.value, self.problem.q.x.array)
        meta = {"parameter": value, "step": c.step, "path": self.path.as_dict(), "start": c.start,
                "hessian_diag": self.hessian.diag}
        extra = {}
        self.stepper.save(meta, extra)
        if c.tangent_factor_valid() and self.problem.comm.allreduce(
                bool(np.array_equal(state, self.problem.q.x.array)), op=MPI.LAND):
            extra["tangent_iterate"] = self.hessian.factored_state  # restart: the same tangent
        if then is not None:
            meta["then"] = {"action": then.action, "args": then.args, "parameter": then.parameter,
                            "arrays": sorted(then.arrays)}
            extra.update({f"then_{k}": a for k, a in then.arrays.items()})
            if then.state is not None:
                extra["then_state"] = then.state
        checkpoint.save(self.opts.checkpoint_dir, self.problem, meta, extra, state=state)
        self._notify("on_checkpoint", len(self.path.records) - 1, then)

    def _take(self, d: Decision) -> StepResult:
        """Make move ``d``: from its state and parameter (if given), the stepper's
        ``<action>(**args, **arrays)``; returns its result."""
        self._notify("on_decision", d)
        if d.state is not None:
            self.context.set_state(d.parameter, d.state)
        return getattr(self.stepper, d.action)(**d.args, **d.arrays)

    def _apply(self, result: StepResult):
        """Apply a stepper's result (see StepResult), then the results of the moves it names."""
        while result is not None:
            self.path.critical.extend(result.critical)
            self.path.switches.extend(result.switches)
            if result.step is not None:
                self.context.step = result.step
            if result.failure is not None:
                raise ContinuationError(result.failure, self.path)
            if result.record is not None:
                self._accept(result.record, result.branch_changed, then=result.then)
            elif result.then is not None:
                self._checkpoint(then=result.then)
            if result.stop:
                self.stopped = True
                return
            result = self._take(result.then) if result.then is not None else None

    @staticmethod
    def _decision(meta) -> Decision | None:
        """The move a checkpoint's meta says comes next (None: a regular step)."""
        t = meta.get("then")
        if t is None:
            return None
        ex = meta["extra"]
        return Decision(t["action"], t["args"], {k: ex[f"then_{k}"] for k in t["arrays"]}, t["parameter"],
                        ex.get("then_state"))

    # --------------------------------------------------------------- driver
    def run(self, stop, *, restart=False) -> Path:
        """Follow the path from the parameter's value to ``stop`` (collective).

        Args:
            stop: the parameter's end value (parameter units, above its value): a leaf run's
                eps0_max. The driver is generic over its parameter, so the name is its own.
            restart: with a checkpoint in options.checkpoint_dir, resume after its last
                accepted state, making first the move it holds (if any).

        Returns:
            The Path (also self.path). The caller must check each record's ``stable`` and the
            path's ``critical`` points; ``self.stopped`` says the path ended at an instability
            (options.stop_at_instability).

        Raises:
            ContinuationError: the step fell below the minimum or max_steps was reached (its
                .path holds the states so far).
            DiscretisationError: at a state that cannot be trusted.
            NotConverged: the start state converged neither by Newton nor by energy descent.
        """
        o, c = self.opts, self.context
        c.step = o.step
        resumed = restart and o.checkpoint_dir and checkpoint.exists(o.checkpoint_dir)
        c.start = self.value
        then = None
        if resumed:
            meta = checkpoint.load(o.checkpoint_dir, self.problem)
            then = self._resume(meta)
        self._notify("on_run", self.problem, c.start, stop, self.name)
        try:
            if resumed:
                self._restart(meta, then)
            else:
                self._start()
            stations = {*o.stations, *([o.release_at] if o.release_at is not None else [])}
            for target in sorted(s for s in stations if self.value < s < stop) + [stop]:
                while not self.stopped and self.value < target * (1 - 1e-12) - 1e-15:
                    if len(self.path.records) >= o.max_steps:
                        raise ContinuationError(f"{o.max_steps} steps reached at {self.name} = {self.value:.6g} "
                                                f"before {stop:g}", self.path)
                    self._apply(self.stepper.advance(target))
        finally:
            self._notify("on_end", self.path)
        return self.path

    def _resume(self, meta) -> Decision | None:
        """The driver's and the stepper's state from a checkpoint's ``meta`` (the problem
        already holds its state); returns the move it holds (None: a regular step)."""
        c = self.context
        c.set_value(meta["parameter"])
        c.step = meta["step"]
        self.path = Path.from_dict(meta["path"])
        records = self.path.records
        c.start = meta.get("start", records[0].parameter if records else c.start)
        c.last = records[-1] if records else None
        self._last = (self.value, self.problem.q.x.array.copy()) if records else None
        self._t0 = time.perf_counter() - (records[-1].seconds if records else 0.0)
        if meta.get("hessian_diag") is not None:
            self.hessian.diag = meta["hessian_diag"]
        self.stepper.restore(meta)
        return self._decision(meta)

    def _restart(self, meta, then):
        """Go on from a resumed checkpoint as the uninterrupted run would have: the factors it
        had, then the move ``then`` (if any)."""
        if meta["note"]:
            self._notify("on_message", f"      {meta['note']}")
        then_text = f"; then {then.action}" if then else ""
        self._notify("on_message", f"resumed from checkpoint at {self.name} = {self.value:.6g} "
                              f"({len(self.path.records)} states{then_text})")
        self.problem.after_step()
        # the uninterrupted run's next Newton solve preconditions with this state's
        # factor (its stability check): factor it again, so the resumed path is the same
        self.context.inertia()
        if "tangent_iterate" in meta["extra"]:
            self.context.restore_tangent_factor(meta["extra"]["tangent_iterate"])
        if then is not None:
            self._apply(self._take(then))

    def _start(self):
        """Converge the start state (by energy descent if Newton fails), check it, hand it to the stepper."""
        c = self.context
        note = ""
        q_start = self.problem.q.x.array.copy()
        try:
            res = c.solve_at(self.value, q_start)
        except NotConverged:
            if not self.opts.descent:
                raise
            res = c.descend_at(self.value, q_start)
            note = "reached by energy descent (Newton alone failed)"
        inertia = c.inertia()
        rec = self.record("start", res.iterations, inertia, note=note)
        self._check_coercive_start(inertia)
        self._apply(self.stepper.start(rec))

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
