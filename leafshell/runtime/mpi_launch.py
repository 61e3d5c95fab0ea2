"""How to start ``mpiexec`` for this Python (the venv's MPICH, or the system's MPI)."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path


def mpiexec_command(n: int) -> list[str]:
    """[mpiexec, -n, N] using the mpiexec next to this Python if there is one."""
    local = Path(sys.executable).parent / "mpiexec"
    exe = str(local) if local.exists() else shutil.which("mpiexec") or shutil.which("mpirun")
    if exe is None:
        raise RuntimeError("no mpiexec found (install MPI, or the mpich wheel in the venv)")
    return [exe, "-n", str(n)]


def mpi_env() -> dict:
    """Environment for child MPI runs (Open MPI refuses root without these)."""
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env
