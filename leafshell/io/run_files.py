"""The files of a run directory, written by rank 0, each replaced atomically.

Files in ``out_dir``:
  config.toml      the run's configuration (:meth:`RunFiles.write_config`);
  path.h5          one row per accepted state (:meth:`RunFiles.append_state`, read with
                   :func:`read_path`);
  summary.json     the run's summary (:meth:`RunFiles.write_summary`);
  displacement.bp  the displacement at each accepted state, ADIOS2/VTX (ParaView: open the
                   folder, then "Warp By Vector"); ``displacement.xdmf`` instead when dolfinx
                   has no ADIOS2;
  manifest.json    the names of the files a run writes (:meth:`RunFiles.write_config` writes it
                   first): ``--overwrite`` removes only those (:func:`foreign_files`, :meth:`RunFiles.clear`).

Layout of path.h5 (row r = r-th call of ``append_state``):
  /steps/<field>             1-D, one entry per row: parameter, step, kind, newton_its,
                             negative, zero, energy, max_deflection, stable, seconds, mode, note
                             (floats float64, ints int64, stable bool, strings UTF-8);
  /measures/<name>           float64 per row (NaN where a row has no such measure);
  /energies/<kind>/<region>  float64 per row (NaN where missing);
  /grid/x, /grid/y           the sample grid (written with the first surface);
  /surfaces/<r>              X (nx, ny, 3) float64 of row r, attrs parameter, step, row;
  file attrs                 n_rows, and W, L, R with the first surface.
A killed run leaves either the previous or the new file, never a partial one: the file is
read into memory, appended to there, written to a temporary file in the same directory,
flushed and renamed over it (leafshell.io.atomic; so is every file here). HDF5 itself never
writes to the disk, so a full disk is one OSError of the temporary file's write.
  states/<row>.npz           the full state of row <row> (leafshell.io.states), from which the
                             field output is rebuilt on a restart.
"""

from __future__ import annotations

import io
import json
import math
import re
import warnings
from pathlib import Path

import h5py
import numpy as np

from leafshell.errors import UserError

from . import atomic, states
from .toml_write import dumps as toml_dumps

PATH_FILE = "path.h5"
CONFIG_FILE = "config.toml"
SUMMARY_FILE = "summary.json"
VTX_FILE = "displacement.bp"
XDMF_FILE = "displacement.xdmf"
ERROR_FILE = "error.json"
MANIFEST_FILE = "manifest.json"
PICTURES = ("shape_final.png", "curves.png", "edge_profiles.png")
# the files that make a folder hold a run, and every file a run writes (removed by --overwrite)
RUN_MARKERS = (CONFIG_FILE, PATH_FILE, SUMMARY_FILE, "checkpoint.npz", "checkpoint.prev.npz", "checkpoint.json",
               MANIFEST_FILE)
RUN_FILES = (*RUN_MARKERS, VTX_FILE, XDMF_FILE, "displacement.h5", states.STATES_DIR, ERROR_FILE, *PICTURES)
# the files inside a run's folders: its states, and what ADIOS2 writes into a .bp folder
FOLDER_FILES = {states.STATES_DIR: re.compile(r"\d{5,}\.npz|\.\d{5,}\.npz\..+\.tmp"),
                VTX_FILE: re.compile(r"(data|md|mmd)\.\d+|md\.idx|profiling\.json")}

# field -> (kind, value for a record without it)
STEP_FIELDS = {
    "parameter": ("f", math.nan), "step": ("i", -1), "kind": ("s", ""), "newton_its": ("i", -1),
    "negative": ("i", -1), "zero": ("i", -1), "energy": ("f", math.nan),
    "max_deflection": ("f", math.nan), "stable": ("b", False), "seconds": ("f", math.nan),
    "mode": ("s", ""), "note": ("s", ""),
}
_STR = h5py.string_dtype("utf-8")
_DTYPES = {"f": np.float64, "i": np.int64, "b": np.bool_, "s": _STR}


def _json_safe(v):
    """JSON-ready copy: numpy values as Python ones, non-finite floats as None."""
    if isinstance(v, dict):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, np.ndarray):
        return _json_safe(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, Path):
        return str(v)
    return v


def _extend(group, name, kind, value, n_old):
    """Append ``value`` as entry n_old of the 1-D dataset ``group/name`` (created, padded, if new)."""
    if name not in group:
        fill = {"f": math.nan, "i": -1, "b": False, "s": ""}[kind]
        ds = group.create_dataset(name, shape=(n_old,), maxshape=(None,), dtype=_DTYPES[kind],
                                  chunks=(256,))
        if n_old:
            ds[:] = np.full(n_old, fill, dtype=object if kind == "s" else _DTYPES[kind])
    ds = group[name]
    ds.resize((n_old + 1,))
    ds[n_old] = value


def _as_float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _write_row(f, record: dict, sample, row: int):
    """Add row ``row`` (= number of rows so far) to the open file ``f``."""
    steps = f.require_group("steps")
    for name, (kind, default) in STEP_FIELDS.items():
        v = record.get(name, default)
        v = default if v is None else v
        v = {"f": float, "i": int, "b": bool, "s": str}[kind](v)
        _extend(steps, name, kind, v, row)
    measures = f.require_group("measures")
    values = {k: _as_float(v) for k, v in (record.get("measures") or {}).items()
              if isinstance(v, (int, float, np.number)) and not isinstance(v, bool)}
    for name in set(measures) | set(values):
        _extend(measures, name, "f", values.get(name, math.nan), row)
    energies = f.require_group("energies")
    given = {(k, r): _as_float(v) for k, regions in (record.get("energies") or {}).items()
             if isinstance(regions, dict) for r, v in regions.items()}
    known = {(k, r) for k in energies for r in energies[k]}
    for k, r in known | set(given):
        _extend(energies.require_group(k), r, "f", given.get((k, r), math.nan), row)
    if sample is not None:
        _write_surface(f, sample, row, record)
    f.attrs["n_rows"] = row + 1


def _write_surface(f, sample, row, record):
    x = np.asarray(sample.x, dtype=float)
    y = np.asarray(sample.y, dtype=float)
    X = np.asarray(sample.X, dtype=float)
    if X.shape != (x.size, y.size, 3):
        raise ValueError(f"sample X has shape {X.shape}, expected {(x.size, y.size, 3)}")
    if "grid" not in f:
        g = f.create_group("grid")
        g["x"], g["y"] = x, y
        for a in ("W", "L", "R"):
            f.attrs[a] = float(getattr(sample, a))
    elif not (f["grid/x"].shape == x.shape and f["grid/y"].shape == y.shape
              and np.allclose(f["grid/x"][()], x) and np.allclose(f["grid/y"][()], y)):
        raise ValueError("all surfaces of a run must be sampled on the same grid")
    ds = f.require_group("surfaces").create_dataset(str(row), data=X, compression="gzip",
                                                    compression_opts=4)
    ds.attrs["parameter"] = _as_float(record.get("parameter"))
    ds.attrs["step"] = int(record["step"]) if record.get("step") is not None else -1
    ds.attrs["row"] = row


def _copy_rows(src, dst, n_rows: int):
    """Copy the first ``n_rows`` rows of the open path file ``src`` into the empty ``dst``."""
    for k, v in src.attrs.items():
        dst.attrs[k] = v
    if "grid" in src:
        src.copy("grid", dst)
    for top in ("steps", "measures", "energies"):
        if top not in src:
            continue

        def cut(name, obj, top=top):
            if isinstance(obj, h5py.Dataset):
                d = dst.require_group(top).create_dataset(name, data=obj[:n_rows], dtype=obj.dtype,
                                                          maxshape=(None,), chunks=(256,))
                d.attrs.update(obj.attrs)
        dst.require_group(top)
        src[top].visititems(cut)
    if "surfaces" in src:
        dst.require_group("surfaces")
        for name in src["surfaces"]:
            if int(name) < n_rows:
                src.copy(f"surfaces/{name}", dst["surfaces"], name=name)
    dst.attrs["n_rows"] = n_rows


def _reason(exc) -> str:
    """An exception's message on one line (HDF5's span several)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _temporary_of(name: str, owned) -> bool:
    """True for the temporary file of an atomic replace of one of ``owned`` (``.NAME.*tmp``)."""
    return name.startswith(".") and name.endswith(".tmp") and any(name.startswith(f".{n}.") for n in owned)


def manifest_names(out_dir) -> tuple | None:
    """The file names in ``out_dir``'s manifest.json (None without one; RUN_FILES for one that
    cannot be read: it was written by a run all the same)."""
    path = Path(out_dir) / MANIFEST_FILE
    if not path.exists():
        return None
    try:
        return tuple(json.loads(path.read_text())["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return RUN_FILES


def foreign_files(out_dir, owned=None) -> list[str]:
    """The files in ``out_dir`` that :meth:`RunFiles.clear` would take for the run's but no
    run wrote: every file with the name of a run's file or inside a run's folder when
    ``owned`` (the names a run wrote; default: its manifest's) is None, else those a run does
    not write (e.g. states/notes.txt, displacement.bp/mine.txt). Paths relative to out_dir,
    sorted; other files (e.g. notes.txt) are no run's and stay."""
    out = Path(out_dir)
    owned = manifest_names(out) if owned is None else tuple(owned)
    foreign = []
    for name in sorted(RUN_FILES):
        p = out / name
        if not (p.exists() or p.is_symlink()):
            continue
        if p.is_dir() and not p.is_symlink():
            pattern = FOLDER_FILES.get(name) if owned is not None and name in owned else None
            foreign += [str(f.relative_to(out)) for f in sorted(p.rglob("*"))
                        if not f.is_dir() and not (pattern and f.parent == p and pattern.fullmatch(f.name))]
        elif owned is None or name not in owned or name in FOLDER_FILES:
            foreign.append(name)
    return foreign


def check_path(out_dir) -> int:
    """The rows of ``out_dir``/path.h5, after reading its row datasets; ValueError naming the
    file if it cannot be read or its datasets do not hold n_rows rows."""
    path = Path(out_dir) / PATH_FILE
    try:
        with h5py.File(path, "r") as f:
            n = int(f.attrs.get("n_rows", 0))
            for name, ds in f.get("steps", {}).items():
                if len(ds[()]) < n:
                    raise ValueError(f"steps/{name} has {len(ds)} of its {n} rows")
    except (OSError, ValueError, KeyError, RuntimeError) as exc:
        raise ValueError(f"{path} cannot be read ({_reason(exc)})") from None
    return n


def _rewrite(path: Path, write, *, keep: bool):
    """Replace the HDF5 file ``path`` (atomically) by what ``write(f)`` makes of it in memory:
    ``f`` holds the file's content if ``keep`` (and it exists), else nothing. HDF5 only
    writes to memory, so a failing disk is one OSError of the plain file write, with nothing
    left for HDF5's destructors to report."""
    buf = io.BytesIO(path.read_bytes() if keep and path.exists() else b"")
    with h5py.File(buf, "r+" if buf.getbuffer().nbytes else "w") as f:
        write(f)
    atomic.write_bytes(path, buf.getvalue())


class RunFiles:
    """Writer of a run directory (see the module docstring for the files and their layout).

    ``comm`` defaults to MPI.COMM_WORLD. The constructor is collective (rank 0 creates
    ``out_dir``). ``write_config``, ``append_state``, ``truncate`` and ``write_summary`` write
    on rank 0 only and use rank 0's arguments (other ranks may pass anything and return at
    once); ``open_vtx``, ``write_vtx`` and ``close`` are collective.
    An existing path.h5 is appended to; call ``cut_back(n)`` when restarting from a
    checkpoint taken after n rows, or ``clear()`` to replace a run.

    Args:
        out_dir: the run's folder (str or Path; made, parents included, if missing).
        comm: the MPI communicator of the run (default MPI.COMM_WORLD).
    """

    def __init__(self, out_dir, comm=None):
        if comm is None:
            from mpi4py import MPI

            comm = MPI.COMM_WORLD
        self.comm = comm
        self.out_dir = Path(out_dir)
        self.rank0 = comm.rank == 0
        if self.rank0:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        comm.barrier()
        self._vtx = None
        self._xdmf = None
        self._p1 = None
        self.vtx_note = ""

    @property
    def path_file(self) -> Path:
        """The run's path.h5."""
        return self.out_dir / PATH_FILE

    # ---- rank-0 files ------------------------------------------------------------------
    def write_config(self, config: dict):
        """Write config.toml, after manifest.json (the names of the files a run writes). Rank 0.

        Args:
            config: nested dict of str/int/float/bool/lists (None values are left out).
        """
        if self.rank0:
            import leafshell

            manifest = {"written_by": f"leafshell {leafshell.__version__}", "files": list(RUN_FILES)}
            atomic.write_text(self.out_dir / MANIFEST_FILE, json.dumps(manifest, indent=1) + "\n")
            atomic.write_text(self.out_dir / CONFIG_FILE, toml_dumps(config))

    def write_summary(self, summary: dict):
        """Write summary.json (indent 1). Rank 0.

        Args:
            summary: JSON-like dict; numpy values are converted, NaN/inf written as null.
        """
        if self.rank0:
            text = json.dumps(_json_safe(summary), indent=1, allow_nan=False)
            atomic.write_text(self.out_dir / SUMMARY_FILE, text + "\n")

    def n_rows(self) -> int:
        """The number of rows in path.h5.

        Returns:
            The file's n_rows on rank 0 (0 without the file); 0 on the other ranks.
        """
        if not (self.rank0 and self.path_file.exists()):
            return 0
        with h5py.File(self.path_file, "r") as f:
            return int(f.attrs.get("n_rows", 0))

    def append_state(self, record: dict, sample=None) -> int:
        """Append one row for ``record`` (and the surface ``sample``, if given) to path.h5. Rank 0.

        Args:
            record: a state record (keys of STEP_FIELDS, "measures": {name: number},
                "energies": {kind: {region: number}}); missing fields are stored as
                NaN / -1 / "" / False, non-numeric measures are skipped.
            sample: None, or a surface with x (nx,), y (ny,), X (nx, ny, 3) (NaN outside
                the domain) and W, L, R; every sample of a run must use the same grid.

        Returns:
            The new row's index on rank 0; -1 on the other ranks.

        Raises:
            ValueError: ``sample`` has another grid than the run's first, or X the wrong shape.
        """
        if not self.rank0:
            return -1
        path = self.path_file
        rows = []

        def write(f):
            rows.append(int(f.attrs.get("n_rows", 0)))
            _write_row(f, record, sample, rows[0])

        _rewrite(path, write, keep=True)
        return rows[0]

    def truncate(self, n_rows: int):
        """Keep only the first rows of path.h5 (and their surfaces). Rank 0.

        Args:
            n_rows: how many rows to keep (no-op if the file has no more).
        """
        if not self.rank0 or not self.path_file.exists():
            return
        if n_rows >= self.n_rows():
            return

        with h5py.File(io.BytesIO(self.path_file.read_bytes()), "r") as src:
            _rewrite(self.path_file, lambda dst: _copy_rows(src, dst, n_rows), keep=False)

    def clear(self):
        """Remove the files a run wrote (RUN_FILES and their temporary files, the states and
        ADIOS2's files in its folders, the folders if then empty); any other file stays
        (:func:`foreign_files` lists those that have a run file's name). Rank 0."""
        if not self.rank0:
            return
        names = set(self.out_dir.iterdir()) if self.out_dir.is_dir() else set()
        for p in sorted(names):
            if _temporary_of(p.name, RUN_FILES):
                p.unlink(missing_ok=True)
        for name in RUN_FILES:
            p = self.out_dir / name
            if p.is_dir() and not p.is_symlink():
                pattern = FOLDER_FILES.get(name)
                for f in p.iterdir():
                    if pattern is not None and pattern.fullmatch(f.name) and not f.is_dir():
                        f.unlink()
                try:
                    p.rmdir()
                except OSError:  # it holds other files: they stay
                    pass
            elif name not in FOLDER_FILES or p.is_symlink():
                p.unlink(missing_ok=True)

    def cut_back(self, n_rows: int):
        """Before a restart from a checkpoint: path.h5 and states/ cut back to its records, and
        the summary and error.json (of the run being continued) removed. Rank 0.

        Args:
            n_rows: the number of records the checkpoint holds.
        """
        if not self.rank0:
            return
        (self.out_dir / SUMMARY_FILE).unlink(missing_ok=True)
        (self.out_dir / ERROR_FILE).unlink(missing_ok=True)
        self.truncate(n_rows)
        states.cut_rows(self.out_dir, n_rows)

    # ---- collective field output --------------------------------------------------------
    def open_vtx(self, functions, name: str = VTX_FILE):
        """Open the field output (collective).

        Without ADIOS2 in dolfinx, writes ``displacement.xdmf`` instead with the functions
        interpolated to the mesh's geometry degree (``vtx_note`` says so, and rank 0 warns).

        Args:
            functions: one dolfinx Function or a list (e.g. the P2 3-vector displacement on
                the 2-D parameter mesh, named by ``Function.name``), sharing mesh and element;
                their values are read at each ``write_vtx``.
            name: the ADIOS2 folder's name in ``out_dir``.

        Raises:
            RuntimeError: the field output is already open.
        """
        from leafshell.runtime import compat
        from leafshell.runtime.jit_cache import ensure_home

        ensure_home()  # ADIOS2 crashes without HOME
        if self._vtx is not None or self._xdmf is not None:
            raise RuntimeError("field output already open")
        self._functions = [functions] if not isinstance(functions, (list, tuple)) else list(functions)
        comm = self._functions[0].function_space.mesh.comm
        if compat.has_adios2():
            self._vtx = compat.vtx_writer(comm, self.out_dir / name, self._functions)
            self.vtx_note = ""
            return
        import dolfinx

        mesh = self._functions[0].function_space.mesh
        self._xdmf = dolfinx.io.XDMFFile(comm, str(self.out_dir / XDMF_FILE), "w")
        self._xdmf.write_mesh(mesh)
        degree = compat.geometry_degree(mesh)
        self._p1 = []
        for u in self._functions:
            V1 = dolfinx.fem.functionspace(mesh, ("Lagrange", degree, tuple(u.ufl_shape)))
            self._p1.append(dolfinx.fem.Function(V1, name=u.name))
        self.vtx_note = (f"dolfinx has no ADIOS2: fields written to {XDMF_FILE}, "
                         f"interpolated to P{degree}")
        if self.rank0:
            warnings.warn(self.vtx_note, RuntimeWarning, stacklevel=2)

    def write_vtx(self, parameter: float, functions=None):
        """Write the functions' current values as one time step (collective).

        Args:
            parameter: the step's time value (eps0); ParaView orders the steps by it, so the
                caller must give distinct values.
            functions: opens the output with them (open_vtx) if it is not open yet.

        Raises:
            RuntimeError: the output is not open and ``functions`` is None.
        """
        if self._vtx is None and self._xdmf is None:
            if functions is None:
                raise RuntimeError("call open_vtx(functions) first")
            self.open_vtx(functions)
        if self._vtx is not None:
            self._vtx.write(float(parameter))
        else:
            for u, u1 in zip(self._functions, self._p1):
                u1.interpolate(u)
                self._xdmf.write_function(u1, float(parameter))

    def close(self):
        """Close the field output (collective); the rank-0 files need no closing."""
        if self._vtx is not None:
            self._vtx.close()
            self._vtx = None
        if self._xdmf is not None:
            self._xdmf.close()
            self._xdmf = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_path(out_dir) -> dict:
    """Contents of a run's path.h5 (serial: reads on the calling rank).

    Args:
        out_dir: the run's folder, or the .h5 file itself.

    Returns:
        {"n_rows": int, <step field>: array (n_rows,) (strings as str objects, stable as
        bool), "measures": {name: float array}, "energies": {kind: {region: float array}},
        "x", "y": grid arrays or None, "W", "L", "R": floats or None,
        "surfaces": list of {"row", "step", "parameter", "X" (nx, ny, 3)} in row order}.

    Raises:
        UserError: the file cannot be read (named in the message).
    """
    path = Path(out_dir)
    if path.is_dir():
        path = path / PATH_FILE
    try:
        return _read_path(path)
    except (OSError, ValueError, KeyError, RuntimeError) as exc:
        raise UserError(f"{path} cannot be read ({_reason(exc)})") from None


def _read_path(path: Path) -> dict:
    out: dict = {"measures": {}, "energies": {}, "surfaces": [], "x": None, "y": None}
    with h5py.File(path, "r") as f:
        out["n_rows"] = int(f.attrs.get("n_rows", 0))
        for a in ("W", "L", "R"):
            out[a] = float(f.attrs[a]) if a in f.attrs else None
        steps = f.get("steps", {})
        for name in STEP_FIELDS:
            if name in steps:
                ds = steps[name]
                out[name] = ds.asstr()[()].astype(object) if ds.dtype.kind == "O" else ds[()]
            else:
                kind, default = STEP_FIELDS[name]
                out[name] = np.full(out["n_rows"], default,
                                    dtype=object if kind == "s" else _DTYPES[kind])
        for name, ds in f.get("measures", {}).items():
            out["measures"][name] = ds[()]
        for kind, g in f.get("energies", {}).items():
            out["energies"][kind] = {r: ds[()] for r, ds in g.items()}
        if "grid" in f:
            out["x"], out["y"] = f["grid/x"][()], f["grid/y"][()]
        for name in sorted(f.get("surfaces", {}), key=int):
            ds = f["surfaces"][name]
            out["surfaces"].append({"row": int(ds.attrs["row"]), "step": int(ds.attrs["step"]),
                                    "parameter": float(ds.attrs["parameter"]), "X": ds[()]})
    return out
