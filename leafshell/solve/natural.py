"""Natural-parameter steps: Newton at a fixed parameter, and branch switching where the
state loses stability.

A step goes from the last accepted state to parameter + step, from a tangent predictor; a
failed Newton solve tries an energy descent, then halves the step. When the inertia shows
new negative directions, the critical parameter is located inside the bracket
(leafshell.solve.locate) and the path switches onto a stable branch along the critical modes
(leafshell.solve.branch_switch), or says it found none. With options.release_at the branch
is held instead (no bisection, switch or descent) up to release_at, where the state is let
go (leafshell.solve.release). The stepper works on a StepContext and returns StepResults
(leafshell.solve.stepping).
"""

from __future__ import annotations

import numpy as np

from leafshell.solve.branch_switch import switch_branch
from leafshell.solve.locate import CriticalBracket
from leafshell.solve.newton import NotConverged
from leafshell.solve.path import Decision, step_factor
from leafshell.solve.release import perturbation
from leafshell.solve.stepping import StepResult

SWITCH_TRIES = 3  # switch points past a critical one: switch_offset, 4 and 16 times it


class NaturalStepper:
    """The steps and branch switches in the natural parameter, on ``context`` (a StepContext).

    Every move returns a StepResult for the driver to apply. It keeps whether the last
    reported state is a branch's first; the driver's Decisions name its methods (``switch``,
    ``switch_past``)."""

    def __init__(self, context):
        self.c = context
        self.previous = None  # parameter of the state reported before the last one on this branch

    # ------------------------------------------------------------- driver hooks
    def accepted(self, last, branch_changed):
        """A state was reported after the one at parameter ``last`` (None: the path's first)."""
        self.previous = None if branch_changed else last

    def save(self, meta, extra):
        """Add the stepper's state to a checkpoint's meta and arrays."""
        meta["previous_parameter"] = self.previous

    def restore(self, meta):
        """The stepper's state from a checkpoint's meta (see save)."""
        self.previous = meta.get("previous_parameter")

    def destroy(self):
        """Nothing to free."""

    def start(self, rec) -> StepResult:
        """Report the start state ``rec``, or switch from it if it is unstable."""
        c = self.c
        if rec.negative > 0 and c.options.switch and not self.held(c.value):
            c.message(f"      start state unstable ({rec.negative} negative directions): switching")
            return StepResult(then=Decision("switch", {"its": rec.newton_its}, parameter=c.value,
                                            state=c.problem.q.x.array.copy()))
        return StepResult(record=rec)

    # ------------------------------------------------------------- steps
    def advance(self, stop) -> StepResult:
        """One step towards ``stop`` (at most to it): reported, halved, or followed by a
        bisection and branch switch where stability is lost."""
        c, o = self.c, self.c.options
        lam = c.value
        q_lo = c.problem.q.x.array.copy()
        was_stable = c.last is None or c.last.stable
        held = self.held(lam)
        step = c.capped(c.step)
        trial = min(lam + step, stop)
        note = ""
        try:
            try:
                res = c.solve_at(trial, self.predict(trial))
            except NotConverged:
                if not o.descent or held or (o.descent_step is not None and trial - lam > o.descent_step * (1 + 1e-9)):
                    raise
                res = c.descend_at(trial, q_lo)  # globalised: energy descent, then Newton
                note = "reached by energy descent (Newton alone failed)"
        except NotConverged as exc:
            c.set_state(lam, q_lo)  # back to the accepted state (a failed solve leaves its own start or end)
            step *= 0.5
            c.message(f"      step to {trial:.6g} failed ({exc.result.reason_name}); step halved to {step:.3g}")
            failure = f"minimum step {c.min_step():.3g} reached at {c.name} = {lam:.6g}" if step < c.min_step() else None
            return StepResult(step=step, failure=failure)
        inertia = c.inertia()
        # the next step is chosen before the state is reported, so the checkpoint holds it
        step = c.capped(float(np.clip(step * step_factor(res.iterations, o.target_its), c.min_step(), o.max_step)))
        if held:
            return self.held_step(trial, res, inertia, step, note)
        if inertia is not None and was_stable and inertia.negative > 0 and (o.switch or o.stop_at_instability):
            return self.bifurcate(lam, q_lo, trial, res, step)
        if inertia is not None and inertia.negative > 0 and o.switch:  # still unstable: try again further along
            return StepResult(step=step, then=Decision("switch", {"its": res.iterations}, parameter=trial,
                                                       state=c.problem.q.x.array.copy()))
        return StepResult(step=step, record=c.record("step", res.iterations, inertia, note=note))

    # ------------------------------------------------------------- the held branch and its release
    def held(self, value) -> bool:
        """Whether a step from ``value`` is on the branch held until options.release_at."""
        at = self.c.options.release_at
        return at is not None and value < at * (1 - 1e-12)

    def held_step(self, trial, res, inertia, step, note) -> StepResult:
        """Report the state at ``trial`` on the held branch as it is (UNSTABLE if it has a
        negative direction: no bisection, no switch); at release_at, the release is next."""
        c = self.c
        if inertia is not None and inertia.negative > 0:
            note = "; ".join(filter(None, [note, f"UNSTABLE: held until {c.name} = {c.options.release_at:.6g}"]))
        then = None if self.held(trial) else Decision("release")
        return StepResult(step=step, then=then, record=c.record("step", res.iterations, inertia, note=note))

    def release(self) -> StepResult:
        """Let the current state go (leafshell.solve.release): a random perturbation of
        options.release_amplitude, the pseudo-transient flow, Newton; the state reached is
        reported (kind 'release', a new branch), and switched from if it is unstable. The
        path fails when the flow or Newton does not converge."""
        c, o = self.c, self.c.options
        lam, q_held = c.value, c.problem.q.x.array.copy()
        c.problem.q.x.array[:] += perturbation(c.problem, o.release_amplitude)
        c.problem.q.x.scatter_forward()
        f = c.flow()
        done = f"{f.steps} flow steps, {f.rejected} rejected"
        c.message(f"      released at {c.name} = {lam:.6g}: {done}, energy {f.energy:.7g}, residual "
                  f"{f.gradient_norm:.3e}")
        try:
            res = c.solve_at(lam, c.problem.q.x.array.copy(), divergence_test=False) if f.converged else None
        except NotConverged:
            res = None
        if res is None:
            c.set_state(lam, q_held)
            spent = f.steps + f.rejected >= o.descent_max_it
            hint = f"; the flow used its budget, descent_max_it = {o.descent_max_it}: raise it" if spent else ""
            return StepResult(failure=f"the release at {c.name} = {lam:.6g} reached no equilibrium ({done}{hint})")
        inertia = c.inertia()
        rec = c.record("release", res.iterations + f.steps + f.rejected, inertia,
                       note="released from the held branch")
        then = None
        if inertia is not None and inertia.negative > 0 and o.switch:
            then = Decision("switch", {"its": 0}, parameter=lam, state=c.problem.q.x.array.copy())
        return StepResult(record=rec, branch_changed=True, step=c.capped(o.step), then=then)

    def predict(self, trial):
        """The state Newton starts from at ``trial``: q + (trial - value) dq/dparameter, the
        tangent from the Hessian's factor at the current state (the stability check's; with the
        check off, the last Newton iterate's, or factored here on a branch past its first state:
        StepContext.factor_for_tangent). dq/dparameter costs two residuals and one solve and
        gets the membrane stresses right to first order: against the secant through the last
        two states it saved 14 of 112 assemblies on the semi-cylinder (docs/performance.md).
        At a branch's first state without a factor (the start with the stability check off,
        where the tangent is the linear response: a one-step solve of the semi-cylinder from it
        took 63 Newton iterations against 41), the current state."""
        c = self.c
        q = c.problem.q.x.array.copy()
        if self.previous is not None or c.hessian.factor_is_current:
            c.factor_for_tangent()
            return q + (trial - c.value) * self.tangent_q()
        return q

    def tangent_q(self):
        """dq/dparameter = -H^-1 dR/dparameter at the current state (a full dof array), with the
        current factor; dR/dparameter by a central difference."""
        from leafshell.runtime.compat import dolfinx

        c = self.c
        prob, lam = c.problem, c.value
        d = 1e-6 * max(abs(lam), abs(c.options.step))
        rp = prob.assemble_residual(None)
        c.set_value(lam + d)
        prob.assemble_residual(rp)
        c.set_value(lam - d)
        rm = prob.assemble_residual(None)
        c.set_value(lam)
        rp.axpy(-1.0, rm)
        rp.scale(-1.0 / (2 * d))
        rp.array[c.hessian.dirichlet_rows] = 0.0
        t = dolfinx.fem.Function(prob.V)
        c.hessian.solve(rp, t.x.petsc_vec)
        t.x.scatter_forward()
        for v in (rp, rm):
            v.destroy()
        return t.x.array.copy()

    # ------------------------------------------------------------- critical points
    def bifurcate(self, lo, q_lo, hi, res_hi, step) -> StepResult:
        """Stability lost between lo (stable, state q_lo) and hi: locate the critical parameter
        (leafshell.solve.locate: regula falsi on the eigenvalue nearest zero, inside the
        inertia's bracket), report the last stable state (the next step ``step``), then switch
        branch."""
        c, o = self.c, self.c.options
        q_trial, trial, its_trial = c.problem.q.x.array.copy(), hi, res_hi.iterations
        q_hi = q_trial
        mu_hi = self.nearest_zero_eigenvalue(negative=True)
        c.set_state(lo, q_lo)
        inertia_lo = c.hessian.inertia()
        bracket = CriticalBracket(lo, hi, o.bisect_rtol, self.nearest_zero_eigenvalue(negative=False), mu_hi)
        while not bracket.done():
            point = bracket.next_point()
            try:
                c.solve_at(point, q_lo + (point - lo) / (hi - lo) * (q_hi - q_lo))
            except NotConverged:
                try:
                    c.solve_at(point, q_lo)
                except NotConverged:
                    c.message(f"      critical point search stopped: Newton failed at {c.name} = {point:.6g}")
                    break
            inertia = c.hessian.inertia()
            stable = inertia.negative == 0
            bracket.update(point, stable, self.nearest_zero_eigenvalue(negative=not stable))
            if stable:
                lo, q_lo, inertia_lo = point, c.problem.q.x.array.copy(), inertia
            else:
                hi, q_hi = point, c.problem.q.x.array.copy()
        critical = 0.5 * (lo + hi)
        found = {"parameter": critical, "bracket": [lo, hi], "kind": "bifurcation", "bisected": bool(bracket.done()),
                 "evaluations": bracket.evaluations}
        c.message(f"      stability lost: critical {c.name} = {critical:.6g} (bracket [{lo:.6g}, {hi:.6g}], "
                           f"{bracket.evaluations} states)")
        # the stable side is a valid state: report it (its inertia is the one computed there)
        c.set_state(lo, q_lo)
        then = None if o.stop_at_instability else Decision(
            "switch_past", {"critical": critical, "hi": hi, "trial": trial, "its_trial": its_trial},
            {"q_hi": q_hi, "q_trial": q_trial})
        return StepResult(critical=[found], step=step, branch_changed=True, then=then, stop=o.stop_at_instability,
                          record=c.record("bisect", 0, inertia_lo, note="last stable before instability"))

    def nearest_zero_eigenvalue(self, negative: bool):
        """The Hessian's eigenvalue nearest zero of the given sign at the current state (None
        if the mode search returns none)."""
        modes = self.c.hessian.lowest_modes(1, n_negative=1 if negative else None)
        values = [m[0] for m in modes if (m[0] < 0) == negative]
        if not values:
            return None
        return max(values) if negative else min(values)

    # ------------------------------------------------------------- branch switching
    def switch_past(self, critical, hi, q_hi, trial, q_trial, its_trial) -> StepResult:
        """Switch branch from just past ``critical``: at critical + f (critical - start) for f =
        switch_offset, 4 and 16 times it in turn, until one switch succeeds (never before hi,
        the bracket's unstable end, nor past trial, the end of the step that crossed it; each
        from the unstable state there, by Newton from the state at hi). Close past the critical
        point few directions are negative and the new branch follows the critical mode, but in
        a thin shell its energy is then barely below the unstable state's; further on the
        separation is clear. The last point tried is recorded if none succeeds."""
        c, o = self.c, self.c.options
        dist = abs(critical - c.start)
        offsets = [o.switch_offset * 4**k for k in range(SWITCH_TRIES)]
        switches = []
        for k, offset in enumerate(offsets):
            lam_s = min(trial, max(hi, critical + offset * dist))
            last = lam_s >= trial or k == len(offsets) - 1
            its = its_trial
            if lam_s < trial:
                try:
                    its = c.solve_at(lam_s, q_hi).iterations
                except NotConverged:
                    lam_s, last = trial, True
            if lam_s >= trial:
                c.set_state(trial, q_trial)
            if self.attempt_switch(switches) or last:
                return self.outcome(its, switches)
            c.message(f"      no stable branch at {c.name} = {lam_s:.6g}; trying further past the critical point")
        raise AssertionError("unreachable: the last offset is always the last try")

    def switch(self, its) -> StepResult:
        """Try to leave the current unstable state for a stable branch; report the outcome."""
        switches = []
        self.attempt_switch(switches)
        return self.outcome(its, switches)

    def outcome(self, its, switches) -> StepResult:
        """Report the state after the attempts ``switches`` (the last one accepted or none)."""
        c = self.c
        if switches and switches[-1].accepted:
            # the new branch's slope is unknown: start it with the first step
            return StepResult(switches=switches, step=c.capped(c.options.step), branch_changed=True,
                              record=c.record("switch", its, c.hessian.inertia(), note="switched onto a stable branch"))
        return StepResult(switches=switches,
                          record=c.record("step", its, c.hessian.inertia(), note="UNSTABLE: no stable branch found"))

    def attempt_switch(self, switches) -> bool:
        """Branch switching from the current unstable state along its negative modes (see
        branch_switch), its attempts appended to ``switches``; True with the stable state in
        problem.q, else the state is restored."""
        c, o = self.c, self.c.options
        n_neg = c.hessian.inertia().negative
        modes = [m for m in c.hessian.lowest_modes(o.n_modes, n_negative=n_neg) if m[0] < 0][: o.n_modes]
        c.message("      critical modes: " + ", ".join(f"{m[0]:.3e}" for m in modes))

        def report(att):
            switches.append(att)
            c.message(f"      switch mode {att.mode} sign {att.sign:+d} amplitude {att.amplitude:.3g}: "
                      f"{att.reason} (negative {att.negative}, energy {att.energy:.7g})")

        ok, _ = switch_branch(c.problem, c.solver, c.hessian, modes, a_min=o.switch_amplitude[0],
                              a_max=o.switch_amplitude[1], energy_tol=c.energy_tol, report=report)
        return ok
