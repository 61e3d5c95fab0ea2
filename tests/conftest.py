import subprocess
import sys

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import pytest

from leafshell.mpi_launch import mpi_env, mpiexec_command


def run_mpi(n, *args, timeout=900):
    """Run ``python args...`` under mpiexec -n n; returns stdout (raises on failure)."""
    cmd = mpiexec_command(n) + [sys.executable, *args]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=mpi_env())
    if res.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stdout}\n{res.stderr}")
    return res.stdout


@pytest.fixture
def mpirun():
    return run_mpi
