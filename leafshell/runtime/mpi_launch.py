"""How to start ``mpiexec`` for this Python (the venv's MPICH, or the system's MPI)."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path


def mpiexec_command(n: int) -> list[str]:
    """The start of a command line that runs ``n`` MPI processes.

    Args:
        n: the number of processes.

    Returns:
        [mpiexec, "-n", str(n)]: the mpiexec next to this Python if there is one, else the
        one on PATH (or mpirun).

    Raises:
        RuntimeError: no mpiexec found.
    """
    local = Path(sys.executable).parent / "mpiexec"
    exe = str(local) if local.exists() else shutil.which("mpiexec") or shutil.which("mpirun")
    if exe is None:
        raise RuntimeError("no mpiexec found (install MPI, or the mpich wheel in the venv)")
    return [exe, "-n", str(n)]


def mpi_env() -> dict:
    """The environment for child MPI runs.

    Returns:
        A copy of os.environ with Open MPI's run-as-root permissions set (Open MPI refuses
        root without them); values the caller already set are kept.
    """
    env = dict(os.environ)
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env
