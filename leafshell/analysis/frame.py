"""Canonical rigid frame of a sampled leaf, and local frames along its midvein."""

from __future__ import annotations

import numpy as np

from .sample import centreline, interp_at, valid

#: the chord counts as degenerate (closed-up centreline) below this fraction of the arc length
CHORD_DEGENERATE = 1e-2


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / n


def canonical_frame(sample):
    """Origin (3,) and rotation Q (3, 3, rows e_x, e_y, e_z) of the canonical frame.

    Origin: the midvein mid-point phi(0, 0). e_z: the unit normal phi_x x phi_y there.
    e_x: the midvein chord phi(x_max, 0) - phi(x_min, 0) projected on the tangent plane
    at (0, 0) (exactly the chord for shapes mirror-symmetric about x = 0); if the chord
    is shorter than CHORD_DEGENERATE times the arc length, the midvein tangent at (0, 0).
    e_y = e_z x e_x. Tangents come from local interpolation, so position noise eps tilts the
    frame by ~eps/h (h the grid step).

    Args:
        sample: SurfaceSample.

    Returns:
        (origin, Q): origin (3,) (length) and rotation Q (3, 3).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (NaN).
    """
    x, C, Cy = centreline(sample)
    origin, tx = interp_at(x, C, 0.0, deriv=True)
    ty = interp_at(x, Cy, 0.0)
    if not (np.all(np.isfinite(origin)) and np.all(np.isfinite(tx)) and np.all(np.isfinite(ty))):
        raise ValueError("phi(0, 0) or its tangent vectors are undefined (NaN)")
    ez = _unit(np.cross(tx, ty))
    pts = C[valid(C)]
    chord = pts[-1] - pts[0]
    arc = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    ex = chord - (chord @ ez) * ez
    if np.linalg.norm(ex) < CHORD_DEGENERATE * arc:
        ex = tx - (tx @ ez) * ez
    ex = _unit(ex)
    ey = np.cross(ez, ex)
    return origin, np.array([ex, ey, ez])


def rigid_align(sample):
    """The sample moved rigidly into its canonical frame (see ``canonical_frame``).

    Rotation is proper, so parameter orientation is preserved: +Z is the side the normal
    phi_x x phi_y points to.

    Args:
        sample: SurfaceSample.

    Returns:
        A new SurfaceSample with positions (X - origin) Q^T (length units, NaN kept).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).

    Computed once per sample (the same aligned sample on every call).
    """
    if "aligned" not in sample.cache:
        origin, Q = canonical_frame(sample)
        sample.cache["aligned"] = sample.with_positions((sample.X - origin) @ Q.T)
    return sample.cache["aligned"]


def centreline_frames(sample):
    """Local orthonormal frames along the midvein.

    Tangents by second-order finite differences of the positions along x.

    Args:
        sample: SurfaceSample.

    Returns:
        (x, C, T, B, N): x (m,), positions C (m, 3), unit tangent T, unit lateral B (towards
        +y, in the tangent plane) and unit normal N = T x B, each (m, 3), for the rows where
        the midvein point is defined. With m < 3, T, B and N are NaN: the caller checks m.
    """
    x, C, Cy = centreline(sample)
    ok = valid(C) & valid(Cy)
    x, C, Cy = x[ok], C[ok], Cy[ok]
    if x.size < 3:
        nan = np.full((x.size, 3), np.nan)
        return x, C, nan, nan, nan
    T = _unit(np.gradient(C, x, axis=0, edge_order=2))
    N = _unit(np.cross(T, Cy))
    B = np.cross(N, T)
    return x, C, T, B, N
