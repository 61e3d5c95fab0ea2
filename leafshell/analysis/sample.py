"""The sampled deformed surface, and look-ups along the lines of its parameter grid."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import polynomial as P


@dataclass
class SurfaceSample:
    """Deformed mid-surface phi(x, y) = (X, Y, Z) sampled on a structured parameter grid.

    The midvein line y = 0 and the mid-length x = 0 need not be grid lines: values there
    are interpolated. Lengths in any consistent unit (e.g. mm).

    Args:
        x: (nx,) increasing parameter coordinates along the midvein (length), nx >= 5.
        y: (ny,) increasing parameter coordinates across, symmetric about 0 (length), ny >= 5.
        X: (nx, ny, 3) deformed positions phi(x_i, y_j) (length); NaN outside the domain.
        W: lamina width, across the midvein (length).
        L: lamina length, along the midvein (length).
        R: midvein half-width (length).

    Raises:
        ValueError: inconsistent shapes, fewer than 5 points in x or y, x or y not strictly
            increasing, a non-symmetric y, or not W > 0, L > 0 and 0 <= R < W/2.
    """

    x: np.ndarray
    y: np.ndarray
    X: np.ndarray
    W: float
    L: float
    R: float
    #: derived curves and frames computed once per sample (the sample is never changed in place)
    cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.x = np.asarray(self.x, dtype=float)
        self.y = np.asarray(self.y, dtype=float)
        self.X = np.asarray(self.X, dtype=float)
        nx, ny = self.x.size, self.y.size
        if self.X.shape != (nx, ny, 3):
            raise ValueError(f"X has shape {self.X.shape}, expected {(nx, ny, 3)}")
        if nx < 5 or ny < 5:
            raise ValueError("need at least 5 grid points in x and in y")
        if np.any(np.diff(self.x) <= 0) or np.any(np.diff(self.y) <= 0):
            raise ValueError("x and y must be strictly increasing")
        if not np.allclose(self.y, -self.y[::-1], rtol=0, atol=1e-9 * self.W):
            raise ValueError("y must be symmetric about 0")
        if not (self.W > 0 and self.L > 0 and 0 <= self.R < self.W / 2):
            raise ValueError("need W > 0, L > 0 and 0 <= R < W/2")

    def with_positions(self, X) -> "SurfaceSample":
        """The same grid and geometry with new positions.

        Args:
            X: (nx, ny, 3) positions (length).

        Returns:
            A new SurfaceSample (checked as on construction).
        """
        return SurfaceSample(self.x, self.y, X, self.W, self.L, self.R)


def valid(points) -> np.ndarray:
    """Mask of the finite points of an (..., 3) array.

    Args:
        points: array (..., 3).

    Returns:
        Boolean array (...), True where all three coordinates are finite.
    """
    return np.isfinite(points).all(axis=-1)


def interp_at(t, points, t0, deriv=False):
    """Point (3,) at t0, and with ``deriv`` also d/dt (3,), of a sampled curve.

    ``points`` (n, 3) are given at the increasing ``t`` (n,); NaN rows are skipped.
    Local Lagrange interpolation through the 5 (t0 on a node) or 4 nearest valid
    nodes, one-sided near the ends.

    Args:
        t: (n,) increasing curve parameter.
        points: (n, 3) points at t.
        t0: where to interpolate.
        deriv: also return the derivative.

    Returns:
        The point (3,), or (point, derivative) with ``deriv``; NaN if fewer than 2 valid nodes.
    """
    t = np.asarray(t, dtype=float)
    idx = np.flatnonzero(valid(points))
    nan = np.full(3, np.nan)
    if idx.size < 2:
        return (nan, nan) if deriv else nan
    dist = np.abs(t[idx] - t0)
    h = np.min(np.diff(t))
    on_node = dist.min() <= 1e-10 * h
    k = min(5 if on_node else 4, idx.size)
    near = idx[np.argsort(dist, kind="stable")[:k]]
    coef = P.polyfit((t[near] - t0) / h, points[near], k - 1)
    value = points[idx[np.argmin(dist)]] if on_node else coef[0]
    return (value, coef[1] / h) if deriv else value


def centreline(sample):
    """Midvein line y = 0.

    Args:
        sample: SurfaceSample.

    Returns:
        (x (nx,), positions (nx, 3), d phi/dy (nx, 3)); NaN where undefined. Computed once
        per sample: the caller must not change the arrays.
    """
    if "centreline" in sample.cache:
        return sample.cache["centreline"]
    C = np.full((sample.x.size, 3), np.nan)
    Cy = np.full_like(C, np.nan)
    for i in range(sample.x.size):
        C[i], Cy[i] = interp_at(sample.y, sample.X[i], 0.0, deriv=True)
    for a in (C, Cy):
        a.flags.writeable = False
    sample.cache["centreline"] = (sample.x, C, Cy)
    return sample.x, C, Cy


def mid_section(sample):
    """Cross-section at mid-length x = 0.

    Args:
        sample: SurfaceSample.

    Returns:
        (y (ny,), positions (ny, 3)); NaN where undefined.
    """
    S = np.array([interp_at(sample.x, sample.X[:, j], 0.0) for j in range(sample.y.size)])
    return sample.y, S


def edge_nodes(sample, side=+1):
    """Outermost valid node of each grid row on the side y*side > 0.

    On a rectangle this is the free edge y = side*W/2; on other domains the caller must check
    that the grid resolves the boundary (the edge is then a staircase).

    Args:
        sample: SurfaceSample.
        side: +1 or -1.

    Returns:
        (x (m,), y_edge (m,), positions (m, 3), d phi/dy there (m, 3)) for the m rows with at
        least 2 valid nodes on that side.

    Raises:
        ValueError: ``side`` not +1 or -1.
    """
    if side not in (+1, -1):
        raise ValueError("side must be +1 or -1")
    xs, ys, E, Ey = [], [], [], []
    for i, xi in enumerate(sample.x):
        ok = np.flatnonzero(valid(sample.X[i]))
        ok = ok[sample.y[ok] * side > 0]
        if ok.size < 2:
            continue
        j = ok[-1] if side > 0 else ok[0]
        xs.append(xi)
        ys.append(sample.y[j])
        E.append(sample.X[i, j])
        Ey.append(interp_at(sample.y, sample.X[i], sample.y[j], deriv=True)[1])
    return np.array(xs), np.array(ys), np.array(E).reshape(-1, 3), np.array(Ey).reshape(-1, 3)
