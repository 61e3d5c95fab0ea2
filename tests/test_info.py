import subprocess
import sys
from pathlib import Path


def test_info_lists_the_stack():
    out = subprocess.run([sys.executable, "-m", "leafshell", "info"], capture_output=True, text=True, check=True).stdout
    for key in ("leafshell", "dolfinx", "petsc", "slepc", "gmsh", "mpi", "mumps"):
        assert any(line.split()[0] == key for line in out.splitlines()), (key, out)
    mumps = [line.split()[1] for line in out.splitlines() if line.startswith("mumps")][0]
    assert mumps == "yes"  # the solver stack depends on it


def test_setup_without_a_suitable_python_says_so(tmp_path):
    script = Path(__file__).parents[1] / "scripts" / "setup-venv"
    env = {"PATH": "/usr/bin:/bin", "PYENV_ROOT": str(tmp_path / "no-pyenv"), "HOME": str(tmp_path)}
    fake = tmp_path / "bin"
    fake.mkdir()
    for name in ("python3", "python3.12", "python3.13"):  # an old interpreter shadows any real one
        (fake / name).write_text("#!/bin/sh\nexit 1\n")
        (fake / name).chmod(0o755)
    env["PATH"] = f"{fake}:/usr/bin:/bin"
    res = subprocess.run(["bash", str(script), str(tmp_path / "venv")], capture_output=True, text=True, env=env)
    assert res.returncode == 2
    assert "no Python >= 3.12 found" in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "venv").exists()
