"""A thin leaf (h/W = 1e-3, the paper's thin end) through its bifurcation onto a stable buckled
branch: eps0_c ~ 1e-4 lies far inside the first step (0.004), so the path must locate it and
switch just past it, then grow its steps from that scale."""

import pytest

from leafshell.leaf.studies.paper import coarse_leaf, paper_midvein
from leafshell.leaf.options import continuation_options
from leafshell.leaf.resolution import critical_strain_estimate
from leafshell.leaf.scenario import build_leaf
from leafshell.solve.continuation import Continuation

EPS0_MAX = 0.004


@pytest.fixture(scope="module")
def thin():
    # B_v/B_l = 100 (the Fig. 6 stiff end) on a cheap mesh: long midvein cells, 3.5 mm lamina
    cfg = paper_midvein(coarse_leaf(h=0.01, eps0_max=EPS0_MAX, h_lamina=3.5, vein_cell_aspect=4.0), 100.0)
    leaf = build_leaf(cfg)
    cont = Continuation(leaf.problem, leaf.eps0, options=continuation_options(cfg, progress=False), name="eps0")
    return cfg, cont, cont.run(EPS0_MAX)


def test_the_critical_strain_is_located_far_inside_the_first_step(thin):
    cfg, cont, path = thin
    crit = path.critical[0]
    lo, hi = crit["bracket"]
    assert hi - lo <= cfg.bisect_rtol * hi
    assert crit["parameter"] < cfg.step / 20  # eps0_c ~ (h/W)^2: ~50 times inside the first step
    assert crit["parameter"] == pytest.approx(critical_strain_estimate(cfg.h, cfg.W), rel=0.5)
    assert crit["evaluations"] <= 10  # bisection from [0, 0.004] to 2 % would take 10


def test_the_path_leaves_the_flat_branch_just_past_it_onto_a_stable_buckled_one(thin):
    cfg, cont, path = thin
    eps_c = path.critical[0]["parameter"]
    switch = next(r for r in path.records if r.kind == "switch")
    assert switch.stable and switch.parameter <= 1.5 * eps_c
    assert switch.max_deflection > 1e-3 * cfg.W  # buckled, not the flat state
    assert all(r.stable for r in path.records)  # every reported state, none flat and unstable
    last = path.records[-1]
    assert last.parameter == pytest.approx(EPS0_MAX) and last.max_deflection > 0.1 * cfg.W
    # from eps0_c the steps grow geometrically (max_step_rel), not by the fixed first step
    after = [r.parameter for r in path.records if r.parameter > switch.parameter]
    assert len(after) >= 6 and after[0] <= switch.parameter * (1 + cfg.max_step_rel) * (1 + 1e-9)
