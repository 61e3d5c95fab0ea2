import os
import subprocess
import sys
from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import pytest

from leafshell.runtime.mpi_launch import mpi_env, mpiexec_command


ROOT = Path(__file__).resolve().parents[1]


def run_mpi(n, *args, timeout=900):
    """Run ``python args...`` under mpiexec -n n (this checkout's leafshell first on the path,
    also for a script elsewhere); returns stdout (raises on failure)."""
    cmd = mpiexec_command(n) + [sys.executable, *args]
    env = mpi_env()
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if res.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({res.returncode}):\n{res.stdout}\n{res.stderr}")
    return res.stdout


@pytest.fixture
def mpirun():
    return run_mpi
