"""The number of unknowns of a leaf's mesh, estimated before meshing, and the guard on it.

The estimate integrates the cell density of the mesh-size field that geometry.leaf_mesh
gives gmsh (h_vein in and within R of the midvein strip, growing by mesh_grading per unit
distance up to h_lamina; with h_edge also from h_edge at the outer edge, growing by at most
EDGE_GROWTH) over the leaf: 4 / (sqrt(3) h^2) triangles per unit area where
cells are isotropic, 2 / (h_vein h_edge) in a strip of structured cells (vein_cell_aspect
> 1), times FILL (gmsh's Frontal-Delaunay triangles come out about 10 % more numerous than
equilateral ones). Vertices and edges follow from Euler's formula with the boundary's vertices, and the
unknowns from the shell model's element (dofs per vertex, edge and cell). On the leaves
checked in tests/test_mesh_estimate.py it is within 20 % of the real count.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from leafshell.errors import UserError

_ISO = 4.0 / math.sqrt(3.0)  # triangles per unit area per 1/h^2 (equilateral triangles of side h)
FILL = 1.1  # gmsh's triangles are about 10 % more than equilateral ones of side h (tests/test_mesh_estimate.py)
BASE_MB, MB_PER_DOF = 200.0, 0.0135  # estimate_memory_mb's fit
EDGE_GROWTH = 0.5  # away from a refined edge gmsh's cells grow by at most about this per unit distance


def _outline(spec, n=360) -> np.ndarray:
    """The outer boundary as a closed polygon (n points for an ellipse)."""
    if spec.outline is not None:
        return np.asarray(spec.outline, dtype=float)
    a, b = spec.L / 2, spec.W / 2
    if spec.shape == "ellipse":
        t = np.linspace(0, 2 * np.pi, n, endpoint=False)
        return np.column_stack([a * np.cos(t), b * np.sin(t)])
    return np.array([[-a, -b], [a, -b], [a, b], [-a, b]])


def _inside(spec, poly, x, y) -> np.ndarray:
    """Points (x, y) inside the leaf (an outline: even-odd rule, vectorised)."""
    if spec.outline is None:
        a, b = spec.L / 2, spec.W / 2
        return (x / a) ** 2 + (y / b) ** 2 <= 1 if spec.shape == "ellipse" else (abs(x) <= a) & (abs(y) <= b)
    inside = np.zeros(x.shape, dtype=bool)
    px, py = poly[:, 0], poly[:, 1]
    qx, qy = np.roll(px, -1), np.roll(py, -1)
    for x0, y0, x1, y1 in zip(px, py, qx, qy):
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xc)
    return inside


def _edge_distance(spec, poly, x, y):
    """Distance of the points (x, y) from the outer boundary (the polygon ``poly``)."""
    if spec.outline is None and spec.shape == "rectangle":
        return np.minimum(spec.L / 2 - np.abs(x), spec.W / 2 - np.abs(y))
    d = np.full(x.shape, np.inf)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        e = b - a
        t = np.clip(((x - a[0]) * e[0] + (y - a[1]) * e[1]) / float(e @ e), 0.0, 1.0)
        d = np.minimum(d, np.hypot(x - a[0] - t * e[0], y - a[1] - t * e[1]))
    return d


def _sizes(spec, poly, x, y, h_strip):
    """(size, in_strip) of the mesh-size field at the points (x, y)."""
    r = spec.radius(x)
    h_t = h_strip * (np.maximum(r / spec.R_max, 0.25) if spec.tapered else 1.0)
    d = np.abs(y) - r  # distance beyond the strip edge (negative inside)
    size = np.minimum(spec.h_lamina, h_t + spec.mesh_grading * np.maximum(d - r, 0.0))
    if spec.h_edge is not None:  # and from h_edge at the outer edge
        growth = min(spec.mesh_grading, EDGE_GROWTH)
        size = np.minimum(size, spec.h_edge + growth * _edge_distance(spec, poly, x, y))
    return size, d < 0


def estimate_cells(spec, n=400) -> tuple[float, float]:
    """(triangles, boundary vertices) of the mesh of LeafSpec ``spec`` (estimates)."""
    # leaf_mesh stretches the strip's cells when its layers are four-sided bands: a constant
    # strip through a rectangle, an ellipse or an outline with no corner inside the strip
    stretched = spec.vein_cell_aspect > 1 and not spec.tapered and (
        spec.outline is None or not np.any(np.abs(np.asarray(spec.outline)[:, 1]) < spec.R_max))
    h_edge = spec.h_vein * spec.vein_cell_aspect if stretched else spec.h_vein
    poly = _outline(spec)
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    xs = np.linspace(lo[0], hi[0], 2 * n + 1)
    # the strip is thin: sample y more finely near it than far from it
    ys = np.unique(np.concatenate([np.linspace(lo[1], hi[1], n + 1),
                                   np.linspace(-2 * spec.R_max, 2 * spec.R_max, n + 1)]))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    size, strip = _sizes(spec, poly, X, Y, h_edge)
    density = np.where(strip & stretched, 2.0 / (spec.h_vein * h_edge), _ISO / size**2)
    density = np.where(_inside(spec, poly, X, Y), density, 0.0)
    cells = FILL * float(np.trapezoid(np.trapezoid(density, ys, axis=1), xs))
    # boundary vertices: the outline's length in units of the local size
    closed = np.vstack([poly, poly[:1]])
    t = np.linspace(0.0, 1.0, 200)[:, None]
    boundary = 0.0
    for a, b in zip(closed[:-1], closed[1:]):
        pts = a + t * (b - a)
        s, _ = _sizes(spec, poly, pts[:, 0], pts[:, 1], h_edge)
        boundary += float(np.linalg.norm(b - a) * np.mean(1.0 / s))
    return cells, boundary


def entity_dofs(model: str, options: dict) -> tuple[int, int, int]:
    """Unknowns per vertex, edge and cell of ``model``'s element on triangles."""
    import basix

    from leafshell.shell.models import get_model

    element = get_model(model)(**options).element(SimpleNamespace(basix_cell=lambda: basix.CellType.triangle))
    per = element.num_entity_dofs
    return per[0][0], per[1][0], per[2][0]


def estimate_dofs(config) -> int:
    """Estimated number of unknowns of the leaf run ``config`` (no gmsh call).
    Raises ValueError (from geometry.leaf_spec) for a leaf that cannot be meshed as asked."""
    from leafshell.leaf.geometry.spec import leaf_spec
    from leafshell.leaf.scenario import mesh_arguments, model_options

    spec = leaf_spec(**mesh_arguments(config))
    cells, boundary = estimate_cells(spec)
    vertices = 1 + (cells + boundary) / 2
    edges = vertices + cells - 1
    nv, ne, nc = entity_dofs(config.model, model_options(config))
    return int(round(nv * vertices + ne * edges + nc * cells))


def estimate_memory_mb(dofs: int) -> float:
    """Peak resident memory of one rank's run on ``dofs`` unknowns, estimated.

    BASE_MB + MB_PER_DOF * dofs, fitted to the peaks that summary.json records
    (peak_memory_mb): koiter-hhj leaves of 13971 unknowns, 387 MB without an error estimate
    and 955 MB with it (its refined mesh of 53283), and naghdi's 1.8 GB at 168005 and 7.4 GB
    at 668805 (docs/performance.md, "Cost growth"). A run with ``error_estimate = refine``
    peaks on its refined mesh: pass that mesh's unknowns.

    Args:
        dofs: number of unknowns.

    Returns:
        Megabytes (1e6 bytes), within a factor of about 1.5 on those runs.
    """
    return BASE_MB + MB_PER_DOF * dofs


def check_size(config) -> int:
    """The estimate, or UserError if it exceeds config.max_dofs (before anything is meshed).

    Args:
        config: a LeafConfig.

    Returns:
        The estimated number of unknowns of the run's mesh.

    Raises:
        UserError: a leaf that cannot be meshed as asked, or one above max_dofs (naming the
            size that would be needed and the options that lower it).
    """
    try:
        n = estimate_dofs(config)
    except ValueError as exc:
        raise UserError(f"config: {exc}") from None
    if n > config.max_dofs:
        from leafshell.leaf.mesh_sizing import changed

        lower = "coarsen h_lamina, mesh_grading or cells_across_vein"
        if set_by := ", ".join(changed(config)):
            lower = f"raise accuracy (now {config.accuracy:g}, which set {set_by}), or {lower}"
        raise UserError(f"config: the mesh would have about {n:,} unknowns (estimate; about "
                        f"{estimate_memory_mb(n) / 1e3:,.1f} GB), above max_dofs = {config.max_dofs:,}: {lower}, "
                        f"or raise max_dofs")
    return n


def size_report(config, dofs: int) -> list[str]:
    """The lines a run prints before meshing: unknowns, peak memory, the sizes mesh_sizing set.

    Args:
        config: a LeafConfig.
        dofs: its estimated number of unknowns (check_size).

    Returns:
        Lines of text; the memory is that of the refined mesh when the run estimates its error.
    """
    from leafshell.leaf.error_estimate import refined_config
    from leafshell.leaf.mesh_sizing import changed

    peak = estimate_dofs(refined_config(config)) if config.error_estimate == "refine" else dofs
    lines = [f"leaf: about {dofs:,} unknowns and {estimate_memory_mb(peak):,.0f} MB per rank at most, estimated "
             f"before meshing (max_dofs = {config.max_dofs:,})"]
    for k, (asked, used) in changed(config).items():
        lines.append(f"      {k} = {used:.4g} (mesh_sizing {config.mesh_sizing}, accuracy {config.accuracy:g}; "
                     f"the option: {asked:.4g})")
    return lines
