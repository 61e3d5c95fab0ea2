"""Checkpoints of a continuation: the state and the path so far, written atomically.

The state is stored per rank (owned dofs), so a restart needs the same number of ranks and
the same mesh (both are checked). Files: DIR/checkpoint.npz and DIR/checkpoint.json,
each replaced atomically (write to a temporary file, then rename).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np


def _atomic_write(path: Path, write):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save(directory, problem, meta: dict, extra: dict | None = None):
    """Write the state of ``problem``, ``meta`` (JSON-serialisable) and ``extra`` dof arrays
    (name -> full dof array, e.g. a previous state) to ``directory`` (collective)."""
    comm = problem.comm
    n_owned = problem.V.dofmap.index_map.size_local * problem.V.dofmap.index_map_bs
    local = {"state": problem.q.x.array[:n_owned].copy()}
    for name, arr in (extra or {}).items():
        local[name] = np.asarray(arr)[:n_owned].copy()
    parts = comm.gather(local, root=0)
    if comm.rank == 0:
        directory = Path(directory)
        arrays = {f"{name}_rank{r}": a for r, d in enumerate(parts) for name, a in d.items()}
        _atomic_write(directory / "checkpoint.npz", lambda f: np.savez(f, **arrays))
        info = dict(meta, ranks=comm.size, num_dofs=problem.num_dofs)
        _atomic_write(directory / "checkpoint.json", lambda f: f.write(json.dumps(info, indent=1).encode()))
    comm.barrier()


def load(directory, problem) -> dict:
    """Restore the state saved in ``directory`` into ``problem``; returns the saved meta, with
    meta['extra'] = {name: full dof array (ghosts updated)} for the saved extra arrays.

    Raises FileNotFoundError if there is no checkpoint and ValueError if it was written with
    another number of ranks or another discretisation.
    """
    directory = Path(directory)
    comm = problem.comm
    meta = json.loads((directory / "checkpoint.json").read_text())
    if meta["ranks"] != comm.size or meta["num_dofs"] != problem.num_dofs:
        raise ValueError(f"checkpoint in {directory} was written with {meta['ranks']} ranks and "
                         f"{meta['num_dofs']} dofs; this run has {comm.size} ranks and {problem.num_dofs} dofs")
    n_owned = problem.V.dofmap.index_map.size_local * problem.V.dofmap.index_map_bs
    suffix = f"_rank{comm.rank}"
    with np.load(directory / "checkpoint.npz") as data:
        arrays = {k[: -len(suffix)]: data[k] for k in data.files if k.endswith(suffix)}
    if len(arrays["state"]) != n_owned:
        raise ValueError("checkpoint partition does not match this run's (same ranks, same mesh needed)")
    saved = problem.q.x.array.copy()
    meta["extra"] = {}
    for name, arr in arrays.items():
        problem.q.x.array[:n_owned] = arr
        problem.q.x.scatter_forward()
        if name != "state":
            meta["extra"][name] = problem.q.x.array.copy()
    problem.q.x.array[:n_owned] = arrays["state"]
    problem.q.x.scatter_forward()
    del saved
    return meta


def exists(directory) -> bool:
    d = Path(directory)
    return (d / "checkpoint.json").exists() and (d / "checkpoint.npz").exists()
