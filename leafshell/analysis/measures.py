"""Shape measures of a sampled leaf, each in the canonical frame of ``rigid_align``.

All functions take a SurfaceSample and return plain numbers or arrays, so the FEM side
only has to sample the deformed surface on a structured parameter grid.
"""

from __future__ import annotations

import numpy as np

from .centreline import (S_CENTRAL, S_FRACTION, CentrelineFit, centreline_curvature,
                         curvature_sign_changes)
from .frame import rigid_align
from .sample import SurfaceSample, edge_nodes, mid_section, valid
from .waviness import Waviness, edge_waviness

__all__ = [
    "SurfaceSample", "CentrelineFit", "Waviness", "rigid_align", "w_max_cross_section",
    "w_max_overall", "centreline_curvature", "curvature_sign_changes", "edge_profile",
    "fold_angle", "curl_angle", "edge_waviness", "measure_all",
]


def w_max_cross_section(sample) -> float:
    """The paper's w_max (length): max_j Z(0, y_j) - min_j Z(0, y_j) at mid-length x = 0.

    The midvein point phi(0, 0) (Z = 0 in the canonical frame) is included, also when
    y = 0 is not a grid line. Zero for a curl whose cross-section stays straight; the
    caller divides by W and must check that the grid resolves the cross-section.

    Args:
        sample: SurfaceSample.

    Returns:
        w_max (length).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    _, S = mid_section(rigid_align(sample))
    Z = np.append(S[valid(S), 2], 0.0)
    return float(Z.max() - Z.min())


def w_max_overall(sample) -> float:
    """Range of Z over the whole sampled surface and phi(0, 0); the flatness measure.

    Args:
        sample: SurfaceSample.

    Returns:
        max Z - min Z in the canonical frame (length).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    Z = np.append(rigid_align(sample).X[..., 2].ravel(), 0.0)
    return float(np.nanmax(Z) - np.nanmin(Z))


def edge_profile(sample, side=+1):
    """(x, Z) of the edge y = side*W/2 in the canonical frame (parameter x, length units).

    For plotting (paper Fig. 4B). On non-rectangular domains the edge is the outermost
    sample of each grid row, so the caller must check that the grid resolves the boundary.

    Args:
        sample: SurfaceSample.
        side: +1 or -1.

    Returns:
        (x, Z), arrays (m,) over the grid rows that reach the edge.

    Raises:
        ValueError: ``side`` not +1 or -1, or an undefined frame (see ``canonical_frame``).
    """
    x, _, E, _ = edge_nodes(rigid_align(sample), side)
    return x, E[:, 2]


def _half_direction(points):
    """Unit direction (2,) of the total-least-squares line through points (m, 2), oriented
    from the first point towards the last."""
    d = np.linalg.svd(points - points.mean(axis=0))[2][0]
    return d if d @ (points[-1] - points[0]) >= 0 else -d


def fold_angle(sample) -> float:
    """Fold angle (radians, in [0, pi]) between the two lamina halves at mid-length.

    Lines are fitted (total least squares, so any inclination is fine) to the cross-section
    points (Y, Z) at x = 0 with R < y <= W/2 and with -W/2 <= y < -R; the result is pi minus
    the angle between the two outward half-lines: 0 flat, 2*beta for a V whose halves rise
    at beta, pi closed shut. The caller must check that >= 2 grid columns lie in each
    lamina half (NaN otherwise) and that the halves are roughly straight.

    Args:
        sample: SurfaceSample.

    Returns:
        The angle (rad), or NaN.

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    y, S = mid_section(rigid_align(sample))
    YZ = S[:, 1:]
    ok = valid(S)
    right = YZ[ok & (y > sample.R)]
    left = YZ[ok & (y < -sample.R)][::-1]
    if len(right) < 2 or len(left) < 2:
        return float("nan")
    d1, d2 = _half_direction(right), _half_direction(left)
    between = np.arctan2(abs(d1[0] * d2[1] - d1[1] * d2[0]), d1 @ d2)
    return float(np.pi - between)


def curl_angle(sample) -> float:
    """Curl angle (radians, >= 0): how far the midvein turns, the angle ``classify`` weighs a fold against.

    The midvein y = 0 (interpolated across the grid) is projected on its best-fit plane and
    its signed curvature kappa(x) taken by second-order finite differences of the tangent
    angle; the curl angle is the integral of |kappa| ds over the sampled midvein
    (trapezoidal rule), i.e. CentrelineFit.total_turning: k L for a circular arc of
    curvature k and length L (2 pi closes a ring), 0 for a straight midvein, and the sum of
    both lobes' turning for an S. Turning out of the best-fit plane (a twisted midvein) is
    not counted. The caller must check that the grid resolves the midvein (>= 5 points).

    Args:
        sample: SurfaceSample.

    Returns:
        The angle (rad).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    return centreline_curvature(sample).total_turning


def measure_all(sample, s_fraction=S_FRACTION, s_central=S_CENTRAL) -> dict:
    """All shape measures as a flat dict of floats (lengths in the sample's units).

    Keys: w_max_over_W (cross-section w_max / W), w_max_overall (length), kappa_x
    (1/length), kappa_rms_residual (length), fold_angle (rad), n_waves, wavelength
    (length), wave_amplitude (length; the edge with the larger wave amplitude),
    curvature_sign_changes (with ``s_fraction``/``s_central``, see
    ``curvature_sign_changes``), curl_angle (rad, see ``curl_angle``), and W, L.

    Args:
        sample: SurfaceSample.
        s_fraction: ``fraction`` threshold of ``curvature_sign_changes`` (dimensionless).
        s_central: ``central`` fraction of the midvein for ``curvature_sign_changes``.

    Returns:
        The dict of the keys above.

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    aligned = rigid_align(sample)
    fit = centreline_curvature(aligned)
    waves = max((edge_waviness(aligned, s) for s in (+1, -1)),
                key=lambda w: -np.inf if np.isnan(w.amplitude) else w.amplitude)
    return {
        "w_max_over_W": w_max_cross_section(aligned) / sample.W,
        "w_max_overall": w_max_overall(aligned),
        "kappa_x": fit.kappa,
        "kappa_rms_residual": fit.rms_residual,
        "fold_angle": fold_angle(aligned),
        "n_waves": waves.n_waves,
        "wavelength": waves.wavelength,
        "wave_amplitude": waves.amplitude,
        "curvature_sign_changes": curvature_sign_changes(fit, s_fraction, s_central),
        "curl_angle": fit.total_turning,
        "W": float(sample.W),
        "L": float(sample.L),
    }
