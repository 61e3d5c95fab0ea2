"""A run folder as a transaction: every check before anything is written, on every rank.

:func:`one_writer` (a decorator of ``run_leaf``) and :func:`lock` give a folder one writer:
rank 0 checks the path (:func:`check_out`) and takes the folder's lock
(:class:`FolderLock`) before anything is computed or written, and holds it until the run
ends, however it ends. :func:`plan` (collective) then checks the mesh-size estimate and the
leaf's geometry on every rank, then the output folder on rank 0, and either returns the same
:class:`Plan` on every rank or raises the same UserError on every rank (nothing written).
The rules:

- a fresh run goes into a folder that does not exist, or holds no run (no config.toml,
  path.h5, summary.json, checkpoint or manifest.json); ``overwrite`` replaces a run that is
  there, removing only the files the run wrote, and refuses (naming them) if files it did not
  write have its files' names or lie in its folders;
- ``restart`` resumes from the folder's checkpoint (the previous one if the newest cannot be
  read), only with the configuration it was written with (eps0_max may be raised, max_dofs
  may change); path.h5 must hold at least the checkpoint's rows (it is cut back to them), and
  path.h5 and the state files it rebuilds the ParaView output from must be readable;
- ``restart`` on a finished run (summary.json, same configuration) has nothing to do.
"""

from __future__ import annotations

import errno
import fcntl
import functools
import inspect
import json
import os
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from leafshell.errors import UserError, agree, on_rank0
from leafshell.runtime import jit_cache
from leafshell.io import run_files, states
from leafshell.leaf import config as leaf_config
from leafshell.leaf.mesh_estimate import check_size
from leafshell.solve import checkpoint

LOCK_FILE = ".leafshell.lock"


class FolderInUse(UserError):
    """Another process holds the folder's lock (exit code 2)."""


# ----------------------------------------------------------------------------- the path
def check_out(out, what: str = "--out") -> Path:
    """``out`` as a Path if a run can write there, else UserError naming it (no file
    written): not empty, no dangling symlink or symlink loop on the way, not a file or under
    one, and a folder there or above it in which a folder can be made (tried with a temporary
    folder, removed at once: this catches read-only file systems and /proc, which
    permissions alone do not tell)."""
    if not str(out).strip():
        raise UserError(f"{what} is empty: name a folder")
    out = Path(out)
    for p in (out, *out.parents):
        if p.is_symlink():
            try:
                p.stat()
            except OSError as exc:
                kind = "a symlink loop" if exc.errno == errno.ELOOP else f"a symlink to the missing {os.readlink(p)}"
                raise UserError(f"{what} {out}: {p} is {kind}") from None
        if p.exists():
            break
    if out.exists() and not out.is_dir():
        raise UserError(f"{what} {out}: exists and is not a folder")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise UserError(f"{what} {out}: cannot write in {existing} (a file)")
    try:
        os.rmdir(tempfile.mkdtemp(dir=existing, prefix=".leafshell-probe-"))
    except OSError as exc:
        raise UserError(f"{what} {out}: cannot write in {existing} ({exc.strerror})") from None
    return out


# ----------------------------------------------------------------------------- the lock
def holder_text(info: dict) -> str:
    """A lock's holder in words (``info``: its process record)."""
    if not info:
        return "a process that is starting"
    return (f"leafshell {info.get('what', '?')} (pid {info.get('pid', '?')} on {info.get('host', '?')}, "
            f"since {info.get('since', '?')})")


def _flock_or_record(fd):
    """Take the flock of ``fd`` (BlockingIOError if held). Where the file system has none,
    the lock file's record decides: one naming a live process (or another machine) holds it."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if isinstance(exc, BlockingIOError) or exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
            raise
        info = jit_cache.read_record(fd)
        if info and jit_cache.record_alive(info):
            raise BlockingIOError(errno.EAGAIN, "held") from None


class FolderLock:
    """The lock of one run folder: ``OUT/.leafshell.lock``, an open file with an exclusive
    flock (so the kernel releases it when its process ends, also by SIGKILL) that names its
    holder (pid, host, start time). A lock file left by a process that has ended is free
    again at once; where the file system has no flock, one naming a process of this machine
    that has ended is taken over, one naming a live process or another machine refused.
    :meth:`release` removes the file."""

    def __init__(self, folder, what: str = "run"):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_FILE
        self.what = what
        self.fd = None
        self.created = None  # the topmost folder this lock made (removed on release if empty)

    def acquire(self):
        """Take the lock (making the folder if needed) or raise FolderInUse naming the holder,
        UserError if the folder cannot be written."""
        try:
            missing = [p for p in (self.folder, *self.folder.parents) if not p.exists()]
            self.folder.mkdir(parents=True, exist_ok=True)
            self.created = missing[-1] if missing else None
            while self.fd is None:
                self.fd = jit_cache.take_flock(self.path, _flock_or_record)
                if self.fd is None and self.path.exists():
                    raise FolderInUse(f"{self.folder}: in use by {holder_text(self._holder())}; wait for it to end "
                                      f"or use another folder")
            jit_cache.write_record(self.fd, jit_cache.process_record(what=self.what))
        except FolderInUse:
            self._remove_created()
            raise
        except OSError as exc:
            self.release()
            raise UserError(f"{self.folder}: cannot write in it ({exc.strerror})") from None
        return self

    def _holder(self) -> dict:
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return {}
        try:
            return jit_cache.read_record(fd)
        finally:
            os.close(fd)

    def release(self):
        """Remove the lock file and let go (and remove the folders the lock made, if nothing
        was written into them)."""
        if self.fd is not None:
            fd, self.fd = self.fd, None
            jit_cache.release_flock(fd, self.path)
        self._remove_created()

    def _remove_created(self):
        if self.created is None:
            return
        for p in (self.folder, *self.folder.parents):
            try:
                p.rmdir()
            except OSError:  # not empty (the run wrote), or already gone
                break
            if p == self.created:
                break
        self.created = None


@contextmanager
def lock(out, comm=None, *, what: str = "run", check: bool = True):
    """Hold the lock of folder ``out`` on rank 0 of ``comm`` (collective): the path checked
    (:func:`check_out`, unless ``check`` is false) and the lock taken before the body runs,
    the same UserError on every rank otherwise; released however the body ends."""
    held = None

    def take():
        nonlocal held
        folder = check_out(out) if check else Path(out)
        held = FolderLock(folder, what).acquire()

    on_rank0(comm, take)
    try:
        yield
    finally:
        if held is not None:
            held.release()


def one_writer(run):
    """Decorate ``run(config, out_dir, ..., comm=None, ...)`` so that it runs holding the lock
    of ``out_dir`` (:func:`lock`), taken before anything else it does."""
    signature = inspect.signature(run)

    @functools.wraps(run)
    def locked(*args, **kwargs):
        from mpi4py import MPI

        bound = signature.bind(*args, **kwargs)
        bound.apply_defaults()
        with lock(bound.arguments["out_dir"], bound.arguments["comm"] or MPI.COMM_WORLD):
            return run(*args, **kwargs)

    return locked


# ----------------------------------------------------------------------------- the plan
@dataclass
class Plan:
    """What a run does to its folder. replace: remove the run there first (--overwrite);
    restart: resume from the checkpoint with ``rows`` records at ``parameters`` (eps0 of
    each); finished: the summary of a run with nothing left to do; estimate: the estimated
    number of unknowns; notes: lines to tell the user."""

    out: Path
    replace: bool = False
    restart: bool = False
    rows: int = 0
    parameters: list = field(default_factory=list)
    finished: dict | None = None
    estimate: int = 0
    notes: list = field(default_factory=list)


def _saved_config(out: Path):
    path = out / run_files.CONFIG_FILE
    if not path.exists():
        raise UserError(f"{out}: no {run_files.CONFIG_FILE} beside the checkpoint, so its configuration is unknown; "
                        f"start a new run (--overwrite)")
    try:
        return leaf_config.from_dict(leaf_config.read_toml(path))
    except ValueError as exc:
        text = str(exc)
        raise UserError(text if text.startswith(str(path)) else f"{path}: {text}") from None


def _path_rows(out: Path) -> int:
    if not (out / run_files.PATH_FILE).exists():
        return 0
    try:
        return run_files.check_path(out)
    except ValueError as exc:
        raise UserError(f"{exc}; start a new run (--overwrite)") from None


def _written_by_run(out: Path):
    """The names of the files a leafshell run wrote in ``out``: its manifest's, or for a run
    of a version before manifests (a config.toml that is a leaf's configuration) RUN_FILES;
    None if no run wrote there."""
    names = run_files.manifest_names(out)
    if names is not None:
        return names
    try:
        leaf_config.from_dict(leaf_config.read_toml(out / run_files.CONFIG_FILE))
    except ValueError:
        return None
    return run_files.RUN_FILES


def _named(names, at_most=6) -> str:
    shown = ", ".join(names[:at_most])
    return shown + (f" and {len(names) - at_most} more" if len(names) > at_most else "")


def check_folder(out, config, *, restart: bool, overwrite: bool, ranks: int) -> Plan:
    """The checks of the output folder (rank 0's job, no communication); see the module docstring."""
    out = check_out(out)
    held = [n for n in run_files.RUN_MARKERS if (out / n).exists()]
    if not restart:
        if held and not overwrite:
            raise UserError(f"{out} holds a run ({', '.join(held)}): --restart resumes it, --overwrite replaces it")
        foreign = run_files.foreign_files(out, _written_by_run(out)) if held else []
        if foreign:
            raise UserError(f"{out}: --overwrite would remove files that no leafshell run wrote there: "
                            f"{_named(foreign)}; move them away or use another folder")
        return Plan(out, replace=bool(held))
    name, meta, note = checkpoint.select(out)
    if meta["ranks"] != ranks:
        raise UserError(f"{out / name} was written by {meta['ranks']} rank(s); resume it with as many "
                        f"(this run has {ranks})")
    saved = _saved_config(out)
    if config.eps0_max < saved.eps0_max:
        raise UserError(f"{out}: eps0_max = {config.eps0_max} is below the run's {saved.eps0_max}; --restart can "
                        f"only raise eps0_max")
    diffs = leaf_config.differences(saved, config, resumable=True)
    if diffs:
        raise UserError(f"{out} was run with another configuration ({'; '.join(diffs)}); only eps0_max may be "
                        f"raised on --restart")
    records = meta["path"]["records"]
    rows = _path_rows(out)
    if rows < len(records):
        raise UserError(f"{out / run_files.PATH_FILE} has {rows} of the checkpoint's {len(records)} rows; "
                        f"cannot resume (start a new run with --overwrite)")
    plan = Plan(out, restart=True, rows=len(records), parameters=[r["parameter"] for r in records],
                notes=[note] if note else [])
    present = states.rows_present(out)
    for row in range(min(present, len(records))):  # the ParaView output is rebuilt from them
        try:
            states.check_file(states.state_file(out, row))
        except ValueError as exc:
            raise UserError(f"{exc}: {run_files.VTX_FILE} is rebuilt from the states, so --restart stops here "
                            f"(remove the damaged state files to resume without them)") from None
    if present < len(records):
        plan.notes.append(f"{out / states.STATES_DIR} lacks states of this run: {run_files.VTX_FILE} keeps only "
                          f"the states from here on")
    summary = out / run_files.SUMMARY_FILE
    if summary.exists() and config.eps0_max == saved.eps0_max and "then" not in meta:
        try:
            plan.finished = json.loads(summary.read_text())
        except (ValueError, OSError):
            plan.finished = None  # a damaged summary: resume, which writes it again
    return plan


def plan(config, out, *, restart=False, overwrite=False, comm) -> Plan:
    """Check everything a run needs before it writes anything (collective): the mesh-size
    estimate and geometry on every rank, the folder on rank 0. Returns the Plan on every
    rank or raises the same UserError on every rank."""
    if restart and overwrite:
        raise UserError("--restart and --overwrite exclude each other")
    estimate = agree(comm, check_size, config)
    p = on_rank0(comm, lambda: check_folder(out, config, restart=restart, overwrite=overwrite, ranks=comm.size))
    p.estimate = estimate
    p.notes.extend(leaf_config.no_effect(config))
    return p
