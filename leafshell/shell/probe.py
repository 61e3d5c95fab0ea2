"""Point values of fields and expressions, gathered so that every rank gets them."""

from __future__ import annotations

import numpy as np

from leafshell.runtime.compat import dolfinx, expression


def evaluate(u, points, *, outside="raise") -> np.ndarray:
    """Values of Function ``u`` at parameter points, on every rank. Collective.

    Each point is evaluated on the rank that owns a cell containing it and the values are
    summed over ranks (a point on a boundary between ranks' cells gives the mean).

    Args:
        u: a dolfinx Function (scalar or vector valued) on a 2D parameter mesh.
        points: (n, 2) parameter coordinates, in the mesh's length unit (the same on every rank).
        outside: 'raise' (ValueError for points outside the mesh) or 'nan' (NaN rows for them).

    Returns:
        (n, value_size) float array of the values, the same on every rank.

    Raises:
        ValueError: a point outside the mesh with outside='raise'.
    """
    mesh = u.function_space.mesh
    pts = np.zeros((len(points), 3))
    pts[:, : np.shape(points)[1]] = points
    tree = dolfinx.geometry.bb_tree(mesh, mesh.topology.dim)
    cand = dolfinx.geometry.compute_collisions_points(tree, pts)
    hits = dolfinx.geometry.compute_colliding_cells(mesh, cand, pts)
    size = int(np.prod(u.ufl_shape)) if u.ufl_shape else 1
    local = np.zeros((len(pts), size))
    found = np.zeros(len(pts), dtype=np.int32)
    n_owned = mesh.topology.index_map(mesh.topology.dim).size_local
    idx, cells = [], []
    for i in range(len(pts)):
        owned = [c for c in hits.links(i) if c < n_owned]
        if owned:
            idx.append(i)
            cells.append(owned[0])
    if idx:
        local[idx] = np.asarray(u.eval(pts[idx], np.asarray(cells, dtype=np.int32))).reshape(len(idx), size)
        found[idx] = 1
    count = mesh.comm.allreduce(found)
    if np.any(count == 0) and outside == "raise":
        raise ValueError(f"points outside the mesh: {np.asarray(points)[count == 0][:5].tolist()}")
    total = mesh.comm.allreduce(local)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = total / count[:, None]
    out[count == 0] = np.nan
    return out


def interpolate_vector(expr, mesh, degree=2, name="u"):
    """Interpolate a UFL 3-vector expression into a P``degree`` vector Function. Collective.

    Args:
        expr: UFL expression of shape (3,) on ``mesh`` (e.g. a shell's displacement ``u``).
        mesh: the dolfinx mesh.
        degree: Lagrange degree of the target space.
        name: the Function's name (what ParaView shows).

    Returns:
        The dolfinx Function in a ("Lagrange", degree, (3,)) space.
    """
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (3,)))
    f = dolfinx.fem.Function(V, name=name)
    f.interpolate(expression(expr, V))
    return f
