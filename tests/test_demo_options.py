"""The Fig. 6 demo's full-mode --set: overrides reach every point's leaf, and the coarse grid refuses them."""

import importlib.util
import sys
from pathlib import Path

import pytest

DEMOS = Path(__file__).resolve().parents[1] / "demos"


def fig6():
    if str(DEMOS) not in sys.path:  # the demo imports its shared _support module as a script would
        sys.path.insert(0, str(DEMOS))
    spec = importlib.util.spec_from_file_location("fig6_phase_diagram", DEMOS / "fig6_phase_diagram.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_set_overrides_every_point_of_the_full_grid(tmp_path):
    sweep = fig6().sweep(False, tmp_path, 1, [0.3, 100.0], [1e-3], ["eps0_max=0.02", "mesh_grading=0.2"])
    assert len(sweep.runs) == 2
    for _, cfg, _ in sweep.runs:
        assert (cfg.eps0_max, cfg.mesh_grading, cfg.midvein, cfg.h) == (0.02, 0.2, "rod", 0.01)
    with pytest.raises(ValueError, match="eps0_maxx"):
        fig6().sweep(False, tmp_path / "b", 1, [0.3], [1e-3], ["eps0_maxx=0.02"])


def test_the_coarse_grid_refuses_set(tmp_path, capsys):
    with pytest.raises(SystemExit):
        fig6().main(["--coarse", "--set", "eps0_max=0.02", "--out", str(tmp_path)])
    assert "--set" in capsys.readouterr().err
