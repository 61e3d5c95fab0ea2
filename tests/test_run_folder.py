"""Failures agreed across ranks, the run-folder checks, checkpoints with a fallback.

Tests marked mpi are collective and also run under ``mpiexec -n 2``."""

from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import numpy as np
import pytest
from mpi4py import MPI

from leafshell.errors import UserError, agree, on_rank0
from leafshell.leaf import config as lc
from leafshell.leaf.run_folder import plan
from leafshell.solve import checkpoint

COARSE = dict(R=0.5, h_lamina=2.0, eps0_max=0.004)


def shared_folder(tmp_path) -> Path:
    """rank 0's tmp_path on every rank (the ranks share the file system)."""
    return Path(MPI.COMM_WORLD.bcast(str(tmp_path), root=0))


@pytest.mark.mpi
def test_a_failure_on_one_rank_reaches_every_rank():
    comm = MPI.COMM_WORLD

    def last_rank_fails():
        if comm.rank == comm.size - 1:
            raise ValueError("bad on the last rank")
        return comm.rank

    with pytest.raises(UserError, match="bad on the last rank"):
        agree(comm, last_rank_fails)
    with pytest.raises(RuntimeError, match="KeyError: 'x'"):
        agree(comm, lambda: {}["x"] if comm.rank == 0 else 0)
    assert agree(comm, lambda: comm.rank) == comm.rank

    def rank0_fails():
        raise UserError("rank 0 looked and refused")

    with pytest.raises(UserError, match="rank 0 looked and refused"):
        on_rank0(comm, rank0_fails)
    assert on_rank0(comm, lambda: comm.rank) == 0  # rank 0's value everywhere


@pytest.mark.mpi
def test_plan_refuses_on_every_rank_before_anything_is_written(tmp_path):
    comm = MPI.COMM_WORLD
    base = shared_folder(tmp_path)
    a_file = base / "A_FILE"
    if comm.rank == 0:
        a_file.write_text("x")
    comm.barrier()
    cfg = lc.from_dict(COARSE)
    with pytest.raises(UserError, match="exists and is not a folder"):
        plan(cfg, a_file, comm=comm)
    with pytest.raises(UserError, match="no checkpoint to resume from"):
        plan(cfg, base / "none", restart=True, comm=comm)
    with pytest.raises(UserError, match=r"about [0-9,]+ unknowns \(estimate; about [0-9.,]+ GB\), above max_dofs = 500,000"):
        plan(lc.from_dict(dict(COARSE, h_lamina=0.002)), base / "big", comm=comm)
    assert plan(lc.from_dict(dict(COARSE, h_lamina=0.002, max_dofs=10**10)), base / "big", comm=comm).estimate > 5e8
    with pytest.raises(UserError, match="exclude each other"):
        plan(cfg, base / "x", restart=True, overwrite=True, comm=comm)
    comm.barrier()
    assert sorted(p.name for p in base.iterdir()) == ["A_FILE"]


@pytest.mark.mpi
def test_checkpoint_round_trip_and_fallback(tmp_path):
    """A checkpoint restores every rank's state and meta; with the newest file damaged the
    previous one is used and the note says why; with both damaged, a UserError names them."""
    from leafshell.leaf.scenario import build_leaf

    comm = MPI.COMM_WORLD
    folder = shared_folder(tmp_path)
    # the penalty koiter: its every entry is free (koiter-hhj's free-edge moments are fixed at 0)
    prob = build_leaf(lc.from_dict(dict(COARSE, bending="penalty")), comm).problem
    rng = np.random.default_rng(comm.rank)
    first = rng.standard_normal(prob.q.x.array.size)
    prob.q.x.array[:] = first
    prob.q.x.scatter_forward()
    first = prob.q.x.array.copy()
    checkpoint.save(folder, prob, {"parameter": 0.1, "path": {"records": []}}, {"other": 2 * first})
    second = first + 1.0
    checkpoint.save(folder, prob, {"parameter": 0.2, "path": {"records": []}}, state=second)
    prob.q.x.array[:] = 0.0
    meta = checkpoint.load(folder, prob)
    assert meta["parameter"] == 0.2 and meta["note"] == "" and meta["file"] == "checkpoint.npz"
    assert np.array_equal(prob.q.x.array, second)
    if comm.rank == 0:
        data = (folder / "checkpoint.npz").read_bytes()
        (folder / "checkpoint.npz").write_bytes(data[: len(data) // 2])
    comm.barrier()
    meta = checkpoint.load(folder, prob)
    assert meta["parameter"] == 0.1 and "checkpoint.npz cannot be read" in meta["note"]
    assert np.array_equal(prob.q.x.array, first) and np.array_equal(meta["extra"]["other"], 2 * first)
    if comm.rank == 0:
        (folder / "checkpoint.prev.npz").write_bytes(b"not a checkpoint")
    comm.barrier()
    with pytest.raises(UserError, match="checkpoint.prev.npz cannot be read.*no checkpoint left"):
        checkpoint.load(folder, prob)


def test_differences_name_the_keys():
    a, b = lc.from_dict(COARSE), lc.from_dict(dict(COARSE, E_v=3000.0, eps0_max=0.01, max_dofs=10))
    assert lc.differences(a, b) == ["E_v: 1000.0 -> 3000.0", "max_dofs: 500000 -> 10", "eps0_max: 0.004 -> 0.01"]
    assert lc.differences(a, b, resumable=True) == ["E_v: 1000.0 -> 3000.0"]  # raised eps0_max, max_dofs: allowed
    assert lc.differences(b, a, resumable=True) == ["E_v: 3000.0 -> 1000.0", "eps0_max: 0.01 -> 0.004"]
    assert lc.same_result(a, lc.from_dict(dict(COARSE, max_dofs=10))) and not lc.same_result(a, b)


@pytest.mark.mpi
def test_final_check_tells_an_equilibrium():
    """summary['converged'] can fail: the flat leaf at eps0 = 0.005 is no equilibrium (the
    lamina must shrink in-plane), Newton's solution from it is."""
    from leafshell.leaf.run import final_check
    from leafshell.leaf.scenario import build_leaf
    from leafshell.solve.continuation import Continuation

    leaf = build_leaf(lc.from_dict(COARSE), MPI.COMM_WORLD)
    leaf.eps0.value = 0.005
    cont = Continuation(leaf.problem, leaf.eps0)
    q0 = leaf.problem.q.x.array.copy()
    before = final_check(cont)
    assert not before["converged"] and before["change"] > 1e-3
    assert np.array_equal(leaf.problem.q.x.array, q0)  # the state is left as it was
    cont.solver.solve()
    after = final_check(cont)
    assert after["converged"] and after["change"] <= 1e-6


def test_two_runs_started_into_one_folder_at_once(tmp_path):
    """One writer per folder: of two runs started into one folder at the same moment (both
    with --overwrite, so only the lock tells them apart) one is refused, with one line naming
    the folder and the run that holds it, and the other's path.h5 is whole and its own."""
    import json
    import subprocess
    import sys

    from leafshell.io.run_files import read_path
    from leafshell.runtime.mpi_launch import mpi_env

    if MPI.COMM_WORLD.size > 1:
        pytest.skip("starts its own processes")
    env = dict(mpi_env(), PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    out = tmp_path / "OUT"

    def start(E_v):
        cmd = [sys.executable, "-m", "leafshell", "run", "--set", "R=0.5", "--set", "h_lamina=2.0", "--set",
               "eps0_max=0.02", "--set", f"E_v={E_v}", "--overwrite", "--quiet", "--out", str(out)]
        return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    runs = {E_v: start(E_v) for E_v in (1000.0, 3000.0)}
    done = {E_v: (p.pid, p.wait(timeout=600), p.communicate()[1]) for E_v, p in runs.items()}
    assert sorted(code for _, code, _ in done.values()) == [0, 2], done
    (winner,) = [E_v for E_v, (_, code, _) in done.items() if code == 0]
    (loser,) = [E_v for E_v in done if E_v != winner]
    lines = [ln for ln in done[loser][2].splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"leafshell run: {out}: in use by leafshell run "
                                                   f"(pid {done[winner][0]} on "), lines
    summary = json.loads((out / "summary.json").read_text())
    data = read_path(out)
    eps0 = list(data["parameter"])
    assert summary["config"]["E_v"] == winner and data["n_rows"] == summary["steps"] == len(eps0) > 3
    assert eps0 == sorted(set(eps0)) and eps0[-1] == 0.02
    assert not (out / ".leafshell.lock").exists()  # released at the end


def test_a_lock_is_released_by_the_kernel_and_names_its_holder(tmp_path):
    """The folder lock of a live process refuses another with its pid; the lock file a killed
    process leaves is taken over at once (its flock died with it)."""
    import os
    import signal
    import subprocess
    import sys

    from leafshell.leaf.run_folder import LOCK_FILE, FolderInUse, FolderLock

    if MPI.COMM_WORLD.size > 1:
        pytest.skip("starts its own process")
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\n"
                               "from leafshell.leaf.run_folder import FolderLock\n"
                               f"FolderLock({str(tmp_path)!r}).acquire(); print('held', flush=True); time.sleep(600)"],
                              stdout=subprocess.PIPE, text=True,
                              env=dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1])))
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(FolderInUse, match=f"in use by leafshell run \\(pid {holder.pid} on "):
            FolderLock(tmp_path).acquire()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert (tmp_path / LOCK_FILE).exists()  # left behind by the kill
    lock = FolderLock(tmp_path, "plot").acquire()
    assert f'"pid": {os.getpid()}' in (tmp_path / LOCK_FILE).read_text()
    lock.release()
    assert not (tmp_path / LOCK_FILE).exists()
