"""Closed polylines (leaf outlines) in the parameter plane: checks and plane geometry.

Pure numpy, no gmsh and no dolfinx, so the checks run before any mesher starts.
A polygon is an (n, 2) float array of vertices (x, y) in order, without repeating the
first vertex at the end; lengths are in the caller's unit.
"""

from __future__ import annotations

import numpy as np


def as_polygon(points) -> np.ndarray:
    """Validate ``points`` as a simple closed polygon and return it as an (n, 2) float array.

    A repeated closing vertex is dropped. Raises ValueError for a wrong shape, fewer than
    3 distinct vertices, non-finite values, repeated consecutive vertices, zero area or
    self-intersection. The caller checks anything about position (e.g. containing the origin).

    Args:
        points: (n, 2) array-like of vertices (x, y) in order (any consistent length unit).

    Returns:
        The polygon, an (n, 2) float array.

    Raises:
        ValueError: for the reasons above.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"outline must be an (n, 2) array of points (x, y), got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("outline has non-finite coordinates")
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise ValueError(f"outline needs at least 3 distinct points, got {len(pts)}")
    scale = float(np.ptp(pts, axis=0).max())
    edge = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
    if np.any(edge <= 1e-12 * scale):
        i = int(np.argmin(edge))
        raise ValueError(f"outline has a zero-length edge between points {i} and {(i + 1) % len(pts)}")
    crossings = self_intersections(pts)
    if crossings:
        i, j = crossings[0]
        raise ValueError(f"outline self-intersects: edge {i} ({_edge_str(pts, i)}) meets edge {j} "
                         f"({_edge_str(pts, j)}); {len(crossings)} crossing pair(s) in all")
    if abs(signed_area(pts)) <= 1e-12 * scale**2:
        raise ValueError("outline encloses no area (all points on a line?)")
    return pts


def _edge_str(pts, i):
    a, b = pts[i], pts[(i + 1) % len(pts)]
    return f"({a[0]:g}, {a[1]:g})-({b[0]:g}, {b[1]:g})"


def signed_area(poly) -> float:
    """Shoelace area of a polygon: positive when counter-clockwise.

    Args:
        poly: (n, 2) array-like of vertices.

    Returns:
        The signed area (length squared).
    """
    p = np.asarray(poly, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def perimeter(poly) -> float:
    """Total edge length of a closed polygon.

    Args:
        poly: (n, 2) array-like of vertices.

    Returns:
        The perimeter (length).
    """
    p = np.asarray(poly, dtype=float)
    return float(np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1).sum())


def _orient(a, b, c):
    """Twice the signed area of triangles (a, b, c), broadcasting over leading axes."""
    return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])


def _on_segment(a, b, c, tol):
    """c (collinear with a-b) lies within the bounding box of segment a-b, to tol."""
    return ((np.minimum(a[..., 0], b[..., 0]) - tol <= c[..., 0]) & (c[..., 0] <= np.maximum(a[..., 0], b[..., 0]) + tol)
            & (np.minimum(a[..., 1], b[..., 1]) - tol <= c[..., 1]) & (c[..., 1] <= np.maximum(a[..., 1], b[..., 1]) + tol))


def segments_intersect(p1, p2, q1, q2, tol: float = 0.0):
    """True where closed segments p1-p2 and q1-q2 share a point (touching counts).

    Args:
        p1: first end of the segments p, an array of shape (..., 2).
        p2: second end of the segments p; all four ends broadcast together.
        q1: first end of the segments q.
        q2: second end of the segments q.
        tol: a length: a point closer than tol to the other segment's line counts as on it.

    Returns:
        Boolean array of the broadcast shape (without the last axis).
    """
    p1, p2, q1, q2 = (np.asarray(a, dtype=float) for a in (p1, p2, q1, q2))
    lp = np.linalg.norm(p2 - p1, axis=-1)
    lq = np.linalg.norm(q2 - q1, axis=-1)
    d1, d2 = _orient(q1, q2, p1) / lq, _orient(q1, q2, p2) / lq  # signed distances to line q
    d3, d4 = _orient(p1, p2, q1) / lp, _orient(p1, p2, q2) / lp  # signed distances to line p
    proper = (((d1 > tol) & (d2 < -tol)) | ((d1 < -tol) & (d2 > tol))) & \
             (((d3 > tol) & (d4 < -tol)) | ((d3 < -tol) & (d4 > tol)))
    touch = ((np.abs(d1) <= tol) & _on_segment(q1, q2, p1, tol)) | ((np.abs(d2) <= tol) & _on_segment(q1, q2, p2, tol)) \
        | ((np.abs(d3) <= tol) & _on_segment(p1, p2, q1, tol)) | ((np.abs(d4) <= tol) & _on_segment(p1, p2, q2, tol))
    return proper | touch


def self_intersections(poly) -> list[tuple[int, int]]:
    """Pairs (i, j), i < j, of polygon edges that intersect other than at a shared vertex.

    Edge i joins vertex i to vertex i+1 (cyclically). Adjacent edges may only share their
    common vertex; they are reported if they fold back onto each other. O(n^2) in time and
    memory, fine for outlines of a few thousand points.

    Args:
        poly: (n, 2) array-like of vertices.

    Returns:
        The list of pairs (empty for a simple polygon).
    """
    p = np.asarray(poly, dtype=float)
    n = len(p)
    a, b = p, np.roll(p, -1, axis=0)
    tol = 1e-12 * float(np.ptp(p, axis=0).max())
    i, j = np.triu_indices(n, k=1)
    hit = segments_intersect(a[i], b[i], a[j], b[j], tol)
    adjacent = (j == i + 1) | ((i == 0) & (j == n - 1))
    # neighbours always share a vertex; they only conflict if they fold back onto each other
    ia, ja = i[adjacent], j[adjacent]
    shared = np.where(ja == ia + 1, ja, ia)  # the common vertex
    u = p[(shared - 1) % n] - p[shared]
    v = p[(shared + 1) % n] - p[shared]
    cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    norms = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    hit[adjacent] = (np.abs(cross) <= 1e-12 * norms) & ((u * v).sum(axis=1) > 0)
    return [(int(x), int(y)) for x, y in zip(i[hit], j[hit])]


def contains_point(poly, point) -> bool:
    """True if ``point`` is strictly inside the polygon (points on the boundary are not).

    Args:
        poly: (n, 2) array-like of vertices.
        point: (x, y).

    Returns:
        A bool; a point within 1e-12 times the polygon's extent of an edge is on it (False).
    """
    p = np.asarray(poly, dtype=float)
    x, y = float(point[0]), float(point[1])
    a, b = p, np.roll(p, -1, axis=0)
    tol = 1e-12 * float(np.ptp(p, axis=0).max())
    q = np.array([x, y])
    if np.any(_orient_abs_small(a, b, q, tol) & _on_segment(a, b, np.broadcast_to(q, a.shape), tol)):
        return False
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(crosses & (xint > x)) % 2)


def _orient_abs_small(a, b, q, tol):
    """|distance of q from the line a-b| <= tol, edgewise."""
    length = np.linalg.norm(b - a, axis=1)
    return np.abs(_orient(a, b, np.broadcast_to(q, a.shape))) <= tol * length


def _line_hits(p, axis: int, value: float) -> np.ndarray:
    """Coordinates (along the other axis) where the polygon boundary meets the line x_axis = value."""
    a, b = p, np.roll(p, -1, axis=0)
    other = 1 - axis
    hits = [a[a[:, axis] == value, other]]
    span = (a[:, axis] - value) * (b[:, axis] - value) < 0
    t = (value - a[span, axis]) / (b[span, axis] - a[span, axis])
    hits.append(a[span, other] + t * (b[span, other] - a[span, other]))
    return np.concatenate(hits)


def chord_through(poly, axis: int, point) -> tuple[float, float]:
    """The interval of the line through ``point`` along ``axis`` (0: x, 1: y) inside the polygon.

    Args:
        poly: (n, 2) array-like of vertices.
        axis: direction of the line, 0 (x) or 1 (y).
        point: (x, y), strictly inside the polygon.

    Returns:
        (lo, hi): the coordinates along ``axis`` of the nearest boundary crossings on either
        side of ``point``.

    Raises:
        ValueError: ``point`` is not strictly inside.
    """
    p = np.asarray(poly, dtype=float)
    if not contains_point(p, point):
        raise ValueError(f"point {tuple(point)} is not strictly inside the outline")
    line_axis = 1 - axis  # the line is {coordinate[line_axis] = point[line_axis]}
    hits = _line_hits(p, line_axis, float(point[line_axis]))
    c = float(point[axis])
    return float(hits[hits < c].max()), float(hits[hits > c].min())


def ovate_outline(W: float, L: float, n: int = 64) -> np.ndarray:
    """An ovate leaf outline: rounded base at x = -L/2, pointed tip at x = +L/2, width W.

    Half-width w(s) = (W/2) * sqrt(s) (1 - s) / max, s = (x + L/2) / L, widest at s = 1/3.

    Args:
        W: width (any consistent unit, e.g. mm).
        L: length (same unit).
        n: number of edges along each side (vertices clustered at base and tip).

    Returns:
        A counter-clockwise (2n, 2) polygon with the base (-L/2, 0) and tip (L/2, 0) as vertices.
    """
    s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n + 1))  # clustered at base and tip
    peak = np.sqrt(1 / 3) * (2 / 3)
    w = 0.5 * W * np.sqrt(s) * (1 - s) / peak
    x = -0.5 * L + L * s
    lower = np.column_stack([x, -w])  # base -> tip
    upper = np.column_stack([x[-2:0:-1], w[-2:0:-1]])  # tip -> base, ends excluded
    return np.vstack([lower, upper])
