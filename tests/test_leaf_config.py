"""Bad leaf input gets a clear error before anything is computed or written; the options
come from one table (LeafConfig, checks, --help and docs/options.md)."""

import subprocess
import sys
from pathlib import Path

import pytest

from leafshell.leaf import config as lc
from leafshell.leaf import option_table

DOCS = Path(__file__).resolve().parents[1] / "docs" / "options.md"


@pytest.mark.parametrize("override, message", [
    ("R=5.0", "must be below W/2"),
    ("W=-1", "W: must be > 0, got -1.0"),
    ("h=0", "h: must be > 0"),
    ("E_l=-30", "E_l: must be > 0"),
    ("E_v=0", "E_v: must be > 0"),
    ("nu=0.51", "nu: must be in (-1, 0.5]"),
    ("nu=-1.2", "nu: must be in (-1, 0.5]"),
    ("eps0_max=1.0", "eps0_max: must be in [0, 1)"),
    ("eps0_max=-0.1", "eps0_max: must be in [0, 1)"),
    ("model=kirchhoff", "unknown value 'kirchhoff'; choose one of naghdi, koiter, fvk, koiter-hhj"),
    ("colour=green", "unknown option(s) colour"),
    ("cells_across_vein=2", "cells_across_vein: must be >= 4"),
    ("W=abc", "W: expects a number, got 'abc'"),
    ("seed=banana", "unknown value 'banana'"),
    ("seed=C", "a seed needs seed_amplitude > 0"),
    ("seed=C;seed_amplitude=0.1", "a state seed relaxes back"),
    ("seed=C;seed_amplitude=0.1;seed_as=geometry;model=fvk", "geometric imperfection needs a curved reference"),
    ("eps0_start=0.2", "eps0_start: must lie in [0, eps0_max"),
    ("continuation=riks", "unknown value 'riks'"),
    ("penalty=-1", "penalty: must be >= 0"),
    ("descent_step=-0.1", "descent_step: must be >= 0"),
    ("newton_max_it=1", "newton_max_it: must be >= 2"),
    ("newton_divergence=0.5", "newton_divergence: must be 0 or > 1"),
    ("vein_cell_aspect=0.5", "vein_cell_aspect: must be >= 1"),
    ("newton_divergence=inf", "newton_divergence: must be a finite number, got inf"),
    ("newton_step_limit=-1", "newton_step_limit: must be >= 0"),
    ("penalty=5;model=naghdi", "naghdi has no interior penalty"),
    ("membrane=regge;model=fvk", "membrane = regge is an option of koiter, not of fvk"),
    ("membrane=reduced", "unknown value 'reduced'; choose one of auto, full, regge, blend"),
    ("bending=hhj;model=naghdi", "bending = hhj is an option of koiter, not of naghdi"),
    ("bending=hhj;penalty=10", "bending = hhj has no interior penalty"),
    ("bending=hhj;midvein_joint=hinged", "bending = hhj does not support a midvein joint"),
    ("bending=hhj;membrane=regge", "bending = hhj with the pure Regge membrane has spurious soft modes"),
    ("bending=morley", "unknown value 'morley'; choose one of auto, penalty, hhj"),
    ("membrane=blend;profile=tanh;zeta0=0.1", "membrane = blend interpolates the displacement's strain only"),
    ("mesh_grading=0", "mesh_grading: must be > 0"),
    ("bisect_rtol=-1e-3", "bisect_rtol: must be > 0"),
    ("eps0_stations=[0.05, 0.2]", "eps0_stations: each must lie in (0, eps0_max = 0.1]"),
    ("eps0_stations=[0.0]", "eps0_stations: each must be in (0, 1), got [0.0]"),
    # values TOML reads as another type, or not at all
    ("W=true", "W: expects a number, got True"),
    ("cells_across_vein=4.9", "cells_across_vein: expects an integer, got 4.9"),
    ("seed_amplitude=inf", "seed_amplitude: must be a finite number, got inf"),
    ("taper_tip=nan", "taper_tip: must be a finite number, got nan"),
    ("outline=abc", "outline: expects a list of [x, y] points"),
    ("outline=[[0, 0], [1]]", "outline: expects a list of [x, y] points"),
    ("eps0_stations=0.001", "eps0_stations: expects a list of numbers like [0.01, 0.02], got 0.001"),
    ("eps0_stations=[0.01, true]", "eps0_stations: expects a list of numbers"),
    ("model=1", "model: expects one of naghdi, koiter, fvk, koiter-hhj, got 1"),
    ("model=[1", "model: cannot read '[1' as a TOML value"),
    ("h_lamina=1e-300", "h_lamina: must be 0 or of magnitude 1e-100 to 1e100, got 1e-300"),
    ("h_lamina=5e-324", "h_lamina: must be 0 or of magnitude 1e-100 to 1e100, got 5e-324"),
    ("h_lamina=1e-90", "h_lamina: must be at least 1e-06 of the leaf's size (20), got 1e-90"),
    ("model=koiter-hhj;bending=penalty", "bending: model koiter-hhj is koiter with bending = hhj and membrane = blend"),
    ("model=koiter-hhj;membrane=full", "membrane: model koiter-hhj is koiter with bending = hhj and membrane = blend"),
    ("sample_nx=0", "sample_nx: must be >= 5, got 0"),
    ("sample_ny=4", "sample_ny: must be >= 5, got 4"),
    ("surfaces_every=0", "surfaces_every: must be >= 1"),
    ("max_dofs=0", "max_dofs: must be >= 1"),
    ("W", "--set expects KEY=VALUE, got 'W'"),
    ("h_edge=-1", "h_edge: must be >= 0"),
    ("max_step_rel=-0.5", "max_step_rel: must be >= 0"),
    ("branch_switch=1", "branch_switch: expects true or false, got 1"),
    ("branch_switch=yes", "branch_switch: expects true or false, got 'yes'"),
])
def test_bad_values_are_refused(override, message):
    with pytest.raises(ValueError) as err:
        lc.load(None, override.split(";"))
    assert message in str(err.value)


def test_values_are_read_as_their_type():
    c = lc.load(None, ["W=10", "cells_across_vein=6.0", "eps0_stations=[0.01, 0.02]", "seed=C", "seed_amplitude=1e-2",
                       "eps0_start=0.001", 'model="naghdi"'])
    assert (c.W, type(c.W)) == (10.0, float)
    assert (c.cells_across_vein, type(c.cells_across_vein)) == (6, int)
    assert c.eps0_stations == [0.01, 0.02] and c.seed == "C" and c.seed_amplitude == 0.01 and c.model == "naghdi"


@pytest.mark.parametrize("text, message", [
    ("[leaf]\nE_v = 3000.0\n[solver]\nrtol = 1e-3\n", "solver outside [leaf]"),
    ("E_v = 3000.0\n[leaf]\nh = 0.1\n", "E_v outside [leaf]"),
    ("E_v = 3000.0\n[mesh]\nh_lamina = 0.5\n", "unknown table(s) [mesh]"),
    ("[leaf]\nE_v = true\n", "E_v: expects a number, got True"),
    ("[leaf]\nE_v = \n", "not valid TOML"),
])
def test_bad_toml_files_are_refused(tmp_path, text, message):
    path = tmp_path / "leaf.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        lc.load(path)
    assert message in str(err.value)


def test_toml_file_at_top_level_or_under_leaf(tmp_path):
    (tmp_path / "a.toml").write_text("E_v = 3000\nh = 0.1\n")
    (tmp_path / "b.toml").write_text("[leaf]\nE_v = 3000.0\nh = 0.1\n")
    assert lc.load(tmp_path / "a.toml") == lc.load(tmp_path / "b.toml") == lc.load(None, ["E_v=3000", "h=0.1"])
    with pytest.raises(ValueError, match="cannot read"):
        lc.load(tmp_path / "missing.toml")


def test_defaults_are_the_papers_fig3_leaf():
    c = lc.load(None, [])
    assert (c.W, c.L, c.h, c.R, c.E_l, c.E_v, c.nu) == (10.0, 20.0, 0.075, 0.25, 30.0, 1000.0, 0.48)


def test_one_table_makes_the_fields_the_help_and_the_docs():
    names = [o.name for o in option_table.OPTIONS]
    assert list(lc.LeafConfig().as_dict()) == names
    assert all(getattr(lc.LeafConfig(), o.name) == o.default for o in option_table.OPTIONS)
    res = subprocess.run([sys.executable, "-m", "leafshell", "run", "--help"], capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 0
    for o in option_table.OPTIONS:  # every key with its default and unit
        unit = "" if o.unit == "-" else f" {o.unit}"
        assert f"  {o.name} = {option_table.format_value(o.default)}{unit}  " in res.stdout, o.name
    for code in ("0  the end state is stable", "1  the end state is unstable", "2  bad input",
                 "3  a computation failed"):
        assert code in res.stdout
    assert DOCS.read_text() == option_table.markdown(), \
        "docs/options.md is stale: python -m leafshell.leaf.option_table > docs/options.md"


def test_a_rule_the_table_cannot_read_fails_at_once():
    with pytest.raises(ValueError, match="cannot read the rule"):
        option_table.Option("x", "float", 1.0, "-", "doc", rule="positive")
    assert option_table.rule_test("[0, 1)")(0.0) and not option_table.rule_test("[0, 1)")(1.0)
    assert option_table.rule_test("0 or > 1")(0) and not option_table.rule_test("0 or > 1")(0.5)


def test_branch_switch_reaches_the_continuation():
    from leafshell.leaf.options import continuation_options

    assert continuation_options(lc.load(None, [])).switch is True
    assert continuation_options(lc.load(None, ["branch_switch=false"])).switch is False
    # the mode search shares the Hessian's factor by default, switchable
    assert continuation_options(lc.load(None, [])).mode_search_reuse is True
    assert continuation_options(lc.load(None, ["mode_search_reuse=false"])).mode_search_reuse is False


def test_cli_reports_bad_input_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "leafshell", "run", "--set", "R=6", "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2
    assert "must be below W/2" in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_mesh_too_coarse_for_the_strip_is_refused(tmp_path):
    from leafshell.leaf.geometry.leaf_mesh import leaf_spec

    with pytest.raises(ValueError, match="too coarse"):
        leaf_spec(W=10, L=20, R=0.25, h_lamina=1.0, h_vein=0.3)


def test_branch_switch_amplitudes_scale_with_thickness_and_width():
    """The smallest switch amplitude is a hundredth of the thickness, the largest half the width."""
    from leafshell.leaf import continuation_options

    lo, hi = continuation_options(lc.LeafConfig(h=0.05, W=8.0)).switch_amplitude
    assert lo == pytest.approx(5e-4, rel=1e-15) and hi == pytest.approx(4.0, rel=1e-15)
