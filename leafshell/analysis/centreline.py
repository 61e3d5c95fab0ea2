"""Midvein curvature: least-squares circle fit and signed curvature profile."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .frame import rigid_align
from .sample import centreline, valid

#: a significant excursion of the signed profile exceeds this fraction of its max |kappa|
S_FRACTION = 0.3
#: the signed profile is inspected over this central fraction of the midvein length
S_CENTRAL = 0.8
#: a midvein with max |kappa| * length below this (rad) is straight to rounding error
STRAIGHT_TURNING = 1e-9
#: radius beyond this many data extents: treated as a straight line (kappa from the algebraic fit)
STRAIGHT_RADIUS = 1e6

_PRATT = np.array([[0, 0, 0, -2], [0, 1, 0, 0], [0, 0, 1, 0], [-2, 0, 0, 0]], dtype=float)


@dataclass
class CentrelineFit:
    """Midvein curvature of a sample.

    Attributes:
        kappa: curvature of the best-fit circle (1/length, >= 0; 0 for a straight midvein).
        radius: 1/kappa (length; inf if straight).
        rms_residual: RMS distance of the midvein points from that circle (length); large
            relative to the sagitta means "not an arc".
        signed_profile: signed curvature kappa(x) (1/length) at the parameter points ``x``,
            positive when bending towards +Z of the canonical frame.
        x: the parameter points of ``signed_profile`` (length).
        total_turning: integral of |kappa| ds (radians).
    """

    kappa: float
    radius: float
    rms_residual: float
    signed_profile: np.ndarray
    x: np.ndarray
    total_turning: float


def plane_coordinates(points):
    """2D coordinates (m, 2) of points (m, 3) projected on their best-fit plane.

    Axes: u along +X and v along +Z of the frame the points are in, as far as the plane
    allows (v is the projection of e_z, u the in-plane direction normal to it). For a
    nearly straight point set the plane is arbitrary; the caller gets curvatures ~ 0.

    Args:
        points: (m, 3) positions (length, any consistent unit).

    Returns:
        (m, 2) coordinates (u, v) in the plane, about the points' centroid (length).
    """
    c = points.mean(axis=0)
    _, _, Vt = np.linalg.svd(points - c)
    nrm = Vt[2]
    v = np.array([0.0, 0.0, 1.0]) - nrm[2] * nrm
    v = Vt[1] if np.linalg.norm(v) < 1e-8 else v / np.linalg.norm(v)
    u = np.cross(v, nrm)
    along = points[-1] - points[0]
    if u[0] < 0 or (u[0] == 0 and u @ along < 0):
        u = -u
    return np.column_stack([(points - c) @ u, (points - c) @ v])


def _pratt(Q):
    """Algebraic (Pratt) circle A z + B x + C y + D = 0, normalised B^2 + C^2 - 4AD = 1."""
    Z = np.column_stack([np.sum(Q**2, axis=1), Q[:, 0], Q[:, 1], np.ones(len(Q))])
    M = Z.T @ Z / len(Q)
    evals, evecs = np.linalg.eig(np.linalg.solve(_PRATT, M))
    evals, evecs = evals.real, evecs.real
    norms = np.einsum("ik,ij,jk->k", evecs, _PRATT, evecs)
    cand = np.flatnonzero(norms > 0)
    k = cand[np.argmin(evals[cand])]
    return evecs[:, k] / np.sqrt(norms[k])


def _gauss_newton(Q, centre, rho, iters=20):
    """Geometric circle fit refined from (centre, rho): minimises sum (|q - c| - rho)^2."""
    p = np.array([centre[0], centre[1], rho])
    for _ in range(iters):
        d = np.linalg.norm(Q - p[:2], axis=1)
        J = np.column_stack([-(Q - p[:2]) / d[:, None], -np.ones(len(Q))])
        step = np.linalg.lstsq(J, -(d - p[2]), rcond=None)[0]
        p = p + step
        if np.linalg.norm(step) < 1e-15 * (1 + abs(p[2])):
            break
    return p[:2], abs(p[2])


def fit_circle(Q):
    """Least-squares circle through 2D points Q (m, 2): (kappa, rms residual), length units.

    Pratt algebraic fit, then Gauss-Newton on the geometric distances. Needs m >= 3.

    Args:
        Q: (m, 2) points (length).

    Returns:
        (kappa, rms): the circle's curvature (1/length) and the RMS distance of the points
        from it (length). Beyond a radius of STRAIGHT_RADIUS data extents the points count as a
        line: kappa is the algebraic fit's, rms the distance from the best line. (0, 0) if all
        points coincide.
    """
    c = Q.mean(axis=0)
    s = np.sqrt(np.mean(np.sum((Q - c) ** 2, axis=1)))
    if s == 0:
        return 0.0, 0.0
    Qs = (Q - c) / s
    A, B, C, _ = _pratt(Qs)
    if 2 * abs(A) < 1 / STRAIGHT_RADIUS:
        _, sv, _ = np.linalg.svd(Qs - Qs.mean(axis=0))
        return 2 * abs(A) / s, s * sv[-1] / np.sqrt(len(Q))
    centre, rho = _gauss_newton(Qs, np.array([-B, -C]) / (2 * A), 1 / (2 * abs(A)))
    rms = np.sqrt(np.mean((np.linalg.norm(Qs - centre, axis=1) - rho) ** 2))
    return 1 / (rho * s), rms * s


def signed_profile(x, Q):
    """Signed curvature (m,) (1/length) and |dQ/dx| (m,) of the plane curve Q (m, 2) at x.

    Finite differences (second order) of the tangent angle: kappa = (d theta/dx)/(ds/dx).

    Args:
        x: (m,) increasing curve parameter (length), m >= 3.
        Q: (m, 2) points of the curve at x (length).

    Returns:
        (kappa, speed): signed curvature (1/length) and |dQ/dx| (dimensionless), each (m,).
    """
    dQ = np.gradient(Q, x, axis=0, edge_order=2)
    theta = np.unwrap(np.arctan2(dQ[:, 1], dQ[:, 0]))
    speed = np.linalg.norm(dQ, axis=1)
    return np.gradient(theta, x, edge_order=2) / speed, speed


def centreline_curvature(sample) -> CentrelineFit:
    """Midvein curvature kappa_x (circle fit) and signed profile kappa(x); see CentrelineFit.

    The caller must check ``rms_residual`` before reading kappa as the curvature of an arc
    (an S has a poor circle fit), and that the sample resolves the midvein (>= 5 points).

    Args:
        sample: SurfaceSample (any frame: it is aligned first).

    Returns:
        The CentrelineFit (units there).

    Raises:
        ValueError: phi(0, 0) or its tangents are undefined (see ``canonical_frame``).
    """
    x, C, _ = centreline(rigid_align(sample))
    ok = valid(C)
    x, C = x[ok], C[ok]
    Q = plane_coordinates(C)
    kappa, rms = fit_circle(Q)
    prof, speed = signed_profile(x, Q)
    f = np.abs(prof) * speed
    turning = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))
    radius = np.inf if kappa == 0 else 1 / kappa
    return CentrelineFit(float(kappa), float(radius), float(rms), prof, x, turning)


def curvature_sign_changes(fit: CentrelineFit, fraction=S_FRACTION, central=S_CENTRAL) -> int:
    """Number of sign changes between significant excursions of the signed profile.

    Only the central ``central`` fraction of the midvein is read (free ends have boundary
    layers); an excursion is significant when |kappa| > fraction * max |kappa| there.
    0 for a C (one sign), 1 for an S; 0 for a midvein straight to rounding error
    (max |kappa| * length < STRAIGHT_TURNING). Noise of the positions enters as noise/h^2,
    so the caller must rule out flat, noise-dominated samples first.

    Args:
        fit: CentrelineFit of the sample.
        fraction: significance threshold, a fraction of max |kappa|.
        central: fraction of the midvein length read, about its middle.

    Returns:
        The number of sign changes (an int).
    """
    x, k = fit.x, fit.signed_profile
    mid, half = (x[0] + x[-1]) / 2, central * (x[-1] - x[0]) / 2
    k = k[np.abs(x - mid) <= half]
    kmax = np.max(np.abs(k)) if k.size else 0.0
    if kmax * (x[-1] - x[0]) < STRAIGHT_TURNING:
        return 0
    signs = np.sign(k[np.abs(k) > fraction * kmax])
    return int(np.count_nonzero(np.diff(signs) != 0))
