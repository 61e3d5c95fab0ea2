"""A compile killed half-way leaves a lock in the form cache (leafshell.runtime.jit_cache): the next
process must compile the form again instead of waiting for a mark that never comes."""

import os
import time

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
