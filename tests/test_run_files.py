"""Run directory output (TOML, path.h5, summary.json, VTX) and the plots made from it.

Only the test marked mpi is collective (it also runs under ``mpiexec -n 2``).
"""

import json
import math
import tempfile
import tomllib
from pathlib import Path
from types import SimpleNamespace

import leafshell  # noqa: F401  (orders the FEniCSx imports)
import numpy as np
import pytest
from mpi4py import MPI

from leafshell.io import RunFiles, dumps, read_path
from leafshell.io import path_file
from leafshell.io import run_files as rf

SERIAL = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="serial test")


def c_curl(eps0, W=1.0, L=3.0, nx=31, ny=17, ellipse=False):
    """Synthetic C-curled sheet: cross-sections bent into arcs of curvature 4*eps0/W."""
    x = np.linspace(-L / 2, L / 2, nx)
    y = np.linspace(-W / 2, W / 2, ny)
    k = 40.0 * eps0 / W
    xx, yy = np.meshgrid(x, y, indexing="ij")
    if k > 0:
        Y, Z = np.sin(k * yy) / k, (1 - np.cos(k * yy)) / k
    else:
        Y, Z = yy, 0 * yy
    Z = Z + 0.02 * eps0 * np.sin(2 * np.pi * xx / L * 3) * (yy / W) ** 2
    X = np.stack([xx, Y, Z], axis=-1)
    if ellipse:
        X[(xx / (L / 2)) ** 2 + (yy / (W / 2)) ** 2 > 1.0 + 1e-12] = np.nan
    return SimpleNamespace(x=x, y=y, X=X, W=W, L=L, R=0.05)


def record(i, eps0, stable=True, **extra):
    r = {"step": i, "kind": "start" if i == 0 else "step", "parameter": eps0, "newton_its": 3 + i,
         "negative": 0 if stable else 1, "zero": 0, "energy": 1e-3 * i, "max_deflection": 0.1 * i,
         "stable": stable, "seconds": 0.5 * i, "note": f"row {i} é",
         "measures": {"w_max_over_W": 0.05 * i, "w_max_overall": 0.06 * i, "kappa_x": 0.01 * i,
                      "fold_angle": 0.0, "n_waves": 0.0, "wavelength": math.nan,
                      "wave_amplitude": 0.0, "curvature_sign_changes": i % 3},
         "energies": {"stretching": {"lamina": 1.0 * i, "midvein": 2.0 * i, "total": 3.0 * i},
                      "bending": {"lamina": 0.1 * i, "midvein": 0.2 * i, "total": 0.3 * i},
                      "external": {"total": 0.0}},
         "mode": "flat" if i == 0 else "C-curl"}
    r.update(extra)
    return r


def write_run(out, n=5, unstable=(3,)):
    files = RunFiles(out, MPI.COMM_SELF)
    recs = []
    for i in range(n):
        eps0 = 0.002 * i
        recs.append(record(i, eps0, stable=i not in unstable))
        files.append_state(recs[-1], c_curl(eps0) if i % 2 == 0 or i == n - 1 else None)
    return files, recs


@SERIAL
def test_toml_round_trip():
    config = {"name": "rectangle \"leaf\"\n", "model": "naghdi", "n": 3, "flag": False,
              "h": 1e-3, "big": 1e300, "inf": math.inf, "list": [0.0, 0.001, 2, -3.5],
              "nested": [[1, 2], [3.0]], "skipped": None,
              "mesh": {"W": 1.0, "L": 3.0, "sizes": {"lamina": 0.05, "mid vein": 0.01}},
              "empty": {}, "solver": {"newton": {"rtol": 1e-10, "max_it": 30}}}
    back = tomllib.loads(dumps(config))
    expected = {k: v for k, v in config.items() if v is not None}
    assert back == expected
    assert tomllib.loads(dumps({"a": np.float64(0.5), "b": np.arange(3), "c": Path("/x")})) == \
        {"a": 0.5, "b": [0, 1, 2], "c": "/x"}
    with pytest.raises(TypeError):
        dumps({"a": object()})
    with pytest.raises(TypeError):
        dumps({"a": [{"b": 1}]})


@SERIAL
def test_config_and_summary(tmp_path):
    files = RunFiles(tmp_path / "run", MPI.COMM_SELF)
    files.write_config({"leaf": {"W": 1.0, "shape": "ellipse"}, "eps0_max": 0.02})
    assert tomllib.loads((tmp_path / "run" / "config.toml").read_text()) == \
        {"leaf": {"W": 1.0, "shape": "ellipse"}, "eps0_max": 0.02}
    files.write_summary({"eps0_c": np.float64(0.0123), "n": np.int64(4),
                         "bad": math.nan, "modes": ["flat", "C-curl"], "arr": np.ones(2)})
    text = (tmp_path / "run" / "summary.json").read_text()
    assert text.startswith("{\n \"")
    assert json.loads(text) == {"eps0_c": 0.0123, "n": 4, "bad": None,
                                "modes": ["flat", "C-curl"], "arr": [1.0, 1.0]}
    # the manifest, written before config.toml, names every file a run writes
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == ["config.toml", "manifest.json", "summary.json"]
    assert json.loads((tmp_path / "run" / "manifest.json").read_text())["files"] == list(rf.RUN_FILES)


@SERIAL
def test_path_round_trip(tmp_path):
    files, recs = write_run(tmp_path)
    # a row with missing fields and a new measure appearing late
    files.append_state({"step": 9, "parameter": 0.5, "stable": True, "measures": {"new": 7.0}})
    d = read_path(tmp_path)
    n = len(recs) + 1
    assert d["n_rows"] == n == files.n_rows()
    for key in ("step", "newton_its", "negative", "zero"):
        assert d[key].dtype == np.int64
        assert d[key][:-1].tolist() == [r[key] for r in recs]
    for key in ("parameter", "energy", "max_deflection", "seconds"):
        assert d[key].dtype == np.float64
        assert d[key][:-1].tolist() == [r[key] for r in recs]
    assert d["stable"].dtype == np.bool_
    assert d["stable"].tolist() == [r["stable"] for r in recs] + [True]
    for key in ("kind", "mode", "note"):
        assert d[key].tolist() == [r[key] for r in recs] + [""]
    assert d["newton_its"][-1] == -1 and math.isnan(d["energy"][-1])
    for name in recs[0]["measures"]:
        np.testing.assert_array_equal(d["measures"][name][:-1], [r["measures"][name] for r in recs])
        assert math.isnan(d["measures"][name][-1])
    np.testing.assert_array_equal(d["measures"]["new"], [math.nan] * (n - 1) + [7.0])
    for kind, regions in recs[0]["energies"].items():
        for region in regions:
            np.testing.assert_array_equal(d["energies"][kind][region][:-1],
                                          [r["energies"][kind][region] for r in recs])
    assert [s["row"] for s in d["surfaces"]] == [0, 2, 4]
    for s in d["surfaces"]:
        ref = c_curl(recs[s["row"]]["parameter"])
        assert s["parameter"] == recs[s["row"]]["parameter"] and s["step"] == s["row"]
        np.testing.assert_array_equal(s["X"], ref.X)
    np.testing.assert_array_equal(d["x"], ref.x)
    np.testing.assert_array_equal(d["y"], ref.y)
    assert (d["W"], d["L"], d["R"]) == (1.0, 3.0, 0.05)
    with pytest.raises(ValueError, match="same grid"):
        files.append_state(record(7, 0.1), c_curl(0.1, nx=11))
    assert read_path(tmp_path / "path.h5")["n_rows"] == n
    files.truncate(3)
    d3 = read_path(tmp_path)
    assert d3["n_rows"] == 3 and d3["kind"].tolist() == ["start", "step", "step"]
    assert [s["row"] for s in d3["surfaces"]] == [0, 2]
    assert files.append_state(record(3, 0.006)) == 3
    assert read_path(tmp_path)["energies"]["bending"]["total"].tolist() == [0.3 * i for i in range(4)]


@SERIAL
def test_failing_append_leaves_previous_file(tmp_path, monkeypatch):
    files, recs = write_run(tmp_path, n=3)
    before = (tmp_path / "path.h5").read_bytes()

    def broken(f, sample, row, record):
        f["steps/parameter"][row] = 99.0  # half-written row in the temporary copy
        raise OSError("disk full")

    monkeypatch.setattr(path_file, "_write_surface", broken)
    with pytest.raises(OSError, match="disk full"):
        files.append_state(record(3, 0.006), c_curl(0.006))
    assert (tmp_path / "path.h5").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["path.h5"]
    assert read_path(tmp_path)["parameter"].tolist() == [r["parameter"] for r in recs]
    monkeypatch.undo()
    files.append_state(record(3, 0.006), c_curl(0.006))
    assert read_path(tmp_path)["n_rows"] == 4


@pytest.fixture
def shared_dir():
    """A directory common to all ranks of COMM_WORLD."""
    comm = MPI.COMM_WORLD
    path = comm.bcast(tempfile.mkdtemp(prefix="leafshell-vtx-") if comm.rank == 0 else None)
    yield Path(path)
    comm.barrier()
    if comm.rank == 0:
        import shutil

        shutil.rmtree(path, ignore_errors=True)


def _displacement(comm):
    import dolfinx

    from leafshell.runtime import compat

    mesh = dolfinx.mesh.create_unit_square(comm, 4, 4)
    u = dolfinx.fem.Function(compat.lagrange_vector_space(mesh, 2, 3), name="displacement")
    return u


def _fill(u, eps0):
    u.interpolate(lambda p: np.stack([0 * p[0], 0 * p[0], eps0 * (p[1] - 0.5) ** 2]))


@pytest.mark.mpi
def test_vtx_written(shared_dir):
    comm = MPI.COMM_WORLD
    u = _displacement(comm)
    files = RunFiles(shared_dir, comm)
    files.open_vtx(u)
    for eps0 in (0.0, 0.01, 0.02):
        _fill(u, eps0)
        files.write_vtx(eps0)
    files.close()
    files.append_state(record(0, 0.0))
    comm.barrier()
    bp = shared_dir / "displacement.bp"
    if files.vtx_note:
        bp = shared_dir / "displacement.xdmf"
    assert bp.exists()
    sizes = [p.stat().st_size for p in bp.rglob("*")] if bp.is_dir() else [bp.stat().st_size]
    assert sum(sizes) > 0
    if comm.rank == 0:
        assert read_path(shared_dir)["n_rows"] == 1


@SERIAL
def test_xdmf_fallback(tmp_path, monkeypatch):
    from leafshell.runtime import compat

    monkeypatch.setattr(compat, "has_adios2", lambda: False)
    u = _displacement(MPI.COMM_SELF)
    files = RunFiles(tmp_path, MPI.COMM_SELF)
    with pytest.warns(RuntimeWarning, match="ADIOS2"):
        files.open_vtx(u)
    _fill(u, 0.01)
    files.write_vtx(0.01)
    files.close()
    assert "xdmf" in files.vtx_note
    assert (tmp_path / "displacement.xdmf").stat().st_size > 0
    assert (tmp_path / "displacement.h5").stat().st_size > 0


def _need_render():
    from leafshell.plot import can_render

    ok, reason = can_render()
    if not ok:
        pytest.skip(f"pyvista cannot render here: {reason}")


@SERIAL
@pytest.mark.parametrize("ellipse", [False, True])
def test_render_c_curl(tmp_path, ellipse):
    _need_render()
    from leafshell.plot import render_surface

    s = c_curl(0.02, nx=61, ny=31, ellipse=ellipse)
    png = tmp_path / "c_curl.png"
    assert render_surface(s.x, s.y, s.X, png, title="synthetic C-curl, eps0 = 0.02")
    assert png.stat().st_size > 10_000
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (800, 1200)
    assert list(tmp_path.iterdir()) == [png]


@SERIAL
def test_render_failure_is_a_warning(tmp_path):
    from leafshell.plot import render_surface

    with pytest.warns(RuntimeWarning):
        assert render_surface([0, 1], [0, 1], np.full((2, 2, 3), np.nan), tmp_path / "x.png") is False
    assert not any(tmp_path.iterdir())


@SERIAL
def test_plot_curves_and_run(tmp_path):
    from leafshell.plot import plot_curves, plot_run

    write_run(tmp_path, n=7, unstable=(4, 6))
    RunFiles(tmp_path, MPI.COMM_SELF).write_summary({"eps0_c": 0.007})
    png = plot_curves(read_path(tmp_path), tmp_path / "c.png", W=1.0, critical=0.007)
    assert png.stat().st_size > 10_000
    written = plot_run(tmp_path)
    names = {p.name for p in written}
    assert {"curves.png", "edge_profiles.png"} <= names
    from leafshell.plot import can_render

    if can_render()[0]:
        assert "shape_final.png" in names
    for p in written:
        assert p.parent == tmp_path and p.stat().st_size > 10_000
