"""Path following with stability on a coarse drying leaf (the paper's Fig. 3 set-up, R = 0.5)."""

import numpy as np
import pytest

from leafshell.leaf import config as lc
from leafshell.leaf.scenario import build_leaf
from leafshell.solve import ContinuationObserver
from leafshell.solve.continuation import Continuation, ContinuationOptions, max_deflection
from leafshell.solve.newton import NewtonSolver
from leafshell.solve.stability import Hessian

COARSE = ["R=0.5", "h_lamina=2.0", "eps0_max=0.02"]


@pytest.fixture(scope="module")
def followed():
    cfg = lc.load(None, COARSE)
    leaf = build_leaf(cfg)
    opts = ContinuationOptions(step=0.002, max_step=0.01, target_its=8, switch_amplitude=(1e-3, 5.0), progress=False)
    path = Continuation(leaf.problem, leaf.eps0, options=opts, name="eps0").run(cfg.eps0_max)
    return cfg, leaf, path


def test_instability_detected_bisected_and_switched(followed):
    cfg, leaf, path = followed
    assert len(path.critical) >= 1
    crit = path.critical[0]
    lo, hi = crit["bracket"]
    assert (hi - lo) <= 1e-3 * hi  # bisected to the requested relative tolerance
    # against an independent estimate: the flat state's inertia, bisected to 1e-7
    ref_lo, ref_hi = flat_branch_critical_strain(cfg, 0.0, 0.02, rtol=1e-7)
    assert lo <= ref_lo and ref_hi <= hi  # the located bracket holds it ...
    assert crit["parameter"] == pytest.approx(0.5 * (ref_lo + ref_hi), rel=0.5e-3)  # ... to its midpoint's accuracy
    switches = [r for r in path.records if r.kind == "switch"]
    assert switches and switches[0].stable
    accepted = [s for s in path.switches if s.accepted]
    assert len(accepted) >= 1 and accepted[0].negative == 0
    # the switch attempt's energy is the accepted state's, which lies further along the path
    # (at a larger eps0, hence more energy) than the last stable state before the instability
    last_stable_energy = [r.energy for r in path.records if r.kind == "bisect"][0]
    assert accepted[0].energy > 0 and switches[0].energy == pytest.approx(accepted[0].energy)
    assert last_stable_energy < accepted[0].energy


def flat_branch_critical_strain(cfg, lo, hi, rtol):
    """[lo, hi] of width <= rtol hi around the eps0 where the flat leaf first has a negative
    Hessian direction: bisection on the inertia of plain Newton's flat states (stable at lo,
    unstable at hi), no continuation involved."""
    leaf = build_leaf(cfg)
    solver = NewtonSolver(leaf.problem)
    hessian = solver.hessian
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        leaf.eps0.value = mid
        solver.solve()  # from the last flat state: plain Newton stays on the flat branch
        if hessian.inertia().negative == 0:
            lo = mid
        else:
            hi = mid
    assert max_deflection(leaf.problem) < 1e-8 * cfg.W  # the states were flat
    return lo, hi


def test_every_reported_stable_state_has_no_negative_direction(followed):
    cfg, leaf, path = followed
    for r in path.records:
        if r.stable:
            assert r.negative == 0 and r.zero == 0
    last = path.records[-1]
    assert last.parameter == pytest.approx(cfg.eps0_max)
    assert last.stable
    assert last.max_deflection > 0.05 * cfg.W  # buckled, not flat


def test_free_floating_support_reactions_vanish(followed):
    cfg, leaf, path = followed
    reaction, scale = leaf.problem.support_reactions()
    # reactions at the 3-2-1 pins are at the residual's round-off level (energy scale ~1e-2 N mm)
    assert reaction < 1e-8


def test_plain_newton_stays_flat_on_the_unstable_branch():
    cfg = lc.load(None, COARSE)
    leaf = build_leaf(cfg)
    prob = leaf.problem
    leaf.eps0.value = 0.0
    solver = NewtonSolver(prob)
    for target in np.linspace(0.002, 0.02, 10):  # a plain Newton loop, no stability check
        leaf.eps0.value = target
        solver.solve()
    assert max_deflection(prob) < 1e-8 * cfg.W  # it stayed flat ...
    h = Hessian(prob)
    assert h.inertia().negative > 0  # ... although the flat state is unstable there


def test_critical_strain_alone_matches_the_followed_path(followed):
    from leafshell.leaf.studies.critical import critical_strain

    cfg, leaf, path = followed
    r = critical_strain(cfg)
    assert r.eps0_c is not None
    lo, hi = r.bracket
    assert (hi - lo) <= 1e-3 * hi
    # the same flat branch, bisected from the same first step: the same critical strain
    assert r.eps0_c == pytest.approx(path.critical[0]["parameter"], rel=1e-3)
    assert r.B_v_over_B_l == pytest.approx(leaf.stiffness_ratio)


def rolled_strip():
    """The README's strip (naghdi, 24x2 cells), clamped at one end and rolled by a moment at
    the other that would close it into a circle at load factor 1."""
    from leafshell.meshing.rectangle import LEFT, RIGHT, rectangle
    from leafshell.shell import Clamped, EdgeMoment, Material, ShellProblem

    L, b, t, E = 12.0, 1.0, 0.1, 1.2e6
    mesh, edges = rectangle((0.0, 0.0), (L, b), 24, 2)
    m_circle = 2 * np.pi * E * (b * t**3 / 12) / L
    return ShellProblem(mesh, material=Material(t, E, 0.0), model="naghdi", facet_tags=edges,
                        conditions=[Clamped(LEFT)], loads=[EdgeMoment(RIGHT, axis=(0.0, -1.0, 0.0), moment=m_circle / b)])


@pytest.mark.parametrize("method", ["natural", "arclength"])
def test_a_failed_step_leaves_the_accepted_state(monkeypatch, method):
    """A step whose Newton solve (and energy descent) fails is halved from the last accepted
    state: the parameter and the state are that state's, not the failed solve's start or end
    (which a later bisection would take for a stable state, and a restart would not have)."""
    from leafshell.solve.arclength import ArclengthStepper
    from leafshell.solve.natural import NaturalStepper

    prob = rolled_strip()
    # three Newton iterations and a two-iteration descent cannot take the first, long step
    opts = ContinuationOptions(step=0.5, max_step=0.5, newton_max_it=3 if method == "natural" else 5,
                               descent_max_it=2, stability=False,
                               progress=False, method=method)
    cont = Continuation(prob, prob.load_factor, options=opts, name="M")
    halvings = []
    stepper = NaturalStepper if method == "natural" else ArclengthStepper
    advance = stepper.advance

    def checked(self, stop):
        value, state = self.c.value, prob.q.x.array.copy()  # the last reported state
        result = advance(self, stop)
        if result.record is None:  # the step failed and was halved
            halvings.append((self.c.value - value, float(np.abs(prob.q.x.array - state).max())))
        return result

    monkeypatch.setattr(stepper, "advance", checked)
    path = cont.run(0.5)
    assert halvings, "no step failed: the test does not test what it says"
    assert all(dv == 0.0 and dq == 0.0 for dv, dq in halvings)
    assert path.records[-1].parameter == pytest.approx(0.5)


def test_tangent_reuse_solves_the_predictor_with_the_last_newton_factor():
    """With the stability check off, the tangent predictor solves with the factor of the last
    Newton iterate instead of factoring the converged state: every factorisation is then a
    Newton iteration's, none is added per step (factoring each converged state instead took
    68 factorisations against these 64; the lagged tangent is 0.2 % off)."""
    prob = rolled_strip()
    opts = ContinuationOptions(step=0.1, max_step=0.2, target_its=5, stability=False, switch=False, progress=False)
    cont = Continuation(prob, prob.load_factor, options=opts, name="M")
    path = cont.run(0.5)
    assert path.records[-1].parameter == pytest.approx(0.5)
    steps = len(path.records) - 1
    assert cont.context.tangent_reuses == steps - 1  # a tangent at every step past the first (which starts from q)
    assert cont.hessian.factorisations == cont.solver.iterations_total  # every factorisation a Newton iteration's
    assert (steps, cont.hessian.factorisations) == (11, 64)


def test_tangent_reuse_survives_a_restart(tmp_path):
    """A run with the tangent's factor reused (stability off) stopped after the checkpoint of
    record 2 and resumed takes the same steps as the uninterrupted run: the checkpoint holds
    the last Newton iterate, and the resumed run factors there (the converged state's own
    factor gives tangents 0.2 % off on this strip, and other steps)."""

    class Killed(Exception):
        pass

    class StopAfterCheckpoint(ContinuationObserver):
        def on_checkpoint(self, index, then):
            if index == 2:
                raise Killed

    def follow(folder, restart=False, observers=()):
        prob = rolled_strip()
        opts = ContinuationOptions(step=0.1, max_step=0.2, target_its=5, stability=False, switch=False,
                                   progress=False, checkpoint_dir=str(folder))
        path = Continuation(prob, prob.load_factor, options=opts, observers=observers, name="M").run(
            0.5, restart=restart)
        return [(r.parameter, r.newton_its) for r in path.records], prob.q.x.array.copy()

    whole, q_whole = follow(tmp_path / "whole")
    with pytest.raises(Killed):
        follow(tmp_path / "cut", observers=[StopAfterCheckpoint()])
    resumed, q_resumed = follow(tmp_path / "cut", restart=True)
    assert resumed == whole
    assert np.abs(q_resumed - q_whole).max() <= 1e-12 * np.abs(q_whole).max()


def test_observers_see_each_state_before_its_checkpoint(tmp_path):
    """The observer's events in order, on a leaf path with a bisection and a branch switch:
    each state (on_state) before the checkpoint that holds it (the kill points of
    tests/scripts/kill_at.py, row:N and checkpoint:N, lie between them), the switch past the
    critical point checkpointed with the last stable state and then made (on_decision)."""
    events = []

    class Log(ContinuationObserver):
        def on_run(self, problem, start, stop, name):
            events.append(("run", name))

        def on_state(self, problem, record):
            events.append(("state", record.step))
            return {"seen": True}

        def on_checkpoint(self, index, then):
            events.append(("checkpoint", index, then.action if then else None))

        def on_decision(self, decision):
            events.append(("decision", decision.action))

        def on_end(self, path):
            events.append(("end", len(path.records)))

    cfg = lc.load(None, COARSE)
    leaf = build_leaf(cfg)
    opts = ContinuationOptions(step=0.002, max_step=0.01, target_its=8, switch_amplitude=(1e-3, 5.0), progress=False,
                               checkpoint_dir=str(tmp_path), stop_at_instability=False)
    path = Continuation(leaf.problem, leaf.eps0, options=opts, observers=[Log()], name="eps0").run(0.015)
    n = len(path.records)
    assert events[0] == ("run", "eps0") and events[-1] == ("end", n)
    states = [e for e in events if e[0] == "state"]
    assert states == [("state", i) for i in range(n)] and all(r.extra["seen"] for r in path.records)
    for i in range(n):  # every state right before its own checkpoint
        k = events.index(("state", i))
        assert events[k + 1][:2] == ("checkpoint", i)
    bisect = next(r.step for r in path.records if r.kind == "bisect")
    k = events.index(("state", bisect))
    assert events[k + 1:k + 3] == [("checkpoint", bisect, "switch_past"), ("decision", "switch_past")]


def test_the_descent_methods_are_the_leaf_options_and_nothing_else():
    from leafshell.leaf.option_table import BY_NAME
    from leafshell.solve.options import DESCENT_METHODS

    assert BY_NAME["descent_method"].choices == DESCENT_METHODS
    with pytest.raises(ValueError, match="descent_method must be one of shifted, flow"):
        ContinuationOptions(descent_method="newton")


@pytest.mark.parametrize("method", ["shifted", "curvature", "flow"])
def test_a_descent_stops_at_its_budget(method):
    """descent_max_it bounds both descents' factorisations (a descent cut short is no state:
    its Newton polish decides), and the leaf option reaches the continuation."""
    from leafshell.leaf.options import continuation_options

    assert continuation_options(lc.load(None, ["descent_max_it=7"])).descent_max_it == 7
    prob = rolled_strip()
    opts = ContinuationOptions(descent_max_it=3, descent_method=method, progress=False)
    cont = Continuation(prob, prob.load_factor, options=opts, name="M")
    prob.load_factor.value = 0.5  # far from the straight start: no descent ends in 3 factorisations
    if method == "flow":
        f = cont.context.flow()
        used, converged = f.steps + f.rejected, f.converged
    else:
        used, converged = cont.context._descend(), None
    cont.destroy()
    assert 1 <= used <= 3
    assert converged is not True
