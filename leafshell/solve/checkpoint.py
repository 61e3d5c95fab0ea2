"""Checkpoints of a continuation: the state, the path so far and what the driver does next.

One file, DIR/checkpoint.npz: the state (and any extra arrays, e.g. the predictor's previous
state) in leafshell.io.states' partition-free layout and the meta (JSON) as its "header",
replaced atomically. The checkpoint before it is kept as DIR/checkpoint.prev.npz; a newest file that
cannot be read is passed over for it (the caller is told). A restart needs the same number
of ranks and the same mesh (both checked).
"""

from __future__ import annotations

import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np

from leafshell.errors import UserError, on_rank0
from leafshell.io import states

CHECKPOINT, PREVIOUS, LEGACY_META = "checkpoint.npz", "checkpoint.prev.npz", "checkpoint.json"


def _keep_previous(directory: Path):
    """checkpoint.prev.npz := checkpoint.npz (a hard link, else a copy); the newest stays in place."""
    current = directory / CHECKPOINT
    if not current.exists():
        return
    tmp = directory / f".{PREVIOUS}.tmp"
    tmp.unlink(missing_ok=True)
    try:
        os.link(current, tmp)
    except OSError:
        shutil.copyfile(current, tmp)
    os.replace(tmp, directory / PREVIOUS)


def save(directory, problem, meta: dict, extra: dict | None = None, state=None):
    """Write a checkpoint to ``directory`` (collective), the one before kept as the previous.

    Args:
        directory: the folder (made if needed).
        problem: the problem whose dof layout the arrays have.
        meta: JSON-serialisable data (the driver's: parameter, step, path, ...).
        extra: further dof arrays, {name: full local dof array}.
        state: the state to save (default: problem.q's array).
    """
    directory = Path(directory)
    info = dict(meta, ranks=problem.comm.size, num_dofs=problem.num_dofs)
    arrays = {"state": problem.q.x.array if state is None else state, **(extra or {})}
    if problem.comm.rank == 0:
        directory.mkdir(parents=True, exist_ok=True)
        _keep_previous(directory)
    states.save(directory / CHECKPOINT, problem, arrays, header=json.dumps(info).encode())


def _read(path: Path) -> dict:
    """The meta of checkpoint file ``path``, after reading every array (ValueError if any part
    of the file is damaged)."""
    with np.load(path) as data:
        for name in data.files:  # reads and CRC-checks every member
            data[name]
        if "header" in data.files:
            return json.loads(data["header"].tobytes())
    legacy = path.with_name(LEGACY_META)
    if path.name == CHECKPOINT and legacy.exists():  # the two-file format of earlier versions
        return json.loads(legacy.read_text())
    raise ValueError("no meta data")


def select(directory):
    """The checkpoint to resume from in ``directory``: the newest, or the previous one if the
    newest cannot be read. Not collective (rank 0's job).

    Args:
        directory: the folder.

    Returns:
        (file name, meta, note): ``note`` says why the newest was passed over ("" if not).

    Raises:
        UserError: if there is none, or none can be read.
    """
    directory = Path(directory)
    problems = []
    for name in (CHECKPOINT, PREVIOUS):
        path = directory / name
        if not path.exists():
            continue
        try:
            meta = _read(path)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            problems.append(f"{path} cannot be read ({type(exc).__name__}: {exc})")
            continue
        note = f"{'; '.join(problems)}: resuming from {name}" if problems else ""
        return name, meta, note
    if problems:
        raise UserError("; ".join(problems) + "; no checkpoint left to resume from")
    raise UserError(f"{directory}: no checkpoint to resume from (run without --restart to start a new run)")


def load(directory, problem) -> dict:
    """Restore the checkpoint of ``directory`` (see :func:`select`) into ``problem`` (collective).

    Args:
        directory: the folder.
        problem: the problem; problem.q receives the saved state.

    Returns:
        The meta, with meta['extra'] = {name: full dof array (ghosts updated)} for the saved
        extra arrays and meta['file'], meta['note'] as from select.

    Raises:
        UserError: if there is none, or it was written with another number of ranks or
            another discretisation.
    """
    directory = Path(directory)
    comm = problem.comm
    name, meta, note = on_rank0(comm, select, directory)
    if meta["ranks"] != comm.size or meta["num_dofs"] != problem.num_dofs:
        raise UserError(f"{directory / name} was written with {meta['ranks']} ranks and {meta['num_dofs']} dofs; "
                        f"this run has {comm.size} ranks and {problem.num_dofs} dofs")
    arrays = states.load(directory / name, problem)
    problem.q.x.array[:] = arrays.pop("state")
    meta.update(extra=arrays, file=name, note=note)
    return meta


def exists(directory) -> bool:
    """Whether ``directory`` holds a checkpoint (this rank looks at the file system; not collective).

    Args:
        directory: the run's folder (str or Path).

    Returns:
        True if it holds a checkpoint file or its previous copy, readable or not (select tells).
    """
    d = Path(directory)
    return (d / CHECKPOINT).exists() or (d / PREVIOUS).exists()
