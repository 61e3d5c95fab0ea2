"""The discretisation-error estimate: the estimator brackets a known error, and a leaf run states its own."""

import json

import numpy as np
import pytest

from leafshell.leaf import LeafConfig, finished_leaf, refined_config, relax_onto, run_leaf
from leafshell.leaf.error_estimate import relative_error
from leafshell.shell import evaluate, interpolate_vector
from leafshell.solve import load_loop
from leafshell.verify import cantilever

COARSE = dict(R=0.5, h_lamina=2.0, eps0_max=0.02)


def test_relative_error_is_the_first_order_bound():
    assert relative_error(1.0, 1.1) == pytest.approx(2 * 0.1 / 1.1)
    assert relative_error(1.0, 1.1, order=2.0) == pytest.approx(4 / 3 * 0.1 / 1.1)
    assert relative_error(None, 1.0) is None and relative_error(1.0, 0.0) is None
    assert relative_error(1.0, float("nan")) is None


@pytest.mark.parametrize("nx", [8, 16])
def test_estimate_brackets_the_exact_error_of_the_rolled_strip(nx):
    """The strip rolled into a half circle (koiter, exact tip height 2 L / pi): the estimate
    from meshes nx and 2 nx is at least the true relative error of mesh nx, and within a factor
    4 of it (1 to 2 where the convergence is asymptotic at an order p >= 1)."""
    exact = cantilever.exact_tip(0.5)[1]

    def tip_height(n):
        p = cantilever.problem("koiter", n, 1)
        load_loop(p, np.linspace(0.0, 0.5, 11)[1:])
        return evaluate(interpolate_vector(p.u, p.mesh), [[cantilever.L, cantilever.B / 2]])[0][2]

    w, w_fine = tip_height(nx), tip_height(2 * nx)
    true = abs(w - exact) / exact
    est = relative_error(w, w_fine)
    assert true <= est <= 4 * true, (true, est)


def test_refined_config_halves_every_cell_size():
    c = LeafConfig(h_lamina=1.0, h_edge=0.4, mesh_grading=0.2, cells_across_vein=4)
    f = refined_config(c)
    assert (f.h_lamina, f.h_edge, f.mesh_grading, f.cells_across_vein) == (0.5, 0.2, 0.1, 8)
    assert f.eps0_max == c.eps0_max and f.h == c.h


def test_leaf_run_states_its_error_and_a_finer_mesh_agrees(tmp_path):
    """The coarse leaf's summary carries error_estimate; its estimates bound the distance of the
    run's values from those of the mesh refined twice (a proxy of the limit) for the energy and
    kappa_x."""
    config = LeafConfig(**COARSE)
    summary = run_leaf(config, tmp_path / "run", progress=False)
    est = summary["error_estimate"]
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["error_estimate"] == est
    assert est["same_state"] and est["refined"]["dofs"] > 3 * summary["dofs"]
    assert summary["self_intersecting_from"] is None
    leaf, _, _ = finished_leaf(tmp_path / "run")
    twice = relax_onto(leaf.problem, refined_config(refined_config(config)), summary["eps0_final"], newton_first=True)
    assert twice.converged and twice.stable and twice.mode == summary["mode"]
    for key, limit in (("energy", twice.energy), ("kappa_x", twice.kappa_x)):
        off = abs(summary[key] - limit) / abs(limit)
        assert off <= est[key], (key, off, est[key])
    # `leafshell estimate` makes the same estimate again from the folder and stores it
    from leafshell.cli import main

    (tmp_path / "run" / "summary.json").write_text(json.dumps({**summary, "error_estimate": {"method": "none"}}))
    assert main(["estimate", str(tmp_path / "run")]) == 0
    again = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert again["energy"] == summary["energy"] and again["error_estimate"]["same_state"]
    for key in ("energy", "kappa_x"):
        assert again["error_estimate"][key] == pytest.approx(est[key], rel=1e-5, abs=1e-9), key


def test_an_unconverged_refined_relaxation_gives_no_numbers(monkeypatch):
    """A refined relaxation that does not converge: no error and no refined measure is stated
    (its last iterate's energy, once 1e4 times the run's, is not a state), and the warning says
    that no estimate was made rather than that the state changed."""
    from leafshell.leaf import error_estimate, remesh
    from leafshell.leaf.config import from_dict

    garbage = remesh.CarriedState(source="end state", target="refined once", eps0=0.02, converged=False, stable=False,
                                  negative=-1, energy=3.44, elastic_energy=3.44, mode=None, kappa_x=None,
                                  w_max_over_W=None, newton_iterations=25, dofs=53283, fold_angle=None)
    monkeypatch.setattr(remesh, "relax_onto", lambda *a, **k: garbage)
    monkeypatch.setattr(remesh, "check_carriable", lambda *a, **k: None)
    est = error_estimate.estimate_errors(None, from_dict(COARSE), 0.02, {"energy": 4.2e-4, "kappa_x": 0.09},
                                         "C-curl")
    assert est["same_state"] is False and est["energy"] is None and est["refined"]["energy"] is None
    (line,) = error_estimate.warnings(est, 0.02)
    assert "did not relax to an equilibrium" in line and "no error estimate" in line
