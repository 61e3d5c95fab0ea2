"""Path following with stability on a coarse drying leaf (the paper's Fig. 3 set-up, R = 0.5)."""

import numpy as np
import pytest

from leafshell.leaf import config as lc
from leafshell.leaf.scenario import build_leaf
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
    assert 1e-4 < crit["parameter"] < 0.02
    switches = [r for r in path.records if r.kind == "switch"]
    assert switches and switches[0].stable
    accepted = [s for s in path.switches if s.accepted]
    assert len(accepted) >= 1 and accepted[0].negative == 0
    # the switch attempt's energy is the accepted state's, which lies further along the path
    # (at a larger eps0, hence more energy) than the last stable state before the instability
    last_stable_energy = [r.energy for r in path.records if r.kind == "bisect"][0]
    assert accepted[0].energy > 0 and switches[0].energy == pytest.approx(accepted[0].energy)
    assert last_stable_energy < accepted[0].energy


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
    from leafshell.leaf.critical import critical_strain

    cfg, leaf, path = followed
    r = critical_strain(cfg)
    assert r.eps0_c is not None
    lo, hi = r.bracket
    assert (hi - lo) <= 1e-3 * hi
    # the same flat branch, bisected from the same first step: the same critical strain
    assert r.eps0_c == pytest.approx(path.critical[0]["parameter"], rel=1e-3)
    assert r.B_v_over_B_l == pytest.approx(leaf.stiffness_ratio)
