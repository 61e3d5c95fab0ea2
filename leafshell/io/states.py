"""The full solution of distributed states on disk, independent of the mesh partition.

A file holds each array as its values on every cell of the mesh: ``<name>`` of shape
(cells, dofs per cell), row c for the cell with original (input) index c, and ``midpoints``
(cells, 3), which identify the mesh. Dofs whose meaning follows the orientation of the
cell's edges (HHJ moments) are stored in the reference cell's basis. Any partition of the same mesh (any number of ranks,
any partitioner) reads it back; a file of another mesh or discretisation is refused. Files
are replaced atomically (leafshell.io.atomic). ``STATES_DIR``/<row>.npz holds row <row> of
a run's path.h5 (the state vector), so the ParaView output can be rebuilt after a restart.
Files of the earlier per-rank layout (``<name>_rank<r>``) are still read, on the ranks and
partition that wrote them.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np

from leafshell.runtime.compat import dolfinx
from leafshell.errors import agree
from leafshell.io import atomic

STATES_DIR = "states"
MIDPOINTS = "midpoints"
HEADER = "header"


def owned_size(problem) -> int:
    """Number of dofs this rank owns (entries of problem.q.x.array that it writes)."""
    imap = problem.V.dofmap.index_map
    return imap.size_local * problem.V.dofmap.index_map_bs


def _cells(problem, ghosts: bool):
    """(original indices, dof indices into q.x.array (cells, dofs per cell), midpoints
    (cells, 3)) of this rank's owned cells, and its ghost cells too if ``ghosts``."""
    mesh, dofmap = problem.V.mesh, problem.V.dofmap
    tdim = mesh.topology.dim
    imap = mesh.topology.index_map(tdim)
    n = imap.size_local + (imap.num_ghosts if ghosts else 0)
    bs = dofmap.bs
    blocks = np.asarray(dofmap.list)[:n]
    dofs = (blocks[:, :, None] * bs + np.arange(bs)).reshape(n, -1)
    original = np.asarray(mesh.topology.original_cell_index)[:n]
    midpoints = dolfinx.mesh.compute_midpoints(mesh, tdim, np.arange(n, dtype=np.int32))
    return original, dofs, midpoints


def _reference(problem, values, dofs, inverse: bool = False):
    """Cell values (cells, dofs per cell; dofs: their indices into q.x.array) with the
    orientation-dependent parts in the reference basis of each cell (inverse: back). The HHJ
    moments' two dofs on an edge swap with the edge's direction, which follows the global
    vertex numbering and so the partition; in the reference cell's basis they are the same on
    any partition. Parts without such dofs (Lagrange) are left as they are."""
    V = problem.V
    if not V.element.needs_dof_transformations or V.num_sub_spaces == 0:
        return values
    mesh = V.mesh
    mesh.topology.create_entity_permutations()
    info = np.asarray(mesh.topology.get_cell_permutation_info())[: len(values)]
    out = np.array(values, dtype=np.float64, copy=True)
    for i in range(V.num_sub_spaces):
        S = V.sub(i)
        if not S.element.needs_dof_transformations:
            continue
        sub = np.asarray(S.dofmap.list)[: len(values)]  # indices into q.x.array (bs 1 in a mixed space)
        pos = np.argmax(dofs[:, None, :] == sub[:, :, None], axis=2)  # where each sub dof sits in the cell's row
        x = np.ascontiguousarray(out[np.arange(len(values))[:, None], pos]).reshape(-1)
        (S.element.Tt_apply if inverse else S.element.Tt_inv_apply)(x, info, 1)
        out[np.arange(len(values))[:, None], pos] = x.reshape(len(values), -1)
    return out


def _with_ghosts(problem, array):
    """A copy of full dof array ``array`` whose ghost entries are its owners' values."""
    n = owned_size(problem)
    w = dolfinx.fem.Function(problem.V)
    w.x.array[:n] = np.asarray(array)[:n]
    w.x.scatter_forward()
    return w.x.array.copy()


def save(path, problem, arrays: dict, header: bytes | None = None) -> None:
    """Write {name: full dof array} to ``path`` (collective; rank 0 writes). Only the owned
    entries of each array are used. ``header``: bytes stored as the array "header" (e.g. JSON)."""
    original, dofs, midpoints = _cells(problem, ghosts=False)
    local = {name: _reference(problem, _with_ghosts(problem, a)[dofs], dofs) for name, a in arrays.items()}
    parts = problem.comm.gather((original, midpoints, local), root=0)
    if problem.comm.rank == 0:
        n_cells = sum(len(p[0]) for p in parts)
        out = {MIDPOINTS: np.empty((n_cells, 3))}
        out.update({name: np.empty((n_cells, dofs.shape[1])) for name in arrays})
        for cells, mids, values in parts:
            out[MIDPOINTS][cells] = mids
            for name, v in values.items():
                out[name][cells] = v
        if header is not None:
            out[HEADER] = np.frombuffer(header, dtype=np.uint8)
        buf = io.BytesIO()
        np.savez(buf, **out)
        atomic.write_bytes(path, buf.getvalue())
    problem.comm.barrier()


def read_header(path) -> bytes:
    """The header bytes of a file written by :func:`save` (any rank; reads only that array)."""
    with np.load(path) as data:
        return data[HEADER].tobytes()


def _read_cells(path, problem) -> dict:
    """{name: full dof array} of this rank from a file of the per-cell layout (ValueError if
    it holds another mesh or discretisation)."""
    original, dofs, midpoints = _cells(problem, ghosts=True)
    n_global = problem.V.mesh.topology.index_map(problem.V.mesh.topology.dim).size_global
    with np.load(path) as data:
        mids = data[MIDPOINTS]
        if len(mids) != n_global:
            raise ValueError(f"{path} holds a mesh of {len(mids)} cells; this run's has {n_global}")
        scale = max(np.abs(mids).max(), np.finfo(float).tiny)
        if not np.allclose(mids[original], midpoints, rtol=0, atol=1e-9 * scale):
            raise ValueError(f"{path} holds another mesh (cell midpoints differ)")
        out = {}
        for name in data.files:
            if name in (MIDPOINTS, HEADER):
                continue
            values = data[name]
            if values.shape[1] != dofs.shape[1]:
                raise ValueError(f"{path} holds {values.shape[1]} dofs per cell; this run's "
                                 f"discretisation has {dofs.shape[1]}")
            full = np.zeros_like(problem.q.x.array)
            full[dofs] = _reference(problem, values[original], dofs, inverse=True)
            out[name] = full
    return out


def _read_ranks(path, problem) -> dict:
    """{name: full dof array, owned entries set} of this rank from a file of the per-rank
    layout of earlier versions (ValueError unless written on this partition)."""
    n = owned_size(problem)
    suffix = f"_rank{problem.comm.rank}"
    with np.load(path) as data:
        own = {k[: -len(suffix)]: data[k] for k in data.files if k.endswith(suffix)}
    if not own or any(len(a) != n for a in own.values()):
        raise ValueError(f"{path} does not match this run's mesh partition (a file of an earlier version: "
                         "same ranks and mesh needed)")
    return {name: np.concatenate([a, np.zeros(len(problem.q.x.array) - n)]) for name, a in own.items()}


def load(path, problem) -> dict:
    """{name: full dof array, ghosts updated} of this rank from ``path`` (every rank reads
    the file; problem.q is left as it was). UserError on every rank if the file does not hold
    this run's mesh and discretisation (any rank's failure)."""

    def read():
        with np.load(path) as data:
            cells = MIDPOINTS in data.files
        return _read_cells(path, problem) if cells else _read_ranks(path, problem)

    return {name: _with_ghosts(problem, a) for name, a in agree(problem.comm, read).items()}


def check_file(path) -> None:
    """Read every array of the state file ``path`` (checking each one's CRC); ValueError
    naming the file if any part of it cannot be read."""
    try:
        with np.load(path) as data:
            for name in data.files:
                data[name]
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path} cannot be read ({type(exc).__name__}: {exc})") from None


def state_file(out_dir, row: int) -> Path:
    """The state file of row ``row`` of the run in ``out_dir`` (states/<row, 5 digits>.npz)."""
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
