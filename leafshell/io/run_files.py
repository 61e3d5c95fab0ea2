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

path.h5's layout: leafshell.io.path_file.
  states/<row>.npz           the full state of row <row> (leafshell.io.states), from which the
                             field output is rebuilt on a restart.
"""

from __future__ import annotations

import io
import json
import re
import warnings
from pathlib import Path

import h5py

from . import atomic, states
from .path_file import (PATH_FILE, STEP_FIELDS, check_path, copy_rows, json_safe, read_path, reason,  # noqa: F401
                        rewrite, write_row)
from .toml_write import dumps as toml_dumps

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

def write_summary(out_dir, summary: dict) -> None:
    """Replace OUT/summary.json atomically (indent 1; numpy values converted, NaN/inf as null).

    Args:
        out_dir: the run folder.
        summary: JSON-like dict.
    """
    text = json.dumps(json_safe(summary), indent=1, allow_nan=False)
    atomic.write_text(Path(out_dir) / SUMMARY_FILE, text + "\n")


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
            write_summary(self.out_dir, summary)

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
            write_row(f, record, sample, rows[0])

        rewrite(path, write, keep=True)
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
            rewrite(self.path_file, lambda dst: copy_rows(src, dst, n_rows), keep=False)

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


