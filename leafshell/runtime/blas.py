"""Which BLAS/LAPACK this process runs on: MUMPS's factorisations spend most of their time in
its dense kernels, so an unoptimised (reference) BLAS makes every solve several times slower."""

from __future__ import annotations

import os
import re

# The file names of BLAS/LAPACK libraries (libblas, libopenblas..., numpy's libscipy_openblas,
# liblapack, BLIS, MKL, FlexiBLAS, ATLAS); not ScaLAPACK (its distributed layer, which calls the
# BLAS it names) nor CombBLAS (graph algorithms).
_NAME = re.compile(r"^lib(scipy_)?(open|c|ref)?blas|^liblapack|^libblis|^libmkl_|^libflexiblas|^lib[st]?atlas",
                   re.IGNORECASE)
_KINDS = ("mkl", "flexiblas", "openblas", "blis", "atlas")  # first match wins
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS")


def kind(path: str) -> str:
    """The implementation a BLAS/LAPACK file is, from its resolved path: openblas, blis, mkl,
    flexiblas, atlas, or 'reference' (the Netlib libblas/liblapack, e.g. Debian's
    /usr/lib/<arch>/blas/libblas.so.3 that the alternatives point to by default)."""
    low = path.lower()
    for name in _KINDS:
        if name in low:
            return name
    return "reference"


def blas_libraries() -> dict:
    """The BLAS/LAPACK libraries mapped into this process, found in /proc/self/maps (Linux
    only): call it after importing petsc4py (PETSc loads MUMPS and its BLAS). Returns
    {"libraries": [{"path": resolved file, "kind": kind(path)}, ...] in load order (empty when
    /proc/self/maps cannot be read: the caller must check), "kinds": the distinct kinds,
    "threads": the thread variables set (OPENBLAS_NUM_THREADS, OMP_NUM_THREADS...),
    "threadpoolctl": threadpoolctl's [{"api", "version", "threads", "path"}] or None when it
    is not installed}."""
    libs, seen = [], set()
    try:
        with open("/proc/self/maps") as f:
            lines = f.read().splitlines()
    except OSError:
        lines = []
    for line in lines:
        fields = line.split(maxsplit=5)
        if len(fields) < 6 or not fields[5].startswith("/"):
            continue
        name = os.path.basename(fields[5])
        if ".so" not in name or not _NAME.search(name):
            continue
        path = os.path.realpath(fields[5].removesuffix(" (deleted)"))
        if path not in seen:
            seen.add(path)
            libs.append({"path": path, "kind": kind(path)})
    pools = None
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        pass
    else:
        pools = [{"api": p.get("internal_api"), "version": p.get("version"), "threads": p.get("num_threads"),
                  "path": p.get("filepath")} for p in threadpool_info()]
    kinds = list(dict.fromkeys(lib["kind"] for lib in libs))
    threads = {k: os.environ[k] for k in _THREAD_VARS if k in os.environ}
    return {"libraries": libs, "kinds": kinds, "threads": threads, "threadpoolctl": pools}


def blas_line(info: dict | None = None) -> str:
    """One line for `leafshell info`: the kinds, then the files, then the thread variables."""
    info = info or blas_libraries()
    if not info["libraries"]:
        return "unknown (no /proc/self/maps)"
    text = "/".join(info["kinds"]) + ": " + ", ".join(lib["path"] for lib in info["libraries"])
    if info["threads"]:
        text += "; " + " ".join(f"{k}={v}" for k, v in info["threads"].items())
    return text
