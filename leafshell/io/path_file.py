"""path.h5: a run's table of states, one row per accepted state, and its sample surfaces.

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
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import h5py
import numpy as np

from leafshell.errors import UserError

from . import atomic

PATH_FILE = "path.h5"

STEP_FIELDS = {
    "parameter": ("f", math.nan), "step": ("i", -1), "kind": ("s", ""), "newton_its": ("i", -1),
    "negative": ("i", -1), "zero": ("i", -1), "energy": ("f", math.nan),
    "max_deflection": ("f", math.nan), "stable": ("b", False), "seconds": ("f", math.nan),
    "mode": ("s", ""), "note": ("s", ""),
}
_STR = h5py.string_dtype("utf-8")
_DTYPES = {"f": np.float64, "i": np.int64, "b": np.bool_, "s": _STR}


def json_safe(v):
    """JSON-ready copy: numpy values as Python ones, non-finite floats as None."""
    if isinstance(v, dict):
        return {str(k): json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_safe(v.tolist())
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


def write_row(f, record: dict, sample, row: int):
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


def copy_rows(src, dst, n_rows: int):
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


def reason(exc) -> str:
    """An exception's message on one line (HDF5's span several)."""
    return " ".join(str(exc).split()) or type(exc).__name__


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
        raise ValueError(f"{path} cannot be read ({reason(exc)})") from None
    return n


def rewrite(path: Path, write, *, keep: bool):
    """Replace the HDF5 file ``path`` (atomically) by what ``write(f)`` makes of it in memory:
    ``f`` holds the file's content if ``keep`` (and it exists), else nothing. HDF5 only
    writes to memory, so a failing disk is one OSError of the plain file write, with nothing
    left for HDF5's destructors to report."""
    buf = io.BytesIO(path.read_bytes() if keep and path.exists() else b"")
    with h5py.File(buf, "r+" if buf.getbuffer().nbytes else "w") as f:
        write(f)
    atomic.write_bytes(path, buf.getvalue())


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
        raise UserError(f"{path} cannot be read ({reason(exc)})") from None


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
