"""A leaf run killed (SIGKILL, a real subprocess) and resumed with --restart gives the path of
an uninterrupted run, whatever the kill point: right after the checkpoint of each record kind
(start, step, bisect with its pending branch switch, switch, a state reached by energy
descent) and between path.h5's row and the checkpoint. Compared: every row of path.h5 (eps0,
kind, energies to 1e-7, mode, stability), the row count, the summary, states/ and the
ParaView output's step count."""

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from leafshell.io.run_files import read_path

# the coarse leaf to eps0 = 0.04; Newton capped at 8 iterations, so a long step on the buckled
# branch is reached by energy descent: start, steps, bisect, switch, steps, descent, steps
ARGS = ["--set", "R=0.5", "--set", "h_lamina=2.0", "--set", "eps0_max=0.04", "--set", "newton_max_it=8", "--quiet"]
KILL_AT = str(Path(__file__).with_name("scripts") / "kill_at.py")  # leafshell's command line, killed at a point


def leafshell_run(out, *extra, kill_at=None, args=ARGS, ranks=1):
    from leafshell.runtime.mpi_launch import mpi_env, mpiexec_command

    launch = [KILL_AT, kill_at, "--"] if kill_at else ["-m", "leafshell"]
    cmd = [sys.executable, *launch, "run", *args, "--out", str(out), *extra]
    return subprocess.run(mpiexec_command(ranks) + cmd if ranks > 1 else cmd, capture_output=True, text=True,
                          timeout=900, env=mpi_env())


def label(kind, note):
    return "descent" if "energy descent" in note else kind


def vtx_steps(folder):
    """Steps in displacement.bp: the 's' (step) records of ADIOS2's BP5 index md.idx (a 64-byte
    header, then records of one type byte and a uint64 length); None for another format."""
    try:
        data = (folder / "displacement.bp" / "md.idx").read_bytes()
    except OSError:
        return None
    pos, steps = 64, 0
    while pos + 9 <= len(data):
        kind, length = data[pos:pos + 1], struct.unpack("<Q", data[pos + 1:pos + 9])[0]
        steps += kind == b"s"
        pos += 9 + length
    return steps if pos == len(data) else None


def summary(out):
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("restart") / "reference"
    res = leafshell_run(out)
    assert res.returncode == 0, res.stderr
    path = read_path(out)
    labels = [label(k, n) for k, n in zip(path["kind"], path["note"])]
    assert {"start", "step", "bisect", "switch", "descent"} <= set(labels), labels
    return out, path, labels


def assert_same_run(out, ref):
    """Every row, the summary, the states and the field output of ``out`` equal ``ref``'s
    (on any ranks: the state files do not depend on the partition). eps0 agrees to 1e-7 like the
    energies: a located critical point is the root of eigenvalues from iterative solves
    (SLEPc, Newton to its tolerance), so it moves with their round-off (measured: 1.2e-9
    relative between a run and its restart on the same rank; 2.7e-9 across rank counts)."""
    rtol_parameter = 1e-7
    a, b = read_path(out), read_path(ref)
    assert a["n_rows"] == b["n_rows"] == summary(ref)["steps"]
    for name in ("kind", "mode", "stable", "negative", "note", "step"):
        assert list(a[name]) == list(b[name]), name
    np.testing.assert_allclose(a["parameter"], b["parameter"], rtol=rtol_parameter)
    np.testing.assert_allclose(a["energy"], b["energy"], rtol=1e-7, atol=1e-12)
    for kind, regions in b["energies"].items():
        for region, values in regions.items():
            np.testing.assert_allclose(a["energies"][kind][region], values, rtol=1e-7, atol=1e-12)
    sa, sb = summary(out), summary(ref)
    for key in ("eps0_final", "mode", "stable", "steps", "negative_directions", "converged", "dofs"):
        assert sa[key] == sb[key], key
    for key in ("eps0_c", "energy", "kappa_x", "w_max_over_W"):
        assert sa[key] == (sb[key] if sb[key] is None else pytest.approx(sb[key], rel=1e-7, abs=1e-9)), key
    critical = [c["parameter"] for c in sb["critical"]]
    assert [c["parameter"] for c in sa["critical"]] == pytest.approx(critical, rel=rtol_parameter)
    assert sorted(p.name for p in (out / "states").iterdir()) == sorted(p.name for p in (ref / "states").iterdir())
    last = f"{b['n_rows'] - 1:05d}.npz"
    with np.load(out / "states" / last) as qa, np.load(ref / "states" / last) as qb:
        scale = np.abs(qb["state"]).max()
        np.testing.assert_allclose(qa["state"], qb["state"], rtol=0, atol=1e-7 * scale)
    assert vtx_steps(out) in (None, b["n_rows"]) and vtx_steps(ref) in (None, b["n_rows"])
    assert vtx_steps(ref) is not None or (ref / "displacement.xdmf").exists()


@pytest.mark.slow
@pytest.mark.parametrize("where, kind, ranks", [
    ("checkpoint", "start", 1), ("checkpoint", "step", 1), ("checkpoint", "bisect", 1), ("checkpoint", "switch", 1),
    ("checkpoint", "descent", 1), ("row", "bisect", 1), ("checkpoint", "bisect", 2)])
def test_killed_anywhere_restart_gives_the_same_run(reference, tmp_path, where, kind, ranks):
    """On two ranks the killed and resumed run is compared with the serial one."""
    ref, ref_path, labels = reference
    n = labels.index(kind)
    out = tmp_path / "killed"
    res = leafshell_run(out, kill_at=f"{where}:{n}", ranks=ranks)
    assert res.returncode in ((-9,) if ranks == 1 else (9, 137, -9)), res.stderr  # killed where asked
    assert read_path(out)["n_rows"] == n + 1  # the row is written; its checkpoint too unless where == "row"
    assert not (out / "summary.json").exists()
    res = leafshell_run(out, "--restart", ranks=ranks)
    assert res.returncode == 0, res.stderr
    assert_same_run(out, ref)


@pytest.mark.slow
def test_raising_eps0_max_continues_like_a_station(tmp_path):
    """--restart with a raised eps0_max continues a finished run: the result is the run to the
    new eps0_max with the old one as a station (the path lands on it)."""
    short = [a if a != "eps0_max=0.04" else "eps0_max=0.018" for a in ARGS]
    out = tmp_path / "continued"
    assert leafshell_run(out, args=short).returncode == 0
    res = leafshell_run(out, "--restart", "--set", "eps0_max=0.025", args=short)
    assert res.returncode == 0, res.stderr
    station = tmp_path / "station"
    assert leafshell_run(station, "--set", "eps0_max=0.025", "--set", "eps0_stations=[0.018]", args=short).returncode == 0
    assert_same_run(out, station)
    assert summary(out)["config"]["eps0_max"] == 0.025
