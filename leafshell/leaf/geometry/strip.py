"""The midvein strip |y| < R(x) and its guide lines y = c R(x) as polygons (numpy only, no gmsh)."""

from __future__ import annotations

import numpy as np

from leafshell.leaf.geometry.spec import TIP_FLOOR, LeafSpec


def band_polygon(spec: LeafSpec, margin: float) -> np.ndarray:
    """Counter-clockwise polygon of the strip |y| < R(x), reaching ``margin`` beyond the domain's box.

    At an end where R is 0 the strip ends in that point instead.
    """
    lo, hi = _domain_box(spec)
    left, right = float(lo[0]) - margin, float(hi[0]) + margin
    ra, rb, xa, xb = spec.R_base, spec.R_tip, spec.x_base, spec.x_tip
    base_lower = [(left, -ra), (xa, -ra)] if ra > 0 else [(xa, 0.0)]
    tip_lower = [(xb, -rb), (right, -rb)] if rb > 0 else [(xb, 0.0)]
    tip_upper = [(right, rb), (xb, rb)] if rb > 0 else []
    base_upper = [(xa, ra), (left, ra)] if ra > 0 else []
    return _drop_collinear(np.array(base_lower + tip_lower + tip_upper + base_upper, dtype=float))


def _drop_collinear(ring: np.ndarray) -> np.ndarray:
    """Remove vertices of a closed polygon that lie on the segment between their neighbours."""
    prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
    u, v = prev - ring, nxt - ring
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    straight = (np.abs(cross) <= 1e-14 * np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)) \
        & ((u * v).sum(axis=1) < 0)
    return ring[~straight]


def _domain_box(spec: LeafSpec):
    if spec.outline is not None:
        return spec.outline.min(axis=0), spec.outline.max(axis=0)
    half = np.array([0.5 * spec.L, 0.5 * spec.W])
    return -half, half


def guide_polylines(spec: LeafSpec, margin: float) -> list[np.ndarray]:
    """The guide lines y = c_k R(x), c_k = -1 + 2k/vein_layers (k = 1 .. vein_layers-1), as polylines.

    They span the strip polygon's x-range, but only where R(x) >= TIP_FLOOR * R_max.
    """
    lo, hi = _domain_box(spec)
    x0, x1 = float(lo[0]) - margin, float(hi[0]) + margin
    r_min = TIP_FLOOR * spec.R_max
    xs = [x0, spec.x_base, spec.x_tip, x1]
    if spec.tapered:
        slope = (spec.R_tip - spec.R_base) / (spec.x_tip - spec.x_base)
        if spec.R_base < r_min:
            x0 = spec.x_base + (r_min - spec.R_base) / slope
        if spec.R_tip < r_min:
            x1 = spec.x_base + (r_min - spec.R_base) / slope
        xs = [x0, x1] + [x for x in (spec.x_base, spec.x_tip) if x0 < x < x1]
    xs = np.unique(xs)
    lines = []
    for k in range(1, spec.vein_layers):
        c = -1.0 + 2.0 * k / spec.vein_layers
        lines.append(_drop_collinear_open(np.column_stack([xs, c * spec.radius(xs)])))
    return lines


def _drop_collinear_open(line: np.ndarray) -> np.ndarray:
    """An open polyline without the interior vertices that lie on a straight continuation."""
    if len(line) < 3:
        return line
    keep = [True] + [not _straight(line[i - 1], line[i], line[i + 1]) for i in range(1, len(line) - 1)] + [True]
    return line[np.array(keep)]


def _straight(a, b, c) -> bool:
    u, v = a - b, c - b
    return bool(abs(u[0] * v[1] - u[1] * v[0]) <= 1e-14 * np.linalg.norm(u) * np.linalg.norm(v) and u @ v < 0)
