"""Seeds: the softest mode of the flat leaf, and seeds as geometric imperfections."""

import numpy as np
import pytest

from leafshell.leaf import config as lc
from leafshell.leaf.scenario import build_leaf
from leafshell.solve.continuation import Continuation, ContinuationOptions, max_deflection
from leafshell.solve.stability import Hessian

COARSE = ["R=0.5", "h_lamina=2.0"]


def test_geometric_imperfection_is_stress_free_and_sized():
    a = 0.01
    leaf = build_leaf(lc.load(None, COARSE + ["seed=eigenmode", "seed_as=geometry", f"seed_amplitude={a}"]))
    w0 = leaf.imperfection
    peak = leaf.problem.comm.allreduce(float(np.max(np.abs(w0.x.array))), op=max)
    assert peak == pytest.approx(a, rel=1e-12)  # max |z0| is the amplitude
    # the imperfect reference is the stress-free state: zero energy and residual at q = 0, eps0 = 0
    assert abs(leaf.problem.energy()) < 1e-20
    b = leaf.problem.assemble_residual()
    assert b.norm() < 1e-12
    b.destroy()


def test_eigenmode_seed_is_the_softest_flat_mode_and_picks_the_branch():
    cfg = lc.load(None, COARSE + ["seed=eigenmode", "seed_amplitude=0.5", "eps0_start=0.014", "seed_eps0=0.005"])
    leaf = build_leaf(cfg)
    prob = leaf.problem
    assert leaf.seed_eigenvalue is not None and leaf.seed_eigenvalue > 0  # the flat leaf is stable at 0.005
    assert max_deflection(prob) == pytest.approx(0.5, rel=1e-9)
    seed_state = prob.q.x.array.copy()
    # the start state at eps0_start = 0.014 (the flat state is unstable there), from the seed
    leaf.eps0.value = cfg.eps0_start
    opts = ContinuationOptions(progress=False, switch=False)
    path = Continuation(prob, leaf.eps0, options=opts, name="eps0").run(cfg.eps0_start)
    assert len(path.records) == 1 and path.records[0].stable
    assert Hessian(prob).inertia().negative == 0
    assert max_deflection(prob) > 0.05 * cfg.W  # buckled, not flat
    # the buckled shape continues the seed: positive overlap with it
    assert float(np.dot(prob.q.x.array, seed_state)) > 0


def test_fold_seed_is_a_v_across_the_midvein():
    """seed = fold: w = a |2y/W|, exact at every node (y = 0 is a mesh line)."""
    a = 0.3
    leaf = build_leaf(lc.load(None, COARSE + ["seed=fold", "seed_as=geometry", f"seed_amplitude={a}"]))
    w0 = leaf.imperfection
    y = w0.function_space.tabulate_dof_coordinates()[:, 1]
    np.testing.assert_allclose(w0.x.array, a * np.abs(2 * y / leaf.config.W), rtol=0, atol=1e-12)
