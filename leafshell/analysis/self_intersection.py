"""Does a sampled deformed surface pass through itself? Pure numpy, bounded cost.

The valid grid quads of a :class:`SurfaceSample` are split into two triangles each (a
triangle with a NaN corner is dropped). Triangle pairs whose bounding boxes meet in a
uniform spatial hash (cell = the median triangle size) are candidates; pairs of quads
within ``skip`` grid cells of each other (Chebyshev distance of quad indices, so vertex- and
edge-sharing neighbours always) are excluded; the rest are tested exactly, edge by edge
against the other triangle (Moller-Trumbore, vectorised).

Why exclude more than the topological neighbours: for a smooth immersed surface the two
points of a crossing are at least about pi * r_min apart in arclength (the sheet must turn
by pi to come back, r_min the smallest radius of curvature), so with a resolved curvature
they are many cells apart, and nearby triangles of a strongly curved but sampled-resolved
surface never cross. A crossing hidden by the exclusion would need the surface to turn by
about pi within ``skip`` + 1 cells, i.e. an unresolved fold, which ``max_turn`` flags.

Limits (sampling resolution): a pass-through shallower than the chord sag (~ h**2 / 8r for
cell size h), or narrower than about a cell, can be missed or invented; coincident or
touching sheets (contact, a pure cylinder rolled past a full turn) are reported or not
depending on the sampling; coplanar triangle pairs are not counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .sample import valid

_CHUNK = 200_000  # pairs tested exactly at once (bounds the memory)


@dataclass(frozen=True)
class SelfIntersection:
    """Result of :func:`self_intersection`.

    Attributes:
        intersects: whether any two non-neighbouring triangles cross.
        n_crossing: number of crossing triangle pairs (grows like crossing-curve length / h).
        where: (m, 2, 2) parameter coordinates (x, y) (length) of one crossing point on each of
            the two sheets (in no particular order), for m = min(n_crossing, max_report) pairs.
        points: (m, 3) the crossing points in space (length).
        n_triangles: triangles of the valid quads.
        candidates: triangle pairs sharing a hash cell (the work of the search; a few tens
            per triangle on a smooth surface, bounded by ``max_pairs``).
        pairs_tested: pairs tested exactly: boxes overlapping, quads more than ``skip`` apart.
        max_turn: largest angle between normals of edge-adjacent triangles (radians); the
            caller must check it is well below pi / (2 (skip + 1)) for the result to be trusted.
    """

    intersects: bool
    n_crossing: int
    where: np.ndarray
    points: np.ndarray
    n_triangles: int
    candidates: int
    pairs_tested: int
    max_turn: float


def _triangles(sample):
    """Triangle vertex positions (n, 3, 3), parameter coordinates (n, 3, 2), quad indices
    (n, 2), and normals per quad and half (nx-1, ny-1, 2, 3) (NaN where dropped)."""
    X = sample.X
    xx, yy = np.meshgrid(sample.x, sample.y, indexing="ij")
    U = np.stack([xx, yy], axis=-1)
    corner = lambda A, di, dj: A[di:A.shape[0] - 1 + di, dj:A.shape[1] - 1 + dj]  # noqa: E731
    halves = [((0, 0), (1, 0), (1, 1)), ((0, 0), (1, 1), (0, 1))]
    P = np.stack([np.stack([corner(X, *c) for c in h], axis=2) for h in halves], axis=2)
    Q = np.stack([np.stack([corner(U, *c) for c in h], axis=2) for h in halves], axis=2)
    n = np.cross(P[..., 1, :] - P[..., 0, :], P[..., 2, :] - P[..., 0, :])
    with np.errstate(invalid="ignore", divide="ignore"):
        n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    ok = valid(P).all(axis=-1)
    qi, qj = np.meshgrid(np.arange(X.shape[0] - 1), np.arange(X.shape[1] - 1), indexing="ij")
    quad = np.broadcast_to(np.stack([qi, qj], axis=-1)[:, :, None], ok.shape + (2,))
    return P[ok], Q[ok], quad[ok], np.where(ok[..., None], n, np.nan)


def _max_turn(n):
    """Largest angle (rad) between normals of edge-adjacent triangles; 0 if none."""
    t0, t1 = n[:, :, 0], n[:, :, 1]
    dots = [np.sum(t0 * t1, -1), np.sum(t0[:, 1:] * t1[:, :-1], -1), np.sum(t0[:-1] * t1[1:], -1)]
    d = np.concatenate([a.ravel() for a in dots])
    d = d[np.isfinite(d)]
    return float(np.arccos(np.clip(d.min(), -1.0, 1.0))) if d.size else 0.0


def _candidates(lo, hi, quad, skip, max_pairs):
    """Pairs (i, j) of boxes [lo, hi] (n, 3) that overlap, of quads more than ``skip`` cells
    apart, each once; and the number of pairs sharing a hash cell (the work)."""
    size = np.median((hi - lo).max(axis=1))
    if not size > 0:
        size = max(float((hi - lo).max()), 1.0)
    origin = lo.min(axis=0)
    ilo = np.floor((lo - origin) / size).astype(np.int64)
    span = np.floor((hi - origin) / size).astype(np.int64) - ilo + 1
    dims = (ilo + span).max(axis=0)
    count = span.prod(axis=1)
    tri = np.repeat(np.arange(len(lo)), count)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    s = span[tri]
    c = ilo[tri] + np.stack([k % s[:, 0], (k // s[:, 0]) % s[:, 1], k // (s[:, 0] * s[:, 1])], axis=1)
    key = (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]
    order = np.argsort(key, kind="stable")
    key, tri, c = key[order], tri[order], c[order]
    partners = np.searchsorted(key, key, side="right") - np.arange(key.size) - 1
    n_cand = int(partners.sum())
    if n_cand > max_pairs:
        raise ValueError(f"{n_cand} candidate pairs exceed max_pairs = {max_pairs}")
    a = np.repeat(np.arange(key.size), partners)
    b = a + 1 + np.arange(a.size) - np.repeat(np.cumsum(partners) - partners, partners)
    far = np.abs(quad[tri[a]] - quad[tri[b]]).max(axis=1) > skip
    a, b = a[far], b[far]
    i, j = tri[a], tri[b]
    meet = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
    a, i, j = a[meet], i[meet], j[meet]
    # each overlapping pair once: in the cell of the lower corner of the boxes' intersection
    ref = np.floor((np.maximum(lo[i], lo[j]) - origin) / size).astype(np.int64)
    once = np.all(ref == c[a], axis=1)
    return np.minimum(i, j)[once], np.maximum(i, j)[once], n_cand


def _segment_hits(p0, p1, T):
    """Closed segments p0-p1 (m, 3) against triangles T (m, 3, 3): hit (m,), t, u, v."""
    e1, e2, d = T[:, 1] - T[:, 0], T[:, 2] - T[:, 0], p1 - p0
    pv = np.cross(d, e2)
    det = np.sum(e1 * pv, -1)
    scale = np.linalg.norm(e1, axis=-1) * np.linalg.norm(e2, axis=-1) * np.linalg.norm(d, axis=-1)
    ok = np.abs(det) > 1e-12 * scale
    inv = np.where(ok, 1.0, 0.0) / np.where(ok, det, 1.0)
    tv = p0 - T[:, 0]
    qv = np.cross(tv, e1)
    u, v, t = np.sum(tv * pv, -1) * inv, np.sum(d * qv, -1) * inv, np.sum(e2 * qv, -1) * inv
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1), t, u, v


def _crossings(P, Q, i, j):
    """Crossing pairs among (i, j): mask (m,), parameter points (m, 2, 2), points (m, 3)."""
    hit = np.zeros(i.size, bool)
    where, points = np.full((i.size, 2, 2), np.nan), np.full((i.size, 3), np.nan)
    for a, b, s in ((i, j, 0), (j, i, 1)):  # edges of a against triangle b
        for k in range(3):
            h, t, u, v = _segment_hits(P[a, k], P[a, (k + 1) % 3], P[b])
            new = h & ~hit
            qa = Q[a[new], k] + t[new, None] * (Q[a[new], (k + 1) % 3] - Q[a[new], k])
            qb = Q[b[new], 0] + u[new, None] * (Q[b[new], 1] - Q[b[new], 0]) + v[new, None] * (Q[b[new], 2] - Q[b[new], 0])
            where[new, s], where[new, 1 - s] = qa, qb
            points[new] = P[a[new], k] + t[new, None] * (P[a[new], (k + 1) % 3] - P[a[new], k])
            hit |= h
    return hit, where[hit], points[hit]


def self_intersection(sample, skip=2, max_report=100, max_pairs=None) -> SelfIntersection:
    """Whether the sampled surface passes through itself (see the module notes for limits).

    Args:
        sample: SurfaceSample (positions NaN outside the domain).
        skip: quads within this many grid cells of each other (Chebyshev distance of quad
            indices) are not tested; >= 1 (1 excludes only vertex- and edge-sharing neighbours).
        max_report: at most this many crossings are returned in ``where`` and ``points``.
        max_pairs: bound on the hash's candidate pairs (default 200 per triangle + 10**5).

    Returns:
        SelfIntersection.

    Raises:
        ValueError: skip < 1, or more candidate pairs than ``max_pairs`` (a crumpled or
            collapsed surface, for which the hash gives no bounded cost).
    """
    if skip < 1:
        raise ValueError("skip must be >= 1")
    P, Q, quad, normals = _triangles(sample)
    n = len(P)
    max_pairs = 200 * n + 10**5 if max_pairs is None else max_pairs
    if n:
        i, j, n_cand = _candidates(P.min(axis=1), P.max(axis=1), quad, skip, max_pairs)
    else:
        i, j, n_cand = np.zeros(0, int), np.zeros(0, int), 0
    found, where, points = 0, [], []
    for s in range(0, i.size, _CHUNK):
        hit, w, p = _crossings(P, Q, i[s:s + _CHUNK], j[s:s + _CHUNK])
        found += int(hit.sum())
        where.append(w[:max(max_report - sum(len(x) for x in where), 0)])
        points.append(p[:len(where[-1])])
    where = np.concatenate(where) if where else np.zeros((0, 2, 2))
    points = np.concatenate(points) if points else np.zeros((0, 3))
    return SelfIntersection(found > 0, found, where, points, n, n_cand, int(i.size), _max_turn(normals))
