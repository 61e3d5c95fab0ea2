"""Self-intersection of sampled surfaces (pure numpy) on exact synthetic rolls and sheets."""

import numpy as np
import pytest

from leafshell.analysis import SelfIntersection, SurfaceSample, self_intersection
from leafshell.analysis.self_intersection import _crossings, _triangles

R0, B, Y_STAR = 1.0, 0.5, 0.13


def roll(turns, nx, ny, beta=1.0, r0=R0):
    """Strip [0, Lx] x [-B, B], Lx = turns * 2 pi r0, rolled about the axis (0, ., r0):
    X = (r sin(x/r0), y, r0 - r cos(x/r0)) with r = r0 (1 + beta (y - Y_STAR) x / Lx).

    Past a full turn the second turn lies at radius r(x, y) over the first at r(x - 2 pi r0, y):
    they differ by r0 beta (y - Y_STAR) 2 pi r0 / Lx, which changes sign at y = Y_STAR, so
    the sheets cross transversally along y = Y_STAR, between x in [0, Lx - 2 pi r0] and x + 2 pi r0.
    """
    Lx = turns * 2 * np.pi * r0
    x, y = np.linspace(0, Lx, nx), np.linspace(-B, B, ny)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    r = r0 * (1 + beta * (yy - Y_STAR) * xx / Lx)
    X = np.stack([r * np.sin(xx / r0), yy, r0 - r * np.cos(xx / r0)], axis=-1)
    return SurfaceSample(x, y, X, 2 * B, Lx, 0.0)


def sheet(nx, ny, z):
    x, y = np.linspace(-1.5, 1.5, nx), np.linspace(-B, B, ny)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return SurfaceSample(x, y, np.stack([xx, yy, z(xx, yy)], axis=-1), 2 * B, 3.0, 0.0)


def ovate(sample):
    """NaN outside the egg |y| <= B sqrt(1 - s^2) (1 + 0.3 s), s = (2x - x0 - x1) / (x1 - x0)."""
    x0, x1 = sample.x[0], sample.x[-1]
    xx, yy = np.meshgrid(sample.x, sample.y, indexing="ij")
    s = (2 * xx - x0 - x1) / (x1 - x0)
    X = sample.X.copy()
    X[np.abs(yy) > B * np.sqrt(np.clip(1 - s**2, 0, None)) * (1 + 0.3 * s)] = np.nan
    return sample.with_positions(X)


def rotated(sample, seed=3):
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return sample.with_positions(sample.X @ Q.T + rng.normal(size=3))


# ---------------------------------------------------------------- rolls past and short of a full turn

@pytest.mark.parametrize("nx, ny", [(121, 41), (90, 30)])
def test_roll_past_full_turn_crosses_on_the_predicted_curve(nx, ny):
    s = roll(1.2, nx, ny)
    res = self_intersection(s)
    h = s.x[1] - s.x[0]
    overlap = s.L - 2 * np.pi * R0
    assert isinstance(res, SelfIntersection) and res.intersects
    assert res.n_crossing >= overlap / h  # at least one pair per cell along the crossing curve
    assert res.where.shape == (min(res.n_crossing, 100), 2, 2) and res.points.shape == (len(res.where), 3)
    xa, xb = np.sort(res.where[..., 0], axis=1).T
    np.testing.assert_allclose(res.where[..., 1], Y_STAR, atol=0.01 * B)  # both sheets at y = Y_STAR
    np.testing.assert_allclose(xb - xa, 2 * np.pi * R0, atol=h)  # one turn apart
    assert xa.min() > -h and xa.max() < overlap + h
    # in space: on the circle of radius r0 about the axis (the radius is r0 at y = Y_STAR)
    rad = np.hypot(res.points[:, 0], res.points[:, 2] - R0)
    np.testing.assert_allclose(rad, R0, atol=h**2)


@pytest.mark.parametrize("turns", [0.9, 0.99])
def test_roll_short_of_a_full_turn_does_not_cross(turns):
    res = self_intersection(roll(turns, 121, 41))
    assert not res.intersects and res.n_crossing == 0 and res.where.shape == (0, 2, 2)


def test_crossing_survives_a_rigid_motion_and_is_what_brute_force_finds():
    s = roll(1.2, 40, 12)
    res = self_intersection(s)
    assert self_intersection(rotated(s)).n_crossing == res.n_crossing > 0
    P, Q, quad, _ = _triangles(s)
    i, j = np.triu_indices(len(P), 1)
    far = np.abs(quad[i] - quad[j]).max(axis=1) > 2
    hit, _, _ = _crossings(P, Q, i[far], j[far])
    assert hit.sum() == res.n_crossing


def test_exact_test_on_hand_made_triangles():
    """A = the unit right triangle in z = 0; B crosses it, stops short of it, passes beside it,
    or lies in its plane (coplanar pairs are not counted, as documented)."""
    A = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    Bs = {"cross": [[0.3, 0.2, 0.9], [0.2, 0.2, -0.1], [0.25, 0.5, 0.9]],
          "short": [[0.3, 0.2, 0.9], [0.2, 0.2, 0.05], [0.25, 0.5, 0.9]],
          "beside": [[0.8, 0.8, 0.9], [0.7, 0.7, -0.1], [0.75, 0.9, 0.9]],
          "coplanar": [[0.1, 0.1, 0], [0.5, 0.1, 0], [0.1, 0.5, 0]]}
    P = np.array([A] + list(Bs.values()), float)
    i, j = np.zeros(4, int), np.arange(1, 5)
    hit, where, points = _crossings(P, P[..., :2], i, j)
    assert hit.tolist() == [True, False, False, False]
    # B's first edge meets z = 0 at 9/10 of its length: (0.21, 0.2, 0); parameters = (X, Y) here
    np.testing.assert_allclose(points, [[0.21, 0.2, 0]], atol=1e-12)
    np.testing.assert_allclose(where, [[[0.21, 0.2], [0.21, 0.2]]], atol=1e-12)


# ---------------------------------------------------------------- sheets, tight rolls, ovate domain

@pytest.mark.parametrize("z", [lambda x, y: 0 * x, lambda x, y: 0.1 * (x**2 - y**2),
                               lambda x, y: 0.05 * np.sin(3 * x) * y])
def test_flat_and_gently_curved_sheets_do_not_cross(z):
    res = self_intersection(sheet(81, 27, z))
    assert not res.intersects and res.pairs_tested == 0 and res.max_turn < 0.1


@pytest.mark.parametrize("nx, skip", [(13, 2), (9, 2), (13, 1), (9, 1)])
def test_tight_coarse_roll_short_of_a_turn_does_not_cross(nx, skip):
    """0.95 turn of radius 0.1 sampled with 8 or 12 cells per 0.95 turn (43 or 29 degrees per
    cell): nearby triangles of a strongly curved sampled surface don't cross, even with only the
    topological neighbours excluded (skip = 1)."""
    res = self_intersection(roll(0.95, nx, 9, beta=0.0, r0=0.1), skip=skip)
    assert not res.intersects
    np.testing.assert_allclose(res.max_turn, 0.95 * 2 * np.pi / (nx - 1), rtol=1e-6)


def test_ovate_domain_with_nan_outside():
    s = ovate(roll(1.2, 121, 41))
    ok = np.isfinite(s.X).all(axis=-1)
    t0 = ok[:-1, :-1] & ok[1:, :-1] & ok[1:, 1:]  # the two triangles of each quad
    t1 = ok[:-1, :-1] & ok[1:, 1:] & ok[:-1, 1:]
    res = self_intersection(s)
    assert res.n_triangles == t0.sum() + t1.sum() < 2 * 120 * 40
    assert res.intersects
    np.testing.assert_allclose(res.where[..., 1], Y_STAR, atol=0.01 * B)
    flat = ovate(sheet(81, 27, lambda x, y: 0 * x))
    assert not self_intersection(flat).intersects


# ---------------------------------------------------------------- cost and arguments

C_CANDIDATES, C_TESTED = 40, 1  # per triangle


@pytest.mark.parametrize("nx, ny", [(50, 25), (100, 50), (200, 100)])
@pytest.mark.parametrize("case", ["flat", "saddle", "roll"])
def test_work_grows_linearly_with_the_triangles(case, nx, ny):
    s = {"flat": lambda: sheet(nx, ny, lambda x, y: 0 * x),
         "saddle": lambda: sheet(nx, ny, lambda x, y: 0.3 * (x**2 - y**2)),
         "roll": lambda: roll(1.2, nx, ny)}[case]()
    res = self_intersection(s)
    assert res.n_triangles == 2 * (nx - 1) * (ny - 1)
    assert res.candidates < C_CANDIDATES * res.n_triangles
    assert res.pairs_tested < C_TESTED * res.n_triangles
    assert res.intersects == (case == "roll")


def test_collapsed_surface_exceeds_the_bound_and_bad_skip():
    s = sheet(80, 30, lambda x, y: 0 * x)  # 4582 triangles: ~10**7 pairs in one cell when collapsed
    with pytest.raises(ValueError, match="max_pairs"):
        self_intersection(s.with_positions(np.zeros_like(s.X)))
    with pytest.raises(ValueError, match="max_pairs"):
        self_intersection(s, max_pairs=10)
    with pytest.raises(ValueError, match="skip"):
        self_intersection(s, skip=0)


def test_max_report_bounds_the_returned_crossings():
    res = self_intersection(roll(1.2, 121, 41), max_report=5)
    assert res.n_crossing > 5 and res.where.shape == (5, 2, 2) and res.points.shape == (5, 3)
