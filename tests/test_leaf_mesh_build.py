"""Leaf meshes: how they are built. Input checks before gmsh, outline helpers, gmsh failures and
gmsh state, serial and parallel runs, the same mesh on every run.

Region areas and lengths are in tests/test_geometry.py.
Tests marked mpi are collective and also run under ``mpiexec -n 2``.
"""

import sys

import numpy as np
import pytest
from mpi4py import MPI

from leafshell.leaf.geometry import MIDVEIN, leaf_mesh, leaf_spec, ovate_outline
from leafshell.leaf.geometry.outline import as_polygon, chord_through, contains_point, self_intersections, signed_area

from leaf_mesh_helpers import H, L, R, W, area


# ----------------------------------------------------------------------------- gmsh failure


@pytest.mark.mpi
def test_gmsh_failure_is_raised_on_every_rank(monkeypatch):
    import gmsh

    module = sys.modules["leafshell.leaf.geometry.leaf_mesh"]

    def fail(spec):
        raise RuntimeError("no luck")

    monkeypatch.setattr(module, "build_model", fail)
    with pytest.raises(RuntimeError, match="gmsh could not mesh the leaf: RuntimeError: no luck"):
        leaf_mesh(W=2.0, L=4.0, R=0.1, h_lamina=0.5)
    assert not gmsh.isInitialized()


# ----------------------------------------------------------------------------- parallel, reproducibility, gmsh state


@pytest.mark.mpi
def test_serial_and_parallel_meshes_have_the_same_size():
    kw = dict(W=4.0, L=8.0, R=0.2, h_lamina=0.4, shape="ellipse")
    world = leaf_mesh(comm=MPI.COMM_WORLD, **kw)
    serial = leaf_mesh(comm=MPI.COMM_SELF, **kw)
    assert world.num_cells() == serial.num_cells()
    assert world.num_vertices() == serial.num_vertices()
    assert area(world, MIDVEIN) == pytest.approx(area(serial, MIDVEIN), rel=1e-12)


def test_same_mesh_every_run():
    kw = dict(outline=ovate_outline(4.0, 8.0, 24), taper=(0.2, 0.05), h_lamina=0.5, comm=MPI.COMM_SELF)
    a, b = leaf_mesh(**kw), leaf_mesh(**kw)
    np.testing.assert_array_equal(a.mesh.geometry.x, b.mesh.geometry.x)
    np.testing.assert_array_equal(a.cell_tags.values, b.cell_tags.values)


def test_gmsh_state_is_left_as_found():
    import gmsh

    assert not gmsh.isInitialized()
    leaf_mesh(W=2.0, L=4.0, R=0.1, h_lamina=0.5, comm=MPI.COMM_SELF)
    assert not gmsh.isInitialized()
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("mine")
        gmsh.option.setNumber("Mesh.Algorithm", 5)
        leaf_mesh(W=2.0, L=4.0, R=0.1, h_lamina=0.5, comm=MPI.COMM_SELF)
        assert gmsh.option.getNumber("Mesh.Algorithm") == 5
        assert "mine" in gmsh.model.list()
    finally:
        gmsh.finalize()


# ----------------------------------------------------------------------------- bad input


SQUARE = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
BAD = {
    "W zero": (dict(W=0.0), "W must be a positive length"),
    "L negative": (dict(L=-20.0), "L must be a positive length"),
    "R zero": (dict(R=0.0), "R must be a positive length"),
    "h_lamina zero": (dict(h_lamina=0.0), "h_lamina must be a positive length"),
    "h_vein negative": (dict(h_vein=-0.1), "h_vein must be a positive length"),
    "vein_cell_aspect below 1": (dict(vein_cell_aspect=0.5), "vein_cell_aspect .* must be >= 1"),
    "R is W/2": (dict(R=5.0), r"R = 5 must be smaller than W/2 = 5"),
    "R too wide for ellipse": (dict(R=6.0, shape="ellipse"), "fit inside the ellipse"),
    "taper too wide": (dict(R=None, taper=(0.25, 5.5)), r"max\(R_base, R_tip\) = 5.5"),
    "taper negative tip": (dict(R=None, taper=(0.25, -0.1)), "R_tip must be a length >= 0"),
    "R and taper": (dict(taper=(0.25, 0.1)), "not both"),
    "no R": (dict(R=None), "give the midvein half-width"),
    "too coarse": (dict(h_vein=0.2), r"mesh too coarse for the midvein: need at least 4 elements across "
                                     r"the strip 2R = 0.5"),
    "too few across": (dict(cells_across_vein=3), "cells_across_vein must be an integer >= 4"),
    "unknown shape": (dict(shape="circle"), "shape must be one of"),
    "order 3": (dict(order=3), "order must be 1 or 2"),
    "outline self-intersects": (dict(outline=[(-1, -1), (1, 1), (1, -1), (-1, 1)], R=0.1), "self-intersects"),
    "outline two points": (dict(outline=[(-1, 0), (1, 0)], R=0.1), "at least 3 distinct points"),
    "outline misses origin": (dict(outline=[(x + 3, y) for x, y in SQUARE], R=0.1), "must contain the origin"),
    "outline too narrow": (dict(outline=SQUARE, R=1.5), r"R\(0\) = 1.5 does not fit inside the outline"),
    "outline not (n, 2)": (dict(outline=np.zeros((4, 3)), R=0.1), r"\(n, 2\) array"),
    "outline NaN": (dict(outline=[(-1, -1), (1, np.nan), (0, 1)], R=0.1), "non-finite"),
    "outline and ellipse": (dict(outline=SQUARE, R=0.1, shape="ellipse"), "outline=... replaces shape"),
}


@pytest.fixture
def no_gmsh(monkeypatch):
    import gmsh

    def called(*args, **kwargs):
        raise AssertionError("gmsh was called before the parameters were checked")

    for name in ("initialize", "isInitialized", "finalize"):
        monkeypatch.setattr(gmsh, name, called)
    monkeypatch.setattr(gmsh.model, "add", called)


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_input_is_refused_before_gmsh(case, no_gmsh):
    change, message = BAD[case]
    kw = dict(W=W, L=L, R=R, h_lamina=H) | change
    with pytest.raises(ValueError, match=message):
        leaf_mesh(**kw)


def test_leaf_spec_defaults():
    spec = leaf_spec(W=W, L=L, R=R, h_lamina=H)
    assert spec.h_vein == pytest.approx(2 * R / 4) and spec.vein_layers == 4
    assert (spec.x_base, spec.x_tip) == (-L / 2, L / 2)
    fine = leaf_spec(W=W, L=L, R=R, h_lamina=H, h_vein=0.09)
    assert fine.vein_layers == 6  # ceil(0.5 / 0.09)


# ----------------------------------------------------------------------------- outline helpers


def test_outline_checks():
    assert self_intersections(SQUARE) == []
    assert self_intersections([(0, 0), (2, 0), (1, 0), (1, 1)])  # folds back onto itself
    assert self_intersections([(0, 0), (2, 0), (2, 2), (1, 0), (0, 2)])  # a vertex touches an edge
    assert as_polygon(SQUARE + [SQUARE[0]]).shape == (4, 2)  # a repeated closing point is dropped
    assert contains_point(SQUARE, (0, 0)) and not contains_point(SQUARE, (1, 0)) and not contains_point(SQUARE, (2, 0))
    assert chord_through(SQUARE, 0, (0.5, 0.25)) == (-1.0, 1.0)
    pts = ovate_outline(W, L, 32)
    assert self_intersections(pts) == [] and signed_area(pts) > 0
    assert chord_through(pts, 0, (0, 0)) == (-L / 2, L / 2)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
