"""leafshell sweep: a resumable grid of leaf runs, serially and as a 2-rank task farm."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from leafshell.errors import UserError
from leafshell.leaf import sweep

SWEEP = """
[sweep]
out = "{out}"
ranks_per_run = 1
[base]
R = 0.5
h_lamina = 2.0
eps0_max = 0.004
step = 0.002
[grid]
E_v = [500.0, 1000.0]
"""


def write(tmp_path, name="sweep.toml", text=None):
    p = tmp_path / name
    p.write_text(text if text is not None else SWEEP.format(out=tmp_path / "out"))
    return p


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_sweep_runs_every_point_then_resumes(tmp_path):
    sw = sweep.load(write(tmp_path))
    rows = sweep.run_sweep(sw, progress=False)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    table = read_csv(tmp_path / "out" / "sweep.csv")
    assert [float(r["E_v"]) for r in table] == [500.0, 1000.0]
    # B_v/B_l is linear in E_v: the table carries each run's own summary
    assert float(table[1]["B_v_over_B_l"]) == pytest.approx(2 * float(table[0]["B_v_over_B_l"]), rel=1e-12)
    assert all(r["mode"] == "flat" and r["stable"] == "True" for r in table)  # below eps0_c = 0.01
    assert (tmp_path / "out" / "phase_diagram.png").stat().st_size > 0
    stamps = [(tmp_path / "out" / r["run"] / "summary.json").stat().st_mtime_ns for r in table]
    again = sweep.run_sweep(sweep.load(write(tmp_path)), progress=False)
    assert [r["status"] for r in again] == ["skipped", "skipped"]
    assert stamps == [(tmp_path / "out" / r["run"] / "summary.json").stat().st_mtime_ns for r in table]


def test_bad_sweep_is_refused_before_anything_runs(tmp_path):
    bad = SWEEP.format(out=tmp_path / "out").replace("E_v = [500.0, 1000.0]", "E_v = [500.0, -1.0]")
    with pytest.raises(ValueError, match="E_v: must be > 0"):
        sweep.load(write(tmp_path, text=bad))
    with pytest.raises(ValueError, match="unknown table"):
        sweep.load(write(tmp_path, text="[grids]\nE_v = [1.0]\n"))
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("grid, ok", [("h = [0.1, 0.1000001]", True), ("h = [0.1, 0.1]", False),
                                      ("E_v = [1000, 1000.0]", False)])
def test_distinct_points_get_distinct_folders(tmp_path, grid, ok):
    text = SWEEP.format(out=tmp_path / "out").replace("E_v = [500.0, 1000.0]", grid)
    if ok:
        names = [d.name for _, _, d in sweep.load(write(tmp_path, text=text)).runs]
        assert names == ["h=0.1", "h=0.1000001"]
    else:
        with pytest.raises(ValueError, match="share the folder"):
            sweep.load(write(tmp_path, text=text))
    assert sweep.run_name({"E_v": 1000.0, "h": 0.075}) == "E_v=1000_h=0.075"  # the usual names stay


def test_changed_base_reruns_the_points_it_changes(tmp_path):
    """A summary counts only for the configuration it was written with: after a change of
    [base], every point runs again (no stale result is reported as finished)."""
    first = sweep.run_sweep(sweep.load(write(tmp_path)), progress=False)
    assert [r["status"] for r in first] == ["ok", "ok"]
    changed = SWEEP.format(out=tmp_path / "out").replace("eps0_max = 0.004", "eps0_max = 0.006")
    rows = sweep.run_sweep(sweep.load(write(tmp_path, text=changed)), progress=False)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for r in rows:
        summary = json.loads((tmp_path / "out" / r["run"] / "summary.json").read_text())
        assert summary["config"]["eps0_max"] == 0.006 and summary["eps0_final"] == pytest.approx(0.006, rel=1e-12)
    # a summary beside a config.toml of another configuration (a run replaced half-way) is not trusted
    run_dir = tmp_path / "out" / rows[0]["run"]
    stale = json.loads((run_dir / "summary.json").read_text())
    stale["config"]["E_v"] = 123.0
    (run_dir / "summary.json").write_text(json.dumps(stale))
    again = sweep.run_sweep(sweep.load(write(tmp_path, text=changed)), progress=False)
    assert [r["status"] for r in again] == ["ok", "skipped"]


def test_killed_sweep_resumes_its_point_from_the_checkpoint(tmp_path):
    """A sweep killed (SIGKILL) inside its first point resumes that point from its checkpoint
    and ends with the table of an uninterrupted sweep."""
    ref = tmp_path / "ref"
    ref.mkdir()
    sweep.run_sweep(sweep.load(write(ref, text=SWEEP.format(out=ref / "out"))), progress=False)
    cut = tmp_path / "cut"
    cut.mkdir()
    sweep_file = write(cut, text=SWEEP.format(out=cut / "out"))
    kill_at = Path(__file__).with_name("scripts") / "kill_at.py"  # leafshell's command line, killed at a point
    res = subprocess.run([sys.executable, str(kill_at), "checkpoint:1", "--", "sweep", str(sweep_file), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == -9, res.stderr
    first = cut / "out" / "E_v=500"
    assert (first / "checkpoint.npz").exists() and not (first / "summary.json").exists()
    kept = (first / "states" / "00000.npz").stat().st_mtime_ns  # a resumed run keeps the rows it had
    res = subprocess.run([sys.executable, "-m", "leafshell", "sweep", str(sweep_file)], capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    a, b = read_csv(ref / "out" / "sweep.csv"), read_csv(cut / "out" / "sweep.csv")
    assert [r["status"] for r in b] == ["ok", "ok"]
    assert (first / "states" / "00000.npz").stat().st_mtime_ns == kept
    for x, y in zip(a, b):
        assert x["steps"] == y["steps"] and x["mode"] == y["mode"]
        assert float(y["energy"]) == pytest.approx(float(x["energy"]), rel=1e-9)


def test_a_checkpoint_resumes_only_on_as_many_ranks_and_is_kept_otherwise(tmp_path):
    """A point whose checkpoint one rank wrote, given two by the sweep, fails naming the rank
    count before anything is replaced (it was run afresh, losing the checkpoint's path)."""
    sweep_file = write(tmp_path)
    kill_at = Path(__file__).with_name("scripts") / "kill_at.py"
    res = subprocess.run([sys.executable, str(kill_at), "checkpoint:1", "--", "sweep", str(sweep_file), "--quiet"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == -9, res.stderr
    _, cfg, run_dir = sweep.load(sweep_file).runs[0]
    kept = (run_dir / "checkpoint.npz").read_bytes()
    with pytest.raises(UserError, match=r"written by 1 rank\(s\).*gives the run 2 \(set ranks_per_run = 1"):
        sweep.run_point(cfg, run_dir, comm=_Ranks(2))
    assert (run_dir / "checkpoint.npz").read_bytes() == kept
    assert sweep._mode(run_dir, cfg, 1) == "restart"


class _Ranks:
    """A stand-in communicator of ``size`` ranks, this process rank 0 (only its size is read
    before the refusal)."""

    def __init__(self, size):
        self.size, self.rank = size, 0


def test_task_farm_on_two_ranks_matches_serial(tmp_path, mpirun):
    serial_dir, farm_dir = tmp_path / "serial", tmp_path / "farm"
    serial_dir.mkdir()
    farm_dir.mkdir()
    mpirun(1, "-m", "leafshell", "sweep", str(write(serial_dir, text=SWEEP.format(out=serial_dir / "out"))))
    out = mpirun(2, "-m", "leafshell", "sweep", str(write(farm_dir, text=SWEEP.format(out=farm_dir / "out"))))
    assert "2 group(s) of 1 rank(s)" in out
    s, f = read_csv(serial_dir / "out" / "sweep.csv"), read_csv(farm_dir / "out" / "sweep.csv")
    assert [r["status"] for r in f] == ["ok", "ok"]
    for a, b in zip(s, f):
        assert a["mode"] == b["mode"] and a["dofs"] == b["dofs"]
        assert float(b["w_max_over_W"]) == pytest.approx(float(a["w_max_over_W"]), abs=1e-12)
        assert float(b["energy"]) == pytest.approx(float(a["energy"]), rel=1e-9)  # in-plane shrinkage energy
        assert float(a["energy"]) > 0
        assert float(b["B_v_over_B_l"]) == pytest.approx(float(a["B_v_over_B_l"]), rel=1e-14)


def test_task_farm_resumes_when_one_group_has_only_finished_points(tmp_path, mpirun):
    # E_v = 500 finished by a serial sweep; the farm gives it to group 0, which has nothing to
    # do and waits for group 1's run of E_v = 1000 (PETSc's logging, started by a run, is
    # collective on the world: started by group 1 alone it hung)
    out = tmp_path / "out"
    mpirun(1, "-m", "leafshell", "sweep", str(write(tmp_path, "one.toml", SWEEP.replace("[500.0, 1000.0]", "[500.0]")
                                                  .format(out=out))))
    log = mpirun(2, "-m", "leafshell", "sweep", str(write(tmp_path, "two.toml", SWEEP.format(out=out))), timeout=300)
    assert "2 group(s) of 1 rank(s)" in log
    assert [r["status"] for r in read_csv(out / "sweep.csv")] == ["skipped", "ok"]
    assert "E_v=500: skipped" in log and "E_v=1000: ok" in log


def test_phase_diagram_fold_over_curl_panel(tmp_path):
    """The second panel colours each point by log10(fold / curl); rows without both angles
    (older summaries, flat leaves, failed runs) get none, and without any the panel is left out."""
    from matplotlib.image import imread

    from leafshell.plot import fold_over_curl, plot_phase_diagram

    curl = {"B": 1.0, "h": 1.0, "mode": "C-curl", "stable": True, "status": "ok", "fold_angle": 0.05, "curl_angle": 5.0}
    fold = dict(curl, B=100.0, mode="folded", fold_angle=2.0, curl_angle=0.2)
    old = {k: v for k, v in dict(curl, B=10.0).items() if k != "curl_angle"}
    failed = {"B": 30.0, "h": 1.0, "status": "failed"}
    assert [fold_over_curl(r) for r in (curl, fold)] == pytest.approx([-2.0, 1.0], rel=1e-12)
    assert [fold_over_curl(r) for r in (old, failed, dict(fold, mode="flat"), dict(fold, curl_angle=0.0))] == [None] * 4
    both = plot_phase_diagram([curl, fold, old, failed], ["B", "h"], tmp_path / "both.png")
    one = plot_phase_diagram([old, failed], ["B", "h"], tmp_path / "one.png")
    assert imread(both).shape[1] == 13 * 150 and imread(one).shape[1] == 7 * 150  # two panels, one (150 dpi)
    off = plot_phase_diagram([curl], ["B"], tmp_path / "off.png", angles=False)
    assert imread(off).shape[1] == 7 * 150
