"""scripts/fold_hypotheses.py: the curl-to-fold brackets of docs/reproduction.md's hypotheses table."""

import csv
import importlib.util
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("fold_hypotheses", ROOT / "scripts" / "fold_hypotheses.py")
fh = sys.modules.setdefault("fold_hypotheses", importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(fh)


def test_the_bracket_is_the_last_curl_below_the_first_fold():
    pts = [(1e-2, 1.0, "C-curl"), (1e-2, 10.0, "S-curl"), (1e-2, 30.0, "folded"), (1e-2, 100.0, "C-curl"),
           (1e-3, 3.0, "C-curl"), (1e-3, 30.0, "C-curl"), (1e-3, 100.0, "flat")]
    # a curl above the first fold (a fold unrolled at another strain) does not move the bracket
    assert fh.bracket(pts) == {1e-3: (30.0, None), 1e-2: (10.0, 30.0)}
    assert fh.bracket([(1e-2, 5.0, "folded-wavy")]) == {1e-2: (None, 5.0)}


def test_the_committed_table_is_what_the_data_give():
    """docs/data/fold_hypotheses.csv against the script run on docs/data today."""
    committed = list(csv.DictReader((ROOT / "docs" / "data" / "fold_hypotheses.csv").open()))
    fresh = fh.table()
    assert len(committed) == len(fresh), "stale: python scripts/fold_hypotheses.py"
    for c, f in zip(committed, fresh):
        assert c["hypothesis"] == f["hypothesis"], "stale: python scripts/fold_hypotheses.py"
        for key in ("h_over_W", "last_curl", "first_fold"):
            if f[key] is None:
                assert c[key] == "", (c, key)
            else:
                assert math.isclose(float(c[key]), f[key], rel_tol=1e-9), (c, key)


def test_the_rods_bracket_at_h_over_W_1e2_is_the_documented_one():
    # docs/reproduction.md, "Beyond the paper's grid": last curl 100, first fold 300
    rows = [r for r in fh.table() if r["hypothesis"].startswith("rods, eps0 0.1") and r["h_over_W"] == 1e-2]
    assert [(r["last_curl"], r["first_fold"]) for r in rows] == [(100.0, 300.0)]


def test_a_point_on_several_mesh_levels_counts_with_its_finest_level(tmp_path, monkeypatch):
    # benchmarks/parameter_space.py's tables repeat the thinnest corner on level 2: there its
    # mode, not level 1's, is the point's (naghdi at h/W = 1e-3, B_v/B_l = 1000: curl, then fold)
    (tmp_path / "levels.csv").write_text("h_over_W,B_v_over_B_l,level,mode,status\n"
                                         "0.001,1000.0000000000002,1,C-curl,ok\n0.001,300,1,C-curl,ok\n"
                                         "0.001,1000,2,folded,ok\n")
    (tmp_path / "flat.csv").write_text("h,B_v_over_B_l,mode\n0.01,100,C-curl\n0.01,100,folded\n")
    monkeypatch.setattr(fh, "DATA", tmp_path)
    assert sorted(fh._rows("levels.csv")) == [(1e-3, 300.0, "C-curl"), (1e-3, 1000.0, "folded")]
    assert fh.bracket(fh._rows("levels.csv")) == {1e-3: (300.0, 1000.0)}
    # a table without levels keeps every row
    assert sorted(fh._rows("flat.csv")) == [(1e-3, 100.0, "C-curl"), (1e-3, 100.0, "folded")]
