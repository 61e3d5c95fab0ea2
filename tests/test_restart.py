"""A leaf run killed mid-way and resumed with --restart yields the same path."""

import json
import signal
import subprocess
import sys
import time

import pytest

ARGS = ["--set", "R=0.5", "--set", "h_lamina=2.0", "--set", "eps0_max=0.02", "--quiet"]


def leafshell_run(out, *extra):
    return subprocess.run([sys.executable, "-m", "leafshell", "run", *ARGS, "--out", str(out), *extra],
                          capture_output=True, text=True, timeout=900)


def states_in_checkpoint(out):
    try:
        return len(json.loads((out / "checkpoint.json").read_text())["path"]["records"])
    except (OSError, ValueError, KeyError):
        return 0


@pytest.mark.slow
def test_kill_and_restart_gives_the_same_path(tmp_path):
    ref = tmp_path / "reference"
    res = leafshell_run(ref)
    assert res.returncode == 0, res.stderr
    ref_path = json.loads((ref / "checkpoint.json").read_text())["path"]["records"]
    summary = json.loads((ref / "summary.json").read_text())  # factorisations are part of the solve time
    assert 0 < summary["factorisation_seconds"] < summary["solve_seconds"] < summary["seconds"]

    cut = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "leafshell", "run", *ARGS, "--out", str(cut)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 600
    while states_in_checkpoint(cut) < 5 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, "the run finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_before = states_in_checkpoint(cut)
    assert 5 <= n_before < len(ref_path)

    res = leafshell_run(cut, "--restart")
    assert res.returncode == 0, res.stderr
    path = json.loads((cut / "checkpoint.json").read_text())["path"]["records"]
    assert len(path) == len(ref_path)
    for a, b in zip(path, ref_path):
        assert a["kind"] == b["kind"] and a["negative"] == b["negative"] and a["stable"] == b["stable"]
        assert a["parameter"] == pytest.approx(b["parameter"], rel=1e-12)
        assert a["energy"] == pytest.approx(b["energy"], rel=1e-7, abs=1e-12)
        assert a["max_deflection"] == pytest.approx(b["max_deflection"], rel=1e-6, abs=1e-9)
