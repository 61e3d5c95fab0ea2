"""A finished run's end state carried onto another run's mesh and relaxed there
(leafshell.leaf.carry): onto its own mesh it is the run's own end state; onto a finer mesh of
the same leaf it relaxes to the finer run's own end state; bad pairs are refused."""

import json
import shutil

import pytest

from leafshell.errors import UserError
from leafshell.leaf.carry import carry
from leafshell.leaf.paper import coarse_leaf
from leafshell.leaf.run import run_leaf

EPS0_MAX = 0.01


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("carry")
    out = {}
    for name, h_lamina in (("coarse", 3.0), ("fine", 2.0)):
        out[name] = root / name
        run_leaf(coarse_leaf(h=0.05, h_lamina=h_lamina, eps0_max=EPS0_MAX), out[name], progress=False)
    return out


def summary(run):
    return json.loads((run / "summary.json").read_text())


def test_onto_its_own_mesh_it_is_the_runs_end_state(runs):
    c = carry(runs["coarse"], runs["coarse"])
    s = summary(runs["coarse"])
    assert c.converged and c.stable and c.negative == 0
    assert c.energy == pytest.approx(s["energy"], rel=1e-10)
    assert c.mode == s["mode"] and c.kappa_x == pytest.approx(s["kappa_x"], rel=1e-6)


def test_onto_a_finer_mesh_it_relaxes_to_that_meshs_end_state(runs):
    c = carry(runs["coarse"], runs["fine"])
    fine, coarse = summary(runs["fine"]), summary(runs["coarse"])
    assert c.converged and c.stable and c.mode == fine["mode"]
    # the same equilibrium as the fine run's own path (to Newton's tolerance), not the coarse one's
    assert c.energy == pytest.approx(fine["energy"], rel=1e-8)
    assert abs(coarse["energy"] / fine["energy"] - 1) > 1e-4  # the meshes do differ


def test_unfinished_runs_and_different_strains_are_refused(runs, tmp_path):
    with pytest.raises(UserError, match="not finished"):
        carry(tmp_path, runs["coarse"])
    other = tmp_path / "short"
    shutil.copytree(runs["coarse"], other)
    s = summary(other)
    (other / "summary.json").write_text(json.dumps({**s, "eps0_final": EPS0_MAX / 2}))
    with pytest.raises(UserError, match="different eps0"):
        carry(other, runs["coarse"])
