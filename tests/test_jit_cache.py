"""A compile killed half-way leaves a lock in the form cache (leafshell.runtime.jit_cache): the next
process must compile the form again instead of waiting for a mark that never comes."""

import os
import time
from pathlib import Path

import pytest
import ufl

import leafshell  # noqa: F401  (FEniCSx import order)
from leafshell.runtime.compat import dolfinx, jit_options
from leafshell.runtime.jit_cache import STALE_AFTER, clear_stale_locks
from leafshell.meshing.rectangle import rectangle


def _age(path, seconds):
    t = time.time() - seconds
    os.utime(path, (t, t))


def test_only_old_unmarked_locks_are_cleared(tmp_path):
    old, fresh, done = (tmp_path / f"{n}.c" for n in ("old", "fresh", "done"))
    for p in (old, fresh, done):
        p.write_text("")
    (tmp_path / "done.c.cached").write_text("")
    (tmp_path / "fresh.o").write_text("")  # compiling: one of its files was touched just now
    for p in (old, done, tmp_path / "done.c.cached", fresh):
        _age(p, 2 * STALE_AFTER)
    assert clear_stale_locks(tmp_path) == [old]
    assert not old.exists() and (tmp_path / "old.c.stale").exists()
    assert fresh.exists() and done.exists()
    assert clear_stale_locks(tmp_path / "missing") == []


def _mass_form(cache, timeout):
    mesh, _ = rectangle((0.0, 0.0), (1.0, 1.0), 2, 2)
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    return dolfinx.fem.form(u * v * ufl.dx, jit_options=jit_options(cache_dir=str(cache), timeout=timeout))


def test_a_form_whose_compile_was_killed_compiles_again(tmp_path):
    _mass_form(tmp_path, 2)
    (c,) = tmp_path.glob("libffcx_forms_*.c")
    for p in tmp_path.glob(c.stem + ".*"):  # as a kill during the compile leaves it: the .c alone
        if p != c:
            p.unlink()
    _age(c, 2 * STALE_AFTER)
    _mass_form(tmp_path, 2)  # would wait for the mark and time out without the clearing
    assert c.with_suffix(".c.cached").exists()
    c.with_suffix(".c.cached").unlink()
    os.utime(c)  # a lock that may still be in use is left alone: the wait times out
    with pytest.raises(TimeoutError):
        _mass_form(tmp_path, 2)


HOLDER = """
import sys, time
from pathlib import Path
from leafshell.runtime.jit_cache import process_record, take_flock, write_record
c = Path(sys.argv[1])
fd = take_flock(str(c) + ".owner")
write_record(fd, process_record())
open(c, "x").close()
print("compiling", flush=True)
time.sleep(600)
"""


def test_a_wait_for_a_live_compile_is_said_and_a_dead_compilers_lock_taken_over_at_once(tmp_path, capfd):
    """A process that compiles a form holds NAME.c.owner: another one waiting for it says so
    within SAY_AFTER seconds, and once the compiler dies (SIGKILL) takes its lock over at once
    instead of waiting for the timeout."""
    import subprocess
    import sys
    import threading

    from leafshell.runtime.jit_cache import SAY_AFTER

    _mass_form(tmp_path / "probe", 60)
    (c,) = (tmp_path / "probe").glob("libffcx_forms_*.c")  # the form's name
    cache = tmp_path / "cache"
    cache.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(cache / c.name)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "compiling"
        killer = threading.Timer(SAY_AFTER + 2.0, holder.kill)
        killer.start()
        t0 = time.monotonic()
        _mass_form(cache, 600)
        seconds = time.monotonic() - t0
    finally:
        holder.kill()
        holder.wait()
    err = capfd.readouterr().err
    assert f"pid {holder.pid} on" in err and "waiting" in err, err  # said whom it waits for
    assert "did not finish (the process is gone); compiling it here" in err, err
    assert seconds < SAY_AFTER + 2.0 + 20.0  # the compile itself, not the 600 s timeout
    assert (cache / c.name).with_suffix(".c.cached").exists() and (cache / c.name).with_suffix(".c.stale").exists()
    assert not (cache / (c.name + ".owner")).exists()  # released after its compile


def test_a_run_killed_during_its_first_compile_does_not_block_the_next(tmp_path):
    """`leafshell run` with a fresh form cache (XDG_CACHE_HOME), SIGKILLed while it compiles;
    the next run there takes the dead compile's lock over and finishes (no 30 min wait)."""
    import signal
    import subprocess
    import sys

    from leafshell.runtime.mpi_launch import mpi_env

    root = Path(__file__).resolve().parents[1]
    env = dict(mpi_env(), XDG_CACHE_HOME=str(tmp_path / "cache"), PYTHONPATH=str(root))
    env.pop("LEAFSHELL_PORTABLE_KERNELS", None)
    cmd = [sys.executable, "-m", "leafshell", "run", "--set", "R=0.5", "--set", "h_lamina=2.0", "--set",
           "eps0_max=0.004", "--quiet", "--out", str(tmp_path / "OUT")]
    first = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list((tmp_path / "cache").rglob("*.c.owner")) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert list((tmp_path / "cache").rglob("*.c.owner")), "the run never started a compile"
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    unfinished = [p for p in (tmp_path / "cache").rglob("*.c") if not p.with_suffix(".c.cached").exists()]
    assert unfinished  # the kill left a lock
    t0 = time.monotonic()
    res = subprocess.run([*cmd, "--overwrite"], env=env, capture_output=True, text=True, timeout=600)
    seconds = time.monotonic() - t0
    assert res.returncode == 0, res.stderr
    assert "did not finish (the process is gone); compiling it here" in res.stderr
    assert "waiting" not in res.stderr and seconds < 300
