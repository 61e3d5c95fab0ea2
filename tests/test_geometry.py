"""Leaf meshes: region areas and lengths against closed forms, strip resolution and conformity.

How the meshes are built (input checks, gmsh state, parallel runs) is in tests/test_leaf_mesh_build.py.
Tests marked mpi are collective and also run under ``mpiexec -n 2``.
"""

import math
import sys

import numpy as np
import pytest
from mpi4py import MPI

from leafshell.runtime.compat import dolfinx
from leafshell.leaf.geometry import EDGE, INTERFACE, LAMINA, MIDVEIN, leaf_mesh, ovate_outline
from leafshell.leaf.geometry.outline import chord_through, perimeter, signed_area

from leaf_mesh_helpers import H, L, R, W, area, edge_length, interface_length

A, B = L / 2, W / 2  # ellipse semi-axes along x and y
ROUND_OFF = 1e-10


# ----------------------------------------------------------------------------- helpers


def owned_facet_vertices(lm, tag):
    """Vertex coordinates (facets, 2, 2) of the owned facets tagged ``tag``."""
    mesh = lm.mesh
    fdim = mesh.topology.dim - 1
    facets = lm.facet_tags.find(tag)
    facets = facets[facets < mesh.topology.index_map(fdim).size_local]
    dofs = dolfinx.mesh.entities_to_geometry(mesh, fdim, facets)[:, :2]
    return mesh.geometry.x[dofs][:, :, :2]


def cell_vertices(lm, tag):
    """Vertex coordinates (cells, 3, 2) of the local cells tagged ``tag`` (owned and ghost)."""
    cells = lm.cell_tags.find(tag)
    dofs = dolfinx.mesh.entities_to_geometry(lm.mesh, lm.mesh.topology.dim, cells)[:, :3]
    return lm.mesh.geometry.x[dofs][:, :, :2]


def _ellipse_parameter(ends):
    return np.arctan2(ends[:, :, 1] / B, ends[:, :, 0] / A)


def ellipse_segments(ends):
    """Areas between each boundary chord and the ellipse arc it spans.

    The ellipse is the image of the unit circle under diag(A, B), so a chord between
    parameters t1, t2 cuts off A B (dt - sin dt) / 2 exactly.
    """
    t = _ellipse_parameter(ends)
    dt = np.abs(np.angle(np.exp(1j * (t[:, 1] - t[:, 0]))))
    return 0.5 * A * B * (dt - np.sin(dt))


def smallest_curvature_radius(ends):
    """For each chord, the smallest radius of curvature of the ellipse arc over it.

    rho(t) = (A^2 sin^2 t + B^2 cos^2 t)^(3/2) / (A B) is monotone between its extremes at the
    axes, so the minimum is at an end of the arc unless the arc crosses the x-axis (rho = B^2/A).
    """
    t = _ellipse_parameter(ends)
    rho = (A**2 * np.sin(t) ** 2 + B**2 * np.cos(t) ** 2) ** 1.5 / (A * B)
    crosses_x_axis = ends[:, 0, 1] * ends[:, 1, 1] < 0
    return np.where(crosses_x_axis, B**2 / A, rho.min(axis=1))


def circle_segment_bound(s, rho):
    """Area between a chord of length s and an arc over it whose radius of curvature is >= rho."""
    theta = 2 * np.arcsin(np.minimum(1.0, s / (2 * rho)))
    return 0.5 * rho**2 * (theta - np.sin(theta))


def circle_excess_length(s, rho):
    """Arc length minus chord s for an arc whose radius of curvature is >= rho."""
    theta = 2 * np.arcsin(np.minimum(1.0, s / (2 * rho)))
    return rho * theta - s


def ellipse_perimeter(a, b, n=4096):
    """Arc length of the ellipse (trapezoidal rule; spectrally accurate for the periodic integrand)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return float(2 * np.pi * np.mean(np.hypot(a * np.sin(t), b * np.cos(t))))


def clip_convex(subject, clip):
    """Sutherland-Hodgman: polygon ``subject`` intersected with the convex counter-clockwise ``clip``."""
    out = [tuple(p) for p in subject]
    for i in range(len(clip)):
        a, b = np.asarray(clip[i - 1]), np.asarray(clip[i])
        inside = lambda p: (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0  # noqa: E731
        pts, out = out, []
        for j in range(len(pts)):
            p, q = np.asarray(pts[j - 1]), np.asarray(pts[j])
            if inside(q) != inside(p):
                d = q - p
                n = np.array([-(b[1] - a[1]), b[0] - a[0]])
                out.append(tuple(p + d * (n @ (a - p)) / (n @ d)))
            if inside(q):
                out.append(tuple(q))
    return np.array(out)


def rel(a, b):
    return abs(a - b) / abs(b)


# ----------------------------------------------------------------------------- meshes


@pytest.fixture(scope="module")
def rect():
    return leaf_mesh(W=W, L=L, R=R, h_lamina=H)


@pytest.fixture(scope="module")
def ellipse():
    return leaf_mesh(W=W, L=L, R=R, h_lamina=H, shape="ellipse")


@pytest.fixture(scope="module", params=[(0.25, 0.1), (0.25, 0.0)], ids=["to-0.1", "to-point"])
def tapered(request):
    return leaf_mesh(W=W, L=L, taper=request.param, h_lamina=H)


@pytest.fixture(scope="module")
def ovate():
    return leaf_mesh(outline=ovate_outline(W, L, 48), R=R, h_lamina=H)


# ----------------------------------------------------------------------------- areas and lengths


@pytest.mark.mpi
def test_rectangle_areas_are_exact(rect):
    assert rel(area(rect), W * L) < ROUND_OFF
    assert rel(area(rect, MIDVEIN), 2 * R * L) < ROUND_OFF
    assert rel(area(rect, LAMINA), W * L - 2 * R * L) < ROUND_OFF


@pytest.mark.mpi
def test_rectangle_edge_and_interface_lengths(rect):
    assert rel(edge_length(rect), 2 * (W + L)) < ROUND_OFF
    assert rel(interface_length(rect), 2 * L) < ROUND_OFF


@pytest.mark.mpi
def test_tapered_vein_area_and_interface(tapered):
    r_base, r_tip = tapered.taper
    assert rel(area(tapered, MIDVEIN), (r_base + r_tip) * L) < ROUND_OFF
    assert rel(area(tapered), W * L) < ROUND_OFF
    assert rel(interface_length(tapered), 2 * math.hypot(L, r_base - r_tip)) < ROUND_OFF


@pytest.mark.mpi
def test_ellipse_area_within_polygon_error(ellipse):
    """The boundary is an inscribed polygon: it misses exactly one segment per boundary facet.

    A priori, each segment is at most the circular segment, over the same chord, of the
    smallest radius of curvature along its arc; summed, that is the tolerance for this mesh.
    """
    ends = owned_facet_vertices(ellipse, EDGE)
    chords = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    comm = ellipse.mesh.comm
    missing = comm.allreduce(float(ellipse_segments(ends).sum()), op=MPI.SUM)
    bound = circle_segment_bound(chords, smallest_curvature_radius(ends))
    tolerance = comm.allreduce(float(bound.sum()), op=MPI.SUM)
    exact = math.pi * W * L / 4
    got = area(ellipse)
    assert 0 < exact - got <= tolerance
    assert tolerance / exact < 1e-3
    assert rel(got, exact - missing) < ROUND_OFF


@pytest.mark.mpi
def test_ellipse_vein_area(ellipse):
    """Strip |y| < R in the ellipse: int_{-R}^{R} 2 A sqrt(1 - y^2/B^2) dy = 2 A B (r sqrt(1 - r^2) + asin r),
    r = R / B (the same as int 2 min(R, B sqrt(1 - x^2/A^2)) dx over the chord), less the segments
    of the boundary facets in the strip's end caps."""
    r = R / B
    exact = 2 * A * B * (r * math.sqrt(1 - r**2) + math.asin(r))
    ends = owned_facet_vertices(ellipse, EDGE)
    in_caps = np.all(np.abs(ends[:, :, 1]) <= R * (1 + 1e-12), axis=1)
    comm = ellipse.mesh.comm
    missing = comm.allreduce(float(ellipse_segments(ends[in_caps]).sum()), op=MPI.SUM)
    got = area(ellipse, MIDVEIN)
    assert rel(got, exact - missing) < ROUND_OFF
    assert 0 <= exact - got < 1e-3 * exact


@pytest.mark.mpi
def test_ellipse_perimeter_within_polygon_error(ellipse):
    ends = owned_facet_vertices(ellipse, EDGE)
    chords = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    excess = circle_excess_length(chords, smallest_curvature_radius(ends))
    comm = ellipse.mesh.comm
    tolerance = comm.allreduce(float(excess.sum()), op=MPI.SUM)
    exact = ellipse_perimeter(A, B)
    got = edge_length(ellipse)
    assert 0 < exact - got <= tolerance
    assert tolerance / exact < 1e-3


@pytest.mark.mpi
def test_polyline_outline_area_and_vein(ovate):
    pts = ovate.spec.outline
    assert rel(area(ovate), signed_area(pts)) < ROUND_OFF
    assert rel(edge_length(ovate), perimeter(pts)) < ROUND_OFF
    band = np.array([(-L, -R), (L, -R), (L, R), (-L, R)])
    assert rel(area(ovate, MIDVEIN), signed_area(clip_convex(pts, band))) < ROUND_OFF


@pytest.mark.mpi
def test_polyline_outline_with_pointed_vein():
    """Taper to a point at the leaf tip: the strip is the convex polygon (x0, -Rb) .. (x_tip, 0) .. (x0, Rb)."""
    pts = ovate_outline(W, L, 48)
    lm = leaf_mesh(outline=pts, taper=(R, 0.0), h_lamina=H)
    x_base, x_tip = chord_through(pts, 0, (0, 0))
    band = np.array([(x_base - 1, -R), (x_base, -R), (x_tip, 0.0), (x_base, R), (x_base - 1, R)])
    assert rel(area(lm), signed_area(pts)) < ROUND_OFF
    assert rel(area(lm, MIDVEIN), signed_area(clip_convex(pts, band))) < ROUND_OFF


# a leaf with a notched (cordate) base, listed clockwise; base notch (-4, 0) and tip (6, 0) on the axis
CORDATE = [(-4, 0), (-5, 1.5), (-3, 3), (1, 2.5), (6, 0), (1, -2.5), (-3, -3), (-5, -1.5)]


@pytest.mark.mpi
def test_clockwise_notched_outline():
    lm = leaf_mesh(outline=CORDATE, R=0.2, h_lamina=0.5)
    assert (lm.spec.x_base, lm.spec.x_tip) == (-4.0, 6.0)
    pts = np.array(CORDATE[::-1], dtype=float)  # counter-clockwise, for the clipping
    band = np.array([(-10, -0.2), (10, -0.2), (10, 0.2), (-10, 0.2)])
    assert rel(area(lm), abs(signed_area(pts))) < ROUND_OFF
    assert rel(area(lm, MIDVEIN), signed_area(clip_convex(pts, band))) < ROUND_OFF
    assert rel(edge_length(lm), perimeter(pts)) < ROUND_OFF
    _check_conforming(lm)
    assert lm.cells_across_vein() >= 4 * (1 - 1e-9)


@pytest.mark.mpi
def test_wide_ellipse_along_y():
    """W > L: the long axis of the ellipse is y, the midvein still runs along x."""
    lm = leaf_mesh(W=6.0, L=3.0, R=0.2, h_lamina=0.3, shape="ellipse", order=2)
    a, b = 1.5, 3.0
    r = 0.2 / b
    assert rel(area(lm), math.pi * a * b) < 1e-5
    assert rel(area(lm, MIDVEIN), 2 * a * b * (r * math.sqrt(1 - r**2) + math.asin(r))) < 1e-5


# ----------------------------------------------------------------------------- strip resolution and conformity


def _check_conforming(lm):
    vein = cell_vertices(lm, MIDVEIN)
    lamina = cell_vertices(lm, LAMINA)
    tol = 1e-9 * lm.spec.R_max
    assert np.all(np.abs(vein[:, :, 1]) <= lm.radius(vein[:, :, 0]) + tol)
    assert np.all(np.abs(lamina[:, :, 1]) >= lm.radius(lamina[:, :, 0]) - tol)
    on = owned_facet_vertices(lm, INTERFACE)
    assert np.allclose(np.abs(on[:, :, 1]), lm.radius(on[:, :, 0]), rtol=0, atol=tol)


@pytest.mark.mpi
def test_regions_are_conforming(rect, ellipse, tapered, ovate):
    """Vein cells lie in |y| <= R(x), lamina cells outside, interface facets on |y| = R(x)."""
    for lm in (rect, ellipse, tapered, ovate):
        _check_conforming(lm)


@pytest.mark.mpi
def test_cells_across_vein(rect, ellipse, tapered, ovate):
    """Every vein cell spans at most 2/n of eta = y / R(x): any vertical line crosses >= n cells of the strip."""
    for lm in (rect, ellipse, tapered, ovate):
        assert lm.cells_across_vein() >= 4 * (1 - 1e-9)
    six = leaf_mesh(W=4.0, L=8.0, R=0.3, h_lamina=0.4, cells_across_vein=6)
    assert six.spec.h_vein == pytest.approx(0.1)
    assert six.cells_across_vein() >= 6 * (1 - 1e-9)


@pytest.mark.mpi
@pytest.mark.parametrize("shape", ["rectangle", "ellipse"])
def test_stretched_midvein_cells(shape):
    """vein_cell_aspect = 4: the strip's layers are structured bands of cells ~4 h_vein long and one
    layer wide; exact areas, still >= 4 cells across, and several times fewer cells."""
    iso = leaf_mesh(W=W, L=L, R=R, h_lamina=1.0, shape=shape)
    lm = leaf_mesh(W=W, L=L, R=R, h_lamina=1.0, shape=shape, vein_cell_aspect=4.0)
    assert lm.cells_across_vein() >= 4 * (1 - 1e-9)
    x = cell_vertices(lm, MIDVEIN)
    dx, dy = np.ptp(x[:, :, 0], axis=1), np.ptp(x[:, :, 1], axis=1)
    comm = lm.mesh.comm
    assert comm.allreduce(float(dy.max(initial=0.0)), op=MPI.MAX) <= 2 * R / 4 * (1 + 1e-9)  # one layer tall
    h_along = 4 * lm.spec.h_vein
    assert comm.allreduce(float(np.median(dx)) if dx.size else 0.0, op=MPI.MAX) == pytest.approx(h_along, rel=0.1)
    if shape == "rectangle":
        assert rel(area(lm, MIDVEIN), 2 * R * L) < ROUND_OFF
        assert rel(area(lm), W * L) < ROUND_OFF
    assert lm.num_cells() < iso.num_cells() / 3


@pytest.mark.mpi
def test_stretching_leaves_a_tapered_strip_isotropic():
    iso = leaf_mesh(W=W, L=L, taper=(0.25, 0.1), h_lamina=1.0)
    lm = leaf_mesh(W=W, L=L, taper=(0.25, 0.1), h_lamina=1.0, vein_cell_aspect=4.0)
    assert lm.num_cells() == iso.num_cells()


@pytest.mark.mpi
def test_mesh_sizes(rect):
    """Cells near h_lamina far from the vein, and vein cells of legs ~ h_vein = 2R/4."""
    lo, hi = rect.cell_size_range()
    assert 0.5 * H <= hi <= 1.5 * H  # gmsh edges scatter around the target size
    x = cell_vertices(rect, MIDVEIN)
    longest = np.linalg.norm(x - np.roll(x, 1, axis=1), axis=2).max(axis=1)
    assert rect.mesh.comm.allreduce(float(longest.max(initial=0.0)), op=MPI.MAX) <= 2 * rect.spec.h_vein
    assert lo >= 0.5 * rect.spec.h_vein


# ----------------------------------------------------------------------------- summary line, geometric order


@pytest.mark.mpi
def test_describe(rect):
    line = rect.describe()
    assert "\n" not in line
    assert f"{rect.num_cells()} cells" in line and "vertices (global)" in line
    assert "cells across the midvein" in line
    assert rect.region_names == {1: "lamina", 2: "midvein"}


@pytest.mark.mpi
def test_second_order_geometry_follows_the_ellipse(ellipse):
    curved = leaf_mesh(W=W, L=L, R=R, h_lamina=H, shape="ellipse", order=2)
    exact = math.pi * W * L / 4
    assert rel(area(curved), exact) < rel(area(ellipse), exact) / 100


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
