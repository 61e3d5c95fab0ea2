"""Where a rod lies on a shell's parameter mesh: a straight line y = y0 made of mesh edges.

Found from the mesh's geometry alone (the same on any number of ranks): the rod's edges are
the facets with both vertices on y = y0; its ends are the line's extreme vertices; every other
line vertex is an interior vertex, where the rod's tangent may kink between the two line
edges (a C0 space). The fan of a line vertex on one side of the line is the chain of cells
around it from one line edge to the other; its facets (the fan facets) carry the rod's
vertex terms. Those terms need a line cell (a cell with a line edge) on every fan facet, i.e.
at most three cells per side at each interior vertex: :func:`find_rod_line` checks it (a
structured layer with one diagonal direction along the line has exactly three).

Facet tags ROD_LINE (the line's edges) and ROD_FAN (the fan facets) are added to the
shell's own facet tags, whose values must not use them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

from leafshell.runtime.compat import dolfinx
from leafshell.shell import fields

ROD_LINE, ROD_FAN = 11, 12


@dataclass
class RodLine:
    """The rod's line on a mesh: merged facet tags and the fields the rod's forms use.

    facet_tags: the shell's facet tags plus ROD_LINE and ROD_FAN; x_range: (x_start, x_end) of
    the line (parameter units); y0: its ordinate; interior: P1 Function, 1 at interior line
    vertices, 0 elsewhere; line_cell: DG0, 1 on cells with a line edge; edge_length: DG0, the
    parameter length of that edge (0 elsewhere); num_edges, num_fan_facets: global counts.
    """

    facet_tags: object
    x_range: tuple
    y0: float
    interior: object
    line_cell: object
    edge_length: object
    num_edges: int
    num_fan_facets: int

    def vertex_indicator(self, mesh, point):
        """P1 Function, 1 at the line vertex nearest to ``point`` = (x, y0), 0 at every other vertex."""
        V = self.interior.function_space
        xs = V.tabulate_dof_coordinates()[:, :2]
        d = np.hypot(xs[:, 0] - point[0], xs[:, 1] - point[1]) if len(xs) else np.array([np.inf])
        best = mesh.comm.allreduce(float(d.min()), op=MPI.MIN)
        f = dolfinx.fem.Function(V)
        f.x.array[:] = (d <= best * (1 + 1e-12) + _tol(mesh)).astype(float)
        return f


def _tol(mesh) -> float:
    x = mesh.geometry.x
    local = float(np.max(np.abs(x))) if x.size else 0.0
    return 1e-10 * max(1.0, mesh.comm.allreduce(local, op=MPI.MAX))


def _vertex_coordinates(mesh):
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(0, tdim)
    imap = mesh.topology.index_map(0)
    n = imap.size_local + imap.num_ghosts
    return dolfinx.mesh.compute_midpoints(mesh, 0, np.arange(n, dtype=np.int32))[:, :2]


def find_rod_line(mesh, facet_tags=None, y0: float = 0.0) -> RodLine:
    """Locate the line y = y0 on ``mesh`` (a triangle mesh, ghost mode shared_facet in
    parallel) and build the rod's tags and fields. Collective.

    Raises ValueError if no facet lies on the line, if the shell's facet tags already use
    ROD_LINE or ROD_FAN, or if a fan facet has no line cell (more than three cells on one
    side of an interior line vertex: mesh the cells along the line as a structured layer).
    """
    tdim = mesh.topology.dim
    fdim = tdim - 1
    tol = _tol(mesh)
    for a, b in ((fdim, 0), (fdim, tdim), (tdim, fdim)):
        mesh.topology.create_connectivity(a, b)
    X = _vertex_coordinates(mesh)
    on = np.abs(X[:, 1] - y0) < tol
    f2v, f2c, c2f = (mesh.topology.connectivity(*p) for p in ((fdim, 0), (fdim, tdim), (tdim, fdim)))
    fmap = mesh.topology.index_map(fdim)
    nf = fmap.size_local + fmap.num_ghosts
    fv = np.array([f2v.links(f) for f in range(nf)], dtype=np.int32).reshape(nf, 2)
    count = on[fv].sum(axis=1)
    line = np.flatnonzero(count == 2).astype(np.int32)
    xs = X[fv[line]][:, :, 0] if len(line) else np.zeros((0, 2))
    x_lo = mesh.comm.allreduce(float(xs.min()) if xs.size else np.inf, op=MPI.MIN)
    x_hi = mesh.comm.allreduce(float(xs.max()) if xs.size else -np.inf, op=MPI.MAX)
    if not np.isfinite(x_lo) or x_hi <= x_lo:
        raise ValueError(f"no mesh edges on the rod's line y = {y0:g}: the line must be made of mesh edges")
    inner = on & (X[:, 0] > x_lo + tol) & (X[:, 0] < x_hi - tol)
    fan = np.flatnonzero((count == 1) & inner[fv].any(axis=1)).astype(np.int32)

    cmap = mesh.topology.index_map(tdim)
    nc = cmap.size_local + cmap.num_ghosts
    is_line = np.zeros(nf, dtype=bool)
    is_line[line] = True
    DG0 = dolfinx.fem.functionspace(mesh, ("DG", 0))
    line_cell, edge_length = dolfinx.fem.Function(DG0, name="rod_cell"), dolfinx.fem.Function(DG0, name="rod_edge")
    lengths = np.abs(np.diff(X[fv][:, :, 0], axis=1))[:, 0]
    cf = c2f.array.reshape(nc, -1)
    first = np.where(is_line[cf], np.arange(cf.shape[1]), cf.shape[1]).min(axis=1)  # a line edge of the cell
    has = first < cf.shape[1]
    dofs = DG0.dofmap.list.reshape(nc, -1)[:, 0]
    line_cell.x.array[dofs[has]] = 1.0
    edge_length.x.array[dofs[has]] = lengths[cf[has, first[has]]]

    owned = fan[fan < fmap.size_local]
    cell_is_line = np.zeros(nc, dtype=bool)
    cell_is_line[has] = True
    bad = sum(1 for f in owned if not cell_is_line[f2c.links(f)].any())
    bad = mesh.comm.allreduce(bad)
    if bad:
        raise ValueError(f"{bad} facets around interior vertices of the rod's line y = {y0:g} touch no cell with a "
                         "line edge (more than three cells on one side of a line vertex): mesh the cells along "
                         "the line as a structured layer with one diagonal direction")

    V1 = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    interior = dolfinx.fem.Function(V1, name="rod_vertices")
    interior.interpolate(lambda x: ((np.abs(x[1] - y0) < tol) & (x[0] > x_lo + tol) & (x[0] < x_hi - tol))
                         .astype(float))
    tags = _merge_tags(mesh, facet_tags, {ROD_LINE: line, ROD_FAN: fan})
    count_owned = lambda f: mesh.comm.allreduce(int(np.count_nonzero(f < fmap.size_local)))  # noqa: E731
    return RodLine(tags, (x_lo, x_hi), float(y0), interior, line_cell, edge_length, count_owned(line),
                   count_owned(fan))


def _merge_tags(mesh, facet_tags, extra: dict):
    """The shell's facet tags with the facets of ``extra`` ({tag: facets}) added."""
    fdim = mesh.topology.dim - 1
    idx = [np.asarray(facet_tags.indices, dtype=np.int32)] if facet_tags is not None else []
    val = [np.asarray(facet_tags.values, dtype=np.int32)] if facet_tags is not None else []
    if facet_tags is not None:
        used = fields.tag_values(facet_tags, mesh.comm)
        clash = sorted(used & set(extra))
        if clash:
            raise ValueError(f"the shell's facet tags already use {clash}, reserved for the rod")
        taken = set(int(i) for i in facet_tags.indices)
        for tag, facets in extra.items():
            if taken & set(int(f) for f in facets):
                raise ValueError(f"facets of the rod (tag {tag}) already carry a facet tag")
    for tag, facets in extra.items():
        idx.append(np.asarray(facets, dtype=np.int32))
        val.append(np.full(len(facets), tag, dtype=np.int32))
    idx, val = np.concatenate(idx), np.concatenate(val)
    order = np.argsort(idx, kind="stable")
    return dolfinx.mesh.meshtags(mesh, fdim, idx[order], val[order])
