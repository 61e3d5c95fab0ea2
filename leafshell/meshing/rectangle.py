"""Structured triangle meshes of rectangles with tagged edges, for benchmarks and tests."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from leafshell.runtime.compat import dolfinx

LEFT, RIGHT, BOTTOM, TOP = 1, 2, 3, 4


def rectangle(x0, x1, nx: int, ny: int, *, comm=MPI.COMM_WORLD, diagonal="crossed"):
    """Mesh of [x0[0], x1[0]] x [x0[1], x1[1]] with nx x ny cells of 2 (or 4, crossed) triangles.

    Ghost mode is shared_facet (needed by interior-facet integrals in parallel). Collective.

    Args:
        x0: (x, y) of the lower-left corner, lengths in any consistent unit (e.g. mm).
        x1: (x, y) of the upper-right corner; the caller checks x1 > x0 in both coordinates.
        nx: number of cells along x.
        ny: number of cells along y.
        comm: MPI communicator of the mesh.
        diagonal: name of a dolfinx.mesh.DiagonalType ('crossed', 'right', 'left', ...).

    Returns:
        (mesh, facet_tags), the edges tagged LEFT=1 (x = x0), RIGHT=2, BOTTOM=3 (y = y0), TOP=4.

    Raises:
        ValueError: nx or ny below 1.
        AttributeError: an unknown diagonal name.
    """
    if nx < 1 or ny < 1:
        raise ValueError(f"need at least one cell per direction, got {nx} x {ny}")
    diag = getattr(dolfinx.mesh.DiagonalType, diagonal)
    mesh = dolfinx.mesh.create_rectangle(
        comm, [np.asarray(x0, float), np.asarray(x1, float)], [nx, ny], dolfinx.mesh.CellType.triangle,
        ghost_mode=dolfinx.mesh.GhostMode.shared_facet, diagonal=diag)
    fdim = mesh.topology.dim - 1
    tol = 1e-10 * max(1.0, abs(x1[0] - x0[0]), abs(x1[1] - x0[1]))
    sides = [(LEFT, lambda x: np.abs(x[0] - x0[0]) < tol), (RIGHT, lambda x: np.abs(x[0] - x1[0]) < tol),
             (BOTTOM, lambda x: np.abs(x[1] - x0[1]) < tol), (TOP, lambda x: np.abs(x[1] - x1[1]) < tol)]
    facets, values = [], []
    for tag, marker in sides:
        f = dolfinx.mesh.locate_entities_boundary(mesh, fdim, marker)
        facets.append(f)
        values.append(np.full(len(f), tag, dtype=np.int32))
    facets = np.concatenate(facets)
    values = np.concatenate(values)
    order = np.argsort(facets, kind="stable")
    facets, values = facets[order], values[order]
    # corner facets can't be on two sides; keep unique
    facets, idx = np.unique(facets, return_index=True)
    tags = dolfinx.mesh.meshtags(mesh, fdim, facets.astype(np.int32), values[idx])
    return mesh, tags
