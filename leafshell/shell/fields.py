"""Turning user inputs (numbers, UFL expressions, per-region values) into UFL coefficients.

Numbers become :class:`dolfinx.fem.Constant` so that changing them never recompiles a form;
a ``{tag: value}`` dict becomes a piecewise-constant (DG0) field over the cell tags.
"""

from __future__ import annotations

import numbers

import numpy as np
import ufl

from leafshell.runtime.compat import dolfinx


def as_field(value, mesh, cell_tags=None, *, name="field"):
    """Return a UFL scalar for ``value``.

    value: a number (-> Constant), a UFL expression (used as is), a dolfinx Function or
    Constant (used as is), or a dict mapping cell-tag values to numbers (-> DG0 Function).
    Raises ValueError for a dict without cell tags or with tags missing from the mesh.
    """
    if isinstance(value, numbers.Real):
        return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(float(value)))
    if isinstance(value, dict):
        return region_field(value, mesh, cell_tags, name=name)
    if isinstance(value, (ufl.core.expr.Expr, dolfinx.fem.Function, dolfinx.fem.Constant)):
        return value
    raise TypeError(f"{name}: expected a number, a UFL expression or a {{tag: value}} dict, got {type(value).__name__}")


def tag_values(tags, comm) -> set[int]:
    """The values of MeshTags ``tags`` on every rank of ``comm`` (collective)."""
    return {int(t) for part in comm.allgather(np.unique(tags.values).tolist()) for t in part}


def region_field(values: dict, mesh, cell_tags, *, name="field"):
    """A DG0 Function equal to ``values[tag]`` on the cells tagged ``tag``.

    Every cell must carry one of the tags given (checked collectively; ValueError otherwise).
    """
    if cell_tags is None:
        raise ValueError(f"{name}: per-region values need cell tags on the mesh")
    V = dolfinx.fem.functionspace(mesh, ("DG", 0))
    f = dolfinx.fem.Function(V, name=name)
    n_local = mesh.topology.index_map(mesh.topology.dim).size_local
    assigned = np.zeros(n_local + mesh.topology.index_map(mesh.topology.dim).num_ghosts, dtype=bool)
    for tag, val in values.items():
        cells = cell_tags.find(int(tag))
        f.x.array[cells] = float(val)
        assigned[cells] = True
    missing = mesh.comm.allreduce(int(np.count_nonzero(~assigned[:n_local])))
    if missing:
        known = sorted(tag_values(cell_tags, mesh.comm))
        raise ValueError(f"{name}: {missing} cells have a tag not in {sorted(values)} (mesh tags: {known})")
    f.x.scatter_forward()
    return f


def indicator(mesh, cell_tags, tag):
    """A DG0 Function, 1 on cells tagged ``tag`` (all cells when tag is None), else 0."""
    V = dolfinx.fem.functionspace(mesh, ("DG", 0))
    f = dolfinx.fem.Function(V)
    if tag is None:
        f.x.array[:] = 1.0
    else:
        f.x.array[cell_tags.find(int(tag))] = 1.0
        f.x.scatter_forward()  # ghost cells take their owner's value
    return f
