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


def test_blas_detection_names_a_library_mapped_into_this_process():
    import os

    import pytest
    from petsc4py import PETSc  # noqa: F401  (loads MUMPS and its BLAS/LAPACK)

    from leafshell.runtime.blas import blas_libraries, blas_line, kind

    if not os.path.exists("/proc/self/maps"):
        pytest.skip("no /proc/self/maps")
    info = blas_libraries()
    assert info["libraries"], info
    mapped = {os.path.realpath(line.split(maxsplit=5)[5].strip())
              for line in open("/proc/self/maps") if len(line.split(maxsplit=5)) == 6}
    for lib in info["libraries"]:
        assert os.path.isfile(lib["path"]), lib
        assert lib["path"] in mapped, lib
        assert not any(other in os.path.basename(lib["path"]).lower() for other in ("scalapack", "combblas"))
    assert info["kinds"] == list(dict.fromkeys(lib["kind"] for lib in info["libraries"]))
    assert blas_line(info).startswith("/".join(info["kinds"]) + ": ")
    # Debian's alternatives: the reference BLAS against OpenBLAS's and BLIS's
    assert kind("/usr/lib/x86_64-linux-gnu/blas/libblas.so.3") == "reference"
    assert kind("/usr/lib/x86_64-linux-gnu/lapack/liblapack.so.3") == "reference"
    assert kind("/usr/lib/x86_64-linux-gnu/openblas-serial/liblapack.so.3") == "openblas"
    assert kind("/usr/lib/x86_64-linux-gnu/blis-serial/libblas.so.3") == "blis"


def test_info_names_the_blas():
    out = subprocess.run([sys.executable, "-m", "leafshell", "info"], capture_output=True, text=True, check=True).stdout
    line = [line for line in out.splitlines() if line.split()[:1] == ["blas"]]
    assert line, out
    assert "unknown" in line[0] or "/" in line[0].split(":", 1)[-1], line
