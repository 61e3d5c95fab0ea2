"""Bad leaf input gets a clear error before anything is computed or written."""

import subprocess
import sys

import pytest

from leafshell.leaf import config as lc


@pytest.mark.parametrize("override, message", [
    ("R=5.0", "must be below W/2"),
    ("W=-1", "W: must be a positive number"),
    ("h=0", "h: must be a positive number"),
    ("E_l=-30", "E_l: must be a positive number"),
    ("E_v=0", "E_v: must be a positive number"),
    ("nu=0.5", "Poisson ratio must lie in"),
    ("nu=-1.2", "Poisson ratio must lie in"),
    ("eps0_max=1.0", "shrinkage must lie in"),
    ("eps0_max=-0.1", "shrinkage must lie in"),
    ("model=kirchhoff", "unknown value 'kirchhoff'"),
    ("colour=green", "unknown option(s) colour"),
    ("cells_across_vein=2", "at least 4 elements across"),
    ("W=abc", "cannot read 'abc'"),
    ("seed=banana", "unknown value 'banana'"),
    ("seed=C", "a seed needs seed_amplitude > 0"),
    ("seed=C;seed_amplitude=0.1", "a state seed relaxes back"),
    ("seed=C;seed_amplitude=0.1;seed_as=geometry;model=fvk", "geometric imperfection needs a curved reference"),
    ("eps0_start=0.2", "eps0_start: must lie in"),
    ("continuation=riks", "unknown value 'riks'"),
    ("penalty=-1", "penalty: must be >= 0"),
    ("descent_step=-0.1", "descent_step: must be >= 0"),
    ("newton_max_it=1", "newton_max_it: must be at least 2"),
    ("newton_divergence=0.5", "newton_divergence: must be > 1"),
    ("vein_cell_aspect=0.5", "vein_cell_aspect: must be a number >= 1"),
    ("newton_divergence=inf", "newton_divergence: must be > 1"),
    ("newton_step_limit=-1", "newton_step_limit: must be >= 0"),
    ("penalty=5;model=naghdi", "naghdi has no interior penalty"),
    ("mesh_grading=0", "mesh_grading: must be a positive number"),
    ("bisect_rtol=-1e-3", "bisect_rtol: must be a positive number"),
    ("eps0_stations=[0.05, 0.2]", "eps0_stations: each must lie in"),
    ("eps0_stations=[0.0]", "eps0_stations: each must lie in"),
    ("h_edge=-1", "h_edge: must be >= 0"),
    ("max_step_rel=-0.5", "max_step_rel: must be >= 0"),
])
def test_bad_values_are_refused(override, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        lc.load(None, override.split(";"))


def test_defaults_are_the_papers_fig3_leaf():
    c = lc.load(None, [])
    assert (c.W, c.L, c.h, c.R, c.E_l, c.E_v, c.nu) == (10.0, 20.0, 0.075, 0.25, 30.0, 1000.0, 0.48)


def test_branch_switch_reaches_the_continuation():
    from leafshell.leaf.options import continuation_options

    assert continuation_options(lc.load(None, [])).switch is True
    assert continuation_options(lc.load(None, ["branch_switch=false"])).switch is False


def test_cli_reports_bad_input_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "leafshell", "run", "--set", "R=6", "--out", str(out)],
                         capture_output=True, text=True)
    assert res.returncode == 2
    assert "must be below W/2" in res.stderr and "Traceback" not in res.stderr
    assert not out.exists()


def test_mesh_too_coarse_for_the_strip_is_refused(tmp_path):
    from leafshell.geometry.leaf_mesh import leaf_spec

    with pytest.raises(ValueError, match="too coarse"):
        leaf_spec(W=10, L=20, R=0.25, h_lamina=1.0, h_vein=0.3)
