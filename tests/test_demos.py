"""The figure demos' coarse modes: each runs and its qualitative checks hold, serially and on two ranks."""

import csv
import importlib.util
import sys
from pathlib import Path

import pytest

DEMOS = Path(__file__).resolve().parents[1] / "demos"
FIGURES = ["fig1d_four_leaves", "fig3_fem_leaf", "fig4_curl_and_fold", "fig5_scaling", "fig6_phase_diagram",
           "fig7_s_against_c"]
FIGURE = {"fig1d_four_leaves": "fig1d.png", "fig3_fem_leaf": "fig3.png", "fig4_curl_and_fold": "fig4.png",
          "fig5_scaling": "fig5.png", "fig6_phase_diagram": "fig6.png", "fig7_s_against_c": "fig7.png"}


def load(name):
    if str(DEMOS) not in sys.path:  # the demos import their shared _support module as a script would
        sys.path.insert(0, str(DEMOS))
    spec = importlib.util.spec_from_file_location(name, DEMOS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_figure_demo_is_tested():
    assert sorted(p.stem for p in DEMOS.glob("fig*.py")) == sorted(FIGURES)


@pytest.mark.parametrize("name", FIGURES)
def test_coarse_demo_checks_hold(name, tmp_path, capsys):
    status = load(name).main(["--coarse", "--quiet", "--out", str(tmp_path)])
    printed = capsys.readouterr().out
    assert "check FAILED" not in printed and "check ok" in printed, printed
    assert status == 0
    assert (tmp_path / FIGURE[name]).stat().st_size > 0
    if name == "fig6_phase_diagram":  # both coarse points curl, as the full grid's do: no fold up to 10
        (row,) = csv.DictReader((tmp_path / "boundary.csv").open())
        assert [float(row["h_over_W"]), float(row["curls_up_to"])] == pytest.approx([0.01, 10.0]), row
        assert (row["folds_from"], row["estimate"], row["ordered"]) == ("", "", "True"), row
        assert "-- paper:" not in printed  # the paper curls at 0.3 and is not read at 10
        assert (tmp_path / "fig6_shapes.png").stat().st_size > 0  # the shapes beside their labels
    if name == "fig4_curl_and_fold":  # both leaves curl; the paper's fold at R/h = 2.5 is one printed line
        assert printed.count("-- paper: folds; leafshell:") == 1 and "R/h 2.5" in printed


@pytest.mark.parametrize("name", FIGURES)
def test_coarse_demo_on_two_ranks(name, tmp_path, mpirun):
    printed = mpirun(2, str(DEMOS / f"{name}.py"), "--coarse", "--quiet", "--out", str(tmp_path))
    assert "check FAILED" not in printed and "check ok" in printed, printed
    assert (tmp_path / FIGURE[name]).stat().st_size > 0


def test_fig6_prints_where_the_paper_differs(capsys):
    """One line per point whose mode the paper reports otherwise; none where it agrees or is not read."""
    rows = [{"B_v_over_B_l": b, "h_over_W": hw, "mode": mode, "status": "ok", "fold_angle": 0.478, "curl_angle": 1.32}
            for b, hw, mode in ((100.0, 1e-2, "C-curl"), (12.89, 1e-3, "folded"), (10.0, 1e-2, "C-curl"),
                                (0.3, 1e-2, "S-curl"), (0.3, 1e-3, "folded"))]
    load("fig6_phase_diagram").print_paper(rows + [{"B_v_over_B_l": None, "h_over_W": 1e-2, "status": "failed"}])
    assert capsys.readouterr().out.splitlines() == [
        "  B_v/B_l 100, h/W 0.01 -- paper: folds; leafshell: C-curl (fold angle 0.478, curl angle 1.32 rad)",
        "  B_v/B_l 0.3, h/W 0.001 -- paper: curls; leafshell: folded (fold angle 0.478, curl angle 1.32 rad)"]


def test_full_mode_configurations_are_valid(tmp_path):
    """The full modes are too big for the tests; their leaves must at least be well formed."""
    configs = [load("fig3_fem_leaf").config(False)]
    configs += list(load("fig1d_four_leaves").cases(False).values())
    configs += list(load("fig4_curl_and_fold").cases(False).values())
    stiff, thick = load("fig5_scaling").cases(False)
    configs += [*stiff.values(), *thick.values()]
    configs += list(load("fig7_s_against_c").cases(False).values())
    sweep = load("fig6_phase_diagram").sweep(False, tmp_path, 1)
    assert len(sweep.runs) == 24
    configs += [cfg for _, cfg, _ in sweep.runs]
    from leafshell.leaf.geometry.leaf_mesh import leaf_spec
    from leafshell.leaf.scenario import mesh_arguments

    for c in configs:  # the mesh parameters pass the checks gmsh would otherwise trip over
        leaf_spec(**mesh_arguments(c))
    assert len(configs) == 1 + 4 + 2 + 7 + 36 + 24
    assert sum(c.midvein == "rod" for c in configs) == 2 + 4 + 24  # Fig. 4, Fig. 5 C-D and Fig. 6 as the paper


CANTILEVER = DEMOS / "cantilever_rollup.py"


def _tip_rows(folder):
    return list(csv.DictReader((folder / "tip.csv").open()))


@pytest.mark.parametrize("ranks", [1, 2])
def test_cantilever_rollup_demo_meets_the_exact_arcs(tmp_path, mpirun, ranks):
    """The roll-up demo on its default 48 cells closes the strip into the exact circle: every
    tip within 1 % of L of the exact arc (verify's cantilever tolerance), on one and two ranks."""
    mpirun(ranks, str(CANTILEVER), "--steps", "8", "--out", str(tmp_path))
    rows = _tip_rows(tmp_path)
    assert [float(r["M_over_Mmax"]) for r in rows] == pytest.approx([k / 8 for k in range(1, 9)])
    assert max(float(r["err_over_L"]) for r in rows) < 0.01
    assert (tmp_path / "rollup.png").stat().st_size > 0
