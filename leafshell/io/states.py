"""The full solution of distributed states on disk: each rank's owned dofs, gathered to rank 0.

A file holds, for every rank r, arrays ``<name>_rank<r>``; reading it back needs the same
number of ranks and the same mesh partition (the caller checks both). Files are replaced
atomically (leafshell.io.atomic). ``STATES_DIR``/<row>.npz holds row <row> of a run's
path.h5 (the state vector), so the ParaView output can be rebuilt after a restart.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from leafshell.errors import agree
from leafshell.io import atomic

STATES_DIR = "states"


def owned_size(problem) -> int:
    """Number of dofs this rank owns (entries of problem.q.x.array that it writes)."""
    imap = problem.V.dofmap.index_map
    return imap.size_local * problem.V.dofmap.index_map_bs


def save(path, problem, arrays: dict, header: bytes | None = None) -> None:
    """Write {name: full dof array} (this rank's owned part of each) to ``path`` (collective;
    rank 0 writes). ``header``: bytes stored as the array "header" (e.g. JSON)."""
    n = owned_size(problem)
    parts = problem.comm.gather({k: np.asarray(a)[:n].copy() for k, a in arrays.items()}, root=0)
    if problem.comm.rank == 0:
        out = {f"{k}_rank{r}": a for r, d in enumerate(parts) for k, a in d.items()}
        if header is not None:
            out["header"] = np.frombuffer(header, dtype=np.uint8)
        buf = io.BytesIO()
        np.savez(buf, **out)
        atomic.write_bytes(path, buf.getvalue())
    problem.comm.barrier()


def read_header(path) -> bytes:
    """The header bytes of a file written by :func:`save` (any rank; reads only that array)."""
    with np.load(path) as data:
        return data["header"].tobytes()


def load(path, problem) -> dict:
    """{name: full dof array, ghosts updated} of this rank from ``path`` (every rank reads
    its own part; problem.q is left as it was). UserError on every rank if the file does not
    match this run's partition on any."""
    n = owned_size(problem)
    suffix = f"_rank{problem.comm.rank}"

    def read():
        with np.load(path) as data:
            own = {k[: -len(suffix)]: data[k] for k in data.files if k.endswith(suffix)}
        if not own or any(len(a) != n for a in own.values()):
            raise ValueError(f"{path} does not match this run's mesh partition (same ranks and mesh needed)")
        return own

    own = agree(problem.comm, read)
    saved = problem.q.x.array.copy()
    out = {}
    try:
        for name, arr in own.items():
            problem.q.x.array[:n] = arr
            problem.q.x.scatter_forward()
            out[name] = problem.q.x.array.copy()
    finally:
        problem.q.x.array[:] = saved
    return out


def state_file(out_dir, row: int) -> Path:
    return Path(out_dir) / STATES_DIR / f"{row:05d}.npz"


def save_row(out_dir, row: int, problem) -> None:
    """The current state problem.q as row ``row`` of the run in ``out_dir`` (collective)."""
    if problem.comm.rank == 0:
        (Path(out_dir) / STATES_DIR).mkdir(exist_ok=True)
    save(state_file(out_dir, row), problem, {"state": problem.q.x.array})


def load_row(out_dir, row: int, problem):
    """The state of row ``row`` (full dof array of this rank; problem.q unchanged)."""
    return load(state_file(out_dir, row), problem)["state"]


def cut_rows(out_dir, n_rows: int) -> None:
    """Delete the state files of rows >= n_rows (rank 0's job; call on rank 0)."""
    d = Path(out_dir) / STATES_DIR
    for f in d.glob("*.npz") if d.is_dir() else ():
        if f.stem.isdigit() and int(f.stem) >= n_rows:
            f.unlink()


def rows_present(out_dir) -> int:
    """Number of consecutive state files from row 0 (rank 0)."""
    n = 0
    while state_file(out_dir, n).exists():
        n += 1
    return n
