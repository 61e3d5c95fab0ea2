"""Shape analysis on exact synthetic surfaces (pure numpy)."""

import dataclasses

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss

from leafshell.analysis import (MODES, SurfaceSample, Thresholds, centreline_curvature,
                                classify, curl_angle, edge_profile, edge_waviness, fold_angle,
                                measure_all, mode_table, rigid_align, w_max_cross_section,
                                w_max_overall)

W, L, R = 1.0, 3.0, 0.05
GRIDS = [(81, 41), (80, 40), (41, 21)]


# ---------------------------------------------------------------- synthetic surfaces

def grid(nx, ny):
    return np.linspace(-L / 2, L / 2, nx), np.linspace(-W / 2, W / 2, ny)


def mesh(nx, ny):
    x, y = grid(nx, ny)
    return x, y, *np.meshgrid(x, y, indexing="ij")


def rigid_motion(X, seed):
    """X moved by a random proper rotation and translation."""
    rng = np.random.default_rng(seed)
    Q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(r))
    if np.linalg.det(Q) < 0:
        Q[:, 0] *= -1
    return X @ Q.T + rng.normal(size=3)


def moved(sample, seed):
    return sample.with_positions(rigid_motion(sample.X, seed))


def c_curl(r, nx=81, ny=41):
    x, y, xx, yy = mesh(nx, ny)
    X = np.stack([r * np.sin(xx / r), yy, r * (1 - np.cos(xx / r))], axis=-1)
    return SurfaceSample(x, y, X, W, L, R)


def s_centreline(x, k0):
    """Arclength-parametrised plane curve with curvature k0 sin(2 pi s / L), through 0."""
    theta = lambda s: k0 * L / (2 * np.pi) * (1 - np.cos(2 * np.pi * s / L))  # noqa: E731
    g, w = leggauss(40)
    out = []
    for b in x:
        s, ws = b / 2 * (1 + g), b / 2 * w
        out.append([np.sum(ws * np.cos(theta(s))), np.sum(ws * np.sin(theta(s)))])
    return np.array(out)


def s_curl(k0, nx=81, ny=41):
    x, y, _, yy = mesh(nx, ny)
    P = s_centreline(x, k0)
    X = np.stack([np.broadcast_to(P[:, :1], yy.shape), yy,
                  np.broadcast_to(P[:, 1:], yy.shape)], axis=-1)
    return SurfaceSample(x, y, X, W, L, R)


def v_fold(beta, nx=81, ny=41, A=0.0, lam=1.0):
    """Z = tan(beta)|y| outside the midvein, a parabola inside (C1 join), edge waves of A."""
    x, y, xx, yy = mesh(nx, ny)
    a = np.abs(yy)
    Z = np.where(a > R, np.tan(beta) * a, np.tan(beta) * (a**2 + R**2) / (2 * R))
    Z = Z + np.where(a > R, A * np.sin(2 * np.pi * xx / lam) * ((a - R) / (W / 2 - R)) ** 2, 0)
    return SurfaceSample(x, y, np.stack([xx, yy, Z], axis=-1), W, L, R)


def ellipse(sample):
    """The sample restricted to the inscribed ellipse (NaN outside)."""
    xx, yy = np.meshgrid(sample.x, sample.y, indexing="ij")
    X = sample.X.copy()
    X[(2 * xx / L) ** 2 + (2 * yy / W) ** 2 > 1 + 1e-12] = np.nan
    return sample.with_positions(X)


def curled_v(beta, r, nx=81, ny=41):
    """v_fold(beta)'s cross-section swept along an arc of radius r in the x-z plane: fold
    angle 2 beta, curl angle L/r (the midvein, offset inwards, turns as the arc does)."""
    x, y, xx, yy = mesh(nx, ny)
    Z, t = v_fold(beta, nx, ny).X[..., 2], xx / r
    X = np.stack([(r - Z) * np.sin(t), yy, r - (r - Z) * np.cos(t)], axis=-1)
    return SurfaceSample(x, y, X, W, L, R)


def grid_turn(r, nx):
    """k dx: the turning of an arc of radius r over one grid step."""
    return L / (nx - 1) / r


def rel(a, b):
    return abs(a - b) / abs(b)


# ---------------------------------------------------------------- C-curl

@pytest.mark.parametrize("nx,ny", GRIDS)
@pytest.mark.parametrize("turn", [0.5, 3.0, 2 * np.pi])
def test_c_curl_curvature_and_mode(turn, nx, ny):
    r = L / turn
    s = moved(c_curl(r, nx, ny), seed=nx + ny)
    fit = centreline_curvature(s)
    m = measure_all(s)
    err = rel(fit.kappa, 1 / r)
    curl_err = abs(curl_angle(s) - turn)
    print(f"C-curl L/r={turn:.3f} grid {nx}x{ny}: kappa rel err {err:.2e}, curl angle err {curl_err:.1e} "
          f"= {curl_err / (grid_turn(r, nx)) ** 3:.2f} (k dx)^3, fold {m['fold_angle']:.1e}, mode {classify(m)}")
    assert err < 5e-3
    # the arc's curl angle is its turning k L: the interior tangents of an arc are exact, the
    # ends' one-sided differences leave an error of 0.62 (k dx)^3 on every grid here
    assert curl_err < grid_turn(r, nx) ** 3 and m["curl_angle"] == pytest.approx(curl_angle(s), rel=1e-12)
    assert m["fold_angle"] < 1e-12  # the cross-sections are straight lines
    assert m["curvature_sign_changes"] == 0
    assert classify(m) == "C-curl"
    assert classify(m, sample=s) == "C-curl"


def test_c_curl_noisy_and_elliptic():
    r = 1.0
    noisy = c_curl(r)
    noisy = noisy.with_positions(noisy.X + 1e-5 * L * np.random.default_rng(3).normal(size=noisy.X.shape))
    ell = moved(ellipse(c_curl(r)), seed=5)
    for name, s in [("noise 1e-5 L", noisy), ("ellipse", ell)]:
        fit = centreline_curvature(s)
        m = measure_all(s)
        print(f"C-curl {name}: kappa rel err {rel(fit.kappa, 1 / r):.2e}, "
              f"rms {fit.rms_residual:.1e}, mode {classify(m)}")
        assert rel(fit.kappa, 1 / r) < 5e-3
        assert classify(m) == "C-curl"


# ---------------------------------------------------------------- S-curl

@pytest.mark.parametrize("nx,ny", GRIDS)
def test_s_curl_profile_and_mode(nx, ny):
    k0 = 2.0
    s = moved(s_curl(k0, nx, ny), seed=7)
    fit = centreline_curvature(s)
    exact = k0 * np.sin(2 * np.pi * fit.x / L)
    inner = np.abs(fit.x) <= 0.4 * L
    err = np.max(np.abs(fit.signed_profile - exact)[inner]) / k0
    m = measure_all(s)
    print(f"S-curl grid {nx}x{ny}: profile max err / k0 {err:.2e}, "
          f"sign changes {m['curvature_sign_changes']}, mode {classify(m)}")
    assert err < 2e-2
    assert m["curvature_sign_changes"] == 1
    assert classify(m) == "S-curl"


def test_c_and_s_told_apart():
    mc, ms = measure_all(moved(c_curl(1.0), 11)), measure_all(moved(s_curl(2.0), 12))
    assert classify(mc) != "S-curl" and classify(ms) != "C-curl"
    assert (mc["curvature_sign_changes"], ms["curvature_sign_changes"]) == (0, 1)


# ---------------------------------------------------------------- folds

@pytest.mark.parametrize("nx,ny", GRIDS)
@pytest.mark.parametrize("beta", [0.05, 0.3, 0.7, 1.2])
def test_v_fold_angle_and_mode(beta, nx, ny):
    s = moved(v_fold(beta, nx, ny), seed=13)
    m = measure_all(s)
    err = rel(m["fold_angle"], 2 * beta)
    print(f"V fold beta={beta} grid {nx}x{ny}: fold angle rel err {err:.1e}, curl angle {m['curl_angle']:.1e}, "
          f"mode {classify(m)}")
    assert err < 1e-12  # the lamina halves are exact lines, rising at beta
    assert m["curl_angle"] < 1e-10  # a straight midvein: rounding only
    assert classify(m) == "folded"


@pytest.mark.parametrize("nx,ny", GRIDS)
@pytest.mark.parametrize("beta,turn", [(0.3, 1.0), (0.45, 1.0), (0.55, 1.0), (0.7, 1.0), (0.3, 3.0), (1.2, 2.0)])
def test_curled_fold_classified_by_its_angles(beta, turn, nx, ny):
    """A V swept along an arc: fold angle 2 beta, curl angle L/r, and classify folds exactly
    where the fold angle exceeds the curl angle (fold_dominance 1)."""
    r = L / turn
    s = moved(curled_v(beta, r, nx, ny), seed=59)
    m = measure_all(s)
    fold_err, curl_err = abs(m["fold_angle"] - 2 * beta), abs(m["curl_angle"] - turn)
    print(f"curled V beta={beta} L/r={turn} grid {nx}x{ny}: fold err {fold_err:.1e}, curl err {curl_err:.1e}, "
          f"mode {classify(m)}")
    # x = 0 is interpolated on the even grid (4-point Lagrange along the arc): (k dx)^4 bounds it
    assert fold_err < grid_turn(r, nx) ** 4 + 1e-12
    assert curl_err < grid_turn(r, nx) ** 3
    expected = "folded" if 2 * beta > turn else "C-curl"
    assert classify(m) == classify(m, sample=s) == expected


def test_fold_angle_flat_is_zero():
    assert fold_angle(moved(v_fold(0.0), 17)) == pytest.approx(0, abs=1e-10)


@pytest.mark.parametrize("nx,ny", [(81, 41), (120, 40)])
@pytest.mark.parametrize("waves", [5, 8.5, 12])
def test_folded_wavy(waves, nx, ny):
    beta, A, lam = 0.3, 0.03 * W, L / waves
    s = moved(v_fold(beta, nx, ny, A=A, lam=lam), seed=19)
    w = max((edge_waviness(s, side) for side in (+1, -1)), key=lambda w: w.amplitude)
    m = measure_all(s)
    e_lam, e_n = rel(w.wavelength, lam), rel(w.n_waves, waves)
    e_amp = rel(w.amplitude, A * np.cos(beta))  # out-of-plane part of the vertical waves
    print(f"folded-wavy L/lambda={waves} grid {nx}x{ny}: wavelength rel err {e_lam:.1e}, "
          f"n_waves {w.n_waves:.3f}, amplitude rel err {e_amp:.1e}, mode {classify(m)}")
    assert e_lam < 5e-2 and e_n < 5e-2 and e_amp < 5e-2
    assert classify(m) == "folded-wavy"


def test_plain_and_elliptic_folds_have_no_waves():
    for s in (v_fold(0.3), moved(ellipse(v_fold(0.3)), 23)):
        m = measure_all(s)
        print(f"fold without waves: wave amplitude / W {m['wave_amplitude'] / W:.1e}")
        assert m["wave_amplitude"] / W < Thresholds().wave_amp_min
        assert classify(m) == "folded"


# ---------------------------------------------------------------- flat, w_max, invariance

def test_flat_with_noise():
    s = v_fold(0.0)
    s = s.with_positions(s.X + 1e-6 * np.random.default_rng(29).normal(size=s.X.shape))
    m = measure_all(moved(s, 31))
    print(f"flat + 1e-6 noise: w_max_overall / W {m['w_max_overall'] / W:.1e}")
    assert classify(m) == "flat"


@pytest.mark.parametrize("nx,ny", GRIDS)
def test_w_max_parabola(nx, ny):
    c = 0.4
    x, y, xx, yy = mesh(nx, ny)
    X = np.stack([xx, yy, c * yy**2 * (1 + 0.3 * (2 * xx / L) ** 2)], axis=-1)
    s = moved(SurfaceSample(x, y, X, W, L, R), seed=37)
    err = rel(w_max_cross_section(s), c * (W / 2) ** 2)
    print(f"w_max parabola grid {nx}x{ny}: rel err {err:.1e}")
    assert err < 1e-9
    assert w_max_overall(s) == pytest.approx(1.3 * c * (W / 2) ** 2, rel=1e-9)


SHAPES = {
    "C": lambda: c_curl(1.0),
    "C-closed": lambda: c_curl(L / (2 * np.pi)),
    "S": lambda: s_curl(2.0),
    "fold": lambda: v_fold(0.3),
    "folded-wavy": lambda: v_fold(0.3, A=0.03, lam=L / 8.5),
    "ellipse-C": lambda: ellipse(c_curl(1.5)),
}


# natural unit of each measure: values that vanish exactly are compared against 1e-4 of it
UNITS = {"kappa_x": 1 / L, "fold_angle": 1.0, "curl_angle": 1.0, "n_waves": 1.0,
         "curvature_sign_changes": 1.0, "w_max_over_W": 1.0}


@pytest.mark.parametrize("name", list(SHAPES))
def test_rigid_motion_invariance(name):
    base = SHAPES[name]()
    ref = measure_all(base)
    worst = 0.0
    for seed in (41, 43, 47):
        m = measure_all(moved(base, seed))
        for k, v in ref.items():
            if np.isfinite(v):
                scale = max(abs(v), 1e-4 * UNITS.get(k, W))
                worst = max(worst, abs(m[k] - v) / scale)
            else:
                assert m[k] == v, k
        assert classify(m) == classify(ref)
    print(f"invariance {name}: worst relative change {worst:.1e}")
    assert worst < 1e-8


def test_rigid_align_canonical_frame():
    s = rigid_align(moved(c_curl(1.0), 53))
    i0, j0 = 40, 20
    assert np.allclose(s.X[i0, j0], 0, atol=1e-12)
    chord = s.X[-1, j0] - s.X[0, j0]
    assert np.allclose(chord / np.linalg.norm(chord), [1, 0, 0], atol=1e-12)
    assert np.all(s.X[..., 2] >= -1e-12)  # curls towards +Z, the normal side


def test_derived_curves_computed_once_per_sample():
    """The centreline and the aligned sample are cached on the sample: measuring twice gives
    the same numbers, a new sample (with_positions) its own, and the cached arrays are read-only."""
    from leafshell.analysis.sample import centreline

    s = moved(c_curl(1.0), 7)
    first = measure_all(s)
    assert rigid_align(s) is rigid_align(s)
    x, C, Cy = centreline(s)
    assert centreline(s)[1] is C and not C.flags.writeable
    assert measure_all(s) == first
    flat = s.with_positions(np.concatenate([s.X[..., :2], 0 * s.X[..., 2:]], axis=-1))
    assert centreline(flat)[1] is not C and measure_all(flat)["kappa_x"] != first["kappa_x"]


def test_edge_profile():
    beta, A, lam = 0.3, 0.03, L / 5
    x, Z = edge_profile(v_fold(beta, A=A, lam=lam), side=-1)
    z0 = np.tan(beta) * R / 2  # phi(0, 0), moved to the origin
    assert np.allclose(Z, np.tan(beta) * W / 2 - z0 + A * np.sin(2 * np.pi * x / lam), atol=1e-12)


def test_thresholds_and_table():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Thresholds().flat_w = 1.0
    table = mode_table()
    assert all(mode in table for mode in MODES)
    with pytest.raises(KeyError):
        classify({"w_max_overall": 1.0})
