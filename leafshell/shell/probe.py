"""Point values of fields and expressions, gathered so that every rank gets them."""

from __future__ import annotations

import numpy as np

from leafshell.runtime.compat import dolfinx, expression


def evaluate(u, points, *, outside="raise") -> np.ndarray:
    """Values of Function ``u`` at parameter points (n, 2) -> (n, value_size), on every rank.

    Points outside the mesh raise ValueError (outside='raise') or give NaN (outside='nan').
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
    """Interpolate a UFL 3-vector expression into a P``degree`` vector Function."""
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (3,)))
    f = dolfinx.fem.Function(V, name=name)
    f.interpolate(expression(expr, V))
    return f
