"""Gmsh meshes of the leaf parameter domain: a lamina with a midvein strip along the x-axis.

The domain is centred at the origin with the midvein along x: a W x L rectangle
(x in [-L/2, L/2], y in [-W/2, W/2]), an ellipse with semi-axes L/2 (x) and W/2 (y), or a
closed polyline. The midvein is the strip |y| < R(x), R constant or linear from the base
(x = -L/2, or where the x-axis leaves a polyline outline on the left) to the tip. The strip
edges y = +-R(x) are mesh edges, so fields that are constant per region are sharp.

Inside the strip, ``vein_layers - 1`` guide lines y = c R(x) (c evenly spaced in (-1, 1)) are
mesh edges too: every midvein cell lies in one layer, so any line across the strip crosses
at least ``vein_layers`` cells. With an even number of layers y = 0 is a mesh line.

All lengths are in the caller's unit. Parameters are checked (ValueError) before gmsh starts;
gmsh builds and meshes the model on rank 0 of ``comm`` only, and dolfinx distributes it.
"""

from __future__ import annotations

import contextlib
import math
import os
from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI

from leafshell import compat
from leafshell.compat import dolfinx
from leafshell.geometry import outline as poly

LAMINA, MIDVEIN = 1, 2  # cell tags
EDGE, INTERFACE = 1, 2  # facet tags: outer boundary; lamina-midvein interface (interior facets)
REGION_NAMES = {LAMINA: "lamina", MIDVEIN: "midvein"}
SHAPES = ("rectangle", "ellipse")

MESH_GRADING = 0.2  # increase of the mesh size per unit distance away from the midvein
TIP_FLOOR = 0.25  # a tapered strip keeps its layers (and cell size ~ R(x)) while R(x) >= TIP_FLOOR * R_max
MESH_ALGORITHM = 6  # gmsh Frontal-Delaunay (triangles)
_MIN_ACROSS = 4


# ----------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class LeafSpec:
    """Checked leaf parameters (lengths in the user's unit); build one with :func:`leaf_spec`.

    ``x_base``/``x_tip`` are the ends of the midvein on the x-axis, where R(x) equals
    ``R_base``/``R_tip``; beyond them R(x) stays at the end value.
    """

    shape: str  # "rectangle", "ellipse" or "outline"
    W: float
    L: float
    R_base: float
    R_tip: float
    tapered: bool
    x_base: float
    x_tip: float
    h_lamina: float
    h_vein: float
    cells_across_vein: int
    vein_layers: int
    order: int
    outline: np.ndarray | None = None
    mesh_grading: float = MESH_GRADING
    vein_cell_aspect: float = 1.0
    h_edge: float | None = None  # cell size at the outer edge (None: no edge refinement)

    @property
    def R_max(self) -> float:
        return max(self.R_base, self.R_tip)

    @property
    def R(self) -> float | None:
        """The constant half-width, or None for a tapered strip."""
        return None if self.tapered else self.R_base

    @property
    def taper(self) -> tuple[float, float] | None:
        return (self.R_base, self.R_tip) if self.tapered else None

    def radius(self, x):
        """Half-width R(x) of the midvein strip at x (array-like), constant beyond its ends."""
        t = np.clip((np.asarray(x, dtype=float) - self.x_base) / (self.x_tip - self.x_base), 0.0, 1.0)
        return self.R_base + (self.R_tip - self.R_base) * t


def _length(name: str, value) -> float:
    """``value`` as a positive finite float, else ValueError naming the parameter."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive length, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive length, got {value!r}")
    return v


def _radii(R, taper) -> tuple[float, float, bool]:
    """(R_base, R_tip, tapered) from exactly one of R or taper=(R_base, R_tip)."""
    if (R is None) == (taper is None):
        raise ValueError("give the midvein half-width as R=... or as taper=(R_base, R_tip), not both or neither")
    if taper is None:
        r = _length("R", R)
        return r, r, False
    try:
        r_base, r_tip = (float(v) for v in taper)
    except (TypeError, ValueError):
        raise ValueError(f"taper must be a pair (R_base, R_tip), got {taper!r}") from None
    r_base = _length("taper R_base", r_base)
    if not (math.isfinite(r_tip) and r_tip >= 0):
        raise ValueError(f"taper R_tip must be a length >= 0, got {r_tip!r}")
    return r_base, r_tip, True


def _frame(shape, W, L, outline):
    """(shape, W, L, x_base, x_tip, polygon) for the outer outline; checks W, L and the polygon."""
    if outline is None:
        if shape not in SHAPES:
            raise ValueError(f"shape must be one of {SHAPES} (or pass outline=...), got {shape!r}")
        W, L = _length("W", W), _length("L", L)
        return shape, W, L, -0.5 * L, 0.5 * L, None
    if shape not in ("rectangle", "outline"):
        raise ValueError(f"outline=... replaces shape; got shape={shape!r} as well")
    pts = poly.as_polygon(outline)
    if not poly.contains_point(pts, (0.0, 0.0)):
        raise ValueError("the outline must contain the origin (0, 0) strictly inside: the midvein runs along "
                         "y = 0 through it")
    x_base, x_tip = poly.chord_through(pts, 0, (0.0, 0.0))
    extent = np.ptp(pts, axis=0)
    W = float(extent[1]) if W is None else _length("W", W)
    L = float(extent[0]) if L is None else _length("L", L)
    return "outline", W, L, x_base, x_tip, pts


def _check_fit(shape, W, r_base, r_tip, x_base, x_tip, pts):
    """The strip must leave lamina on both sides: R < W/2, or for an outline R(0) inside it at x = 0."""
    if pts is None:
        r = max(r_base, r_tip)
        if r >= 0.5 * W:
            what = "R" if r_base == r_tip else "max(R_base, R_tip)"
            raise ValueError(f"midvein too wide: {what} = {r:g} must be smaller than W/2 = {0.5 * W:g} "
                             f"(the strip |y| < R must fit inside the {shape})")
        return
    r0 = r_base + (r_tip - r_base) * (0.0 - x_base) / (x_tip - x_base)
    y_lo, y_hi = poly.chord_through(pts, 1, (0.0, 0.0))
    if not (y_lo < -r0 and r0 < y_hi):
        raise ValueError(f"midvein too wide: R(0) = {r0:g} does not fit inside the outline, which spans "
                         f"y in [{y_lo:g}, {y_hi:g}] at x = 0")


def _vein_size(h_vein, h_lamina, r_max, n) -> float:
    """Mesh size in the strip: default 2 R_max / n; ValueError if it allows fewer than n cells across."""
    if h_vein is None:
        return min(2.0 * r_max / n, h_lamina)
    h = _length("h_vein", h_vein)
    if h > 2.0 * r_max / n * (1 + 1e-12):
        raise ValueError(f"mesh too coarse for the midvein: need at least {n} elements across the strip "
                         f"2R = {2 * r_max:g}, i.e. h_vein <= {2 * r_max / n:g}, got h_vein = {h:g}")
    return min(h, h_lamina)


def leaf_spec(*, W=None, L=None, R=None, shape="rectangle", h_lamina, h_vein=None, taper=None, outline=None,
              cells_across_vein=_MIN_ACROSS, order=1, mesh_grading=MESH_GRADING, vein_cell_aspect=1.0,
              h_edge=None) -> LeafSpec:
    """Check the leaf parameters of :func:`leaf_mesh` and return them as a :class:`LeafSpec`.

    Raises ValueError with the reason for anything gmsh could not mesh as asked. No gmsh call.
    """
    if isinstance(cells_across_vein, bool) or not isinstance(cells_across_vein, (int, np.integer)) \
            or cells_across_vein < _MIN_ACROSS:
        raise ValueError(f"cells_across_vein must be an integer >= {_MIN_ACROSS}, got {cells_across_vein!r}")
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2 (geometric order of the triangles), got {order!r}")
    shape, W, L, x_base, x_tip, pts = _frame(shape, W, L, outline)
    r_base, r_tip, tapered = _radii(R, taper)
    h_lamina = _length("h_lamina", h_lamina)
    mesh_grading = _length("mesh_grading", mesh_grading)
    vein_cell_aspect = _length("vein_cell_aspect", vein_cell_aspect)
    h_edge = None if h_edge is None else min(_length("h_edge", h_edge), h_lamina)
    if vein_cell_aspect < 1:
        raise ValueError(f"vein_cell_aspect (cell length along the midvein / across it) must be >= 1, "
                         f"got {vein_cell_aspect!r}")
    _check_fit(shape, W, r_base, r_tip, x_base, x_tip, pts)
    n = int(cells_across_vein)
    r_max = max(r_base, r_tip)
    h_v = _vein_size(h_vein, h_lamina, r_max, n)
    layers = max(n, math.ceil(2 * r_max / h_v * (1 - 1e-12)))
    return LeafSpec(shape, W, L, r_base, r_tip, tapered, x_base, x_tip, h_lamina, h_v, n, layers, int(order), pts,
                    mesh_grading, vein_cell_aspect, h_edge)


# ----------------------------------------------------------------------------- gmsh model


def _gmsh_options() -> dict:
    verbose = os.environ.get("LEAFSHELL_GMSH_VERBOSE", "") == "1"
    return {"General.Terminal": 1 if verbose else 0, "General.NumThreads": 1, "Mesh.MaxNumThreads2D": 1,
            "Mesh.Algorithm": MESH_ALGORITHM, "Mesh.RandomSeed": 1, "Mesh.RecombineAll": 0,
            "Mesh.MeshSizeFromPoints": 0, "Mesh.MeshSizeFromCurvature": 0, "Mesh.MeshSizeExtendFromBoundary": 0,
            "Mesh.MeshSizeMin": 0, "Mesh.MeshSizeMax": 1e22, "Mesh.ElementOrder": 1}


@contextlib.contextmanager
def _gmsh_session(name: str):
    """A fresh gmsh model with fixed, quiet options; restores gmsh's previous state afterwards.

    Initialises gmsh (without reading user config files) unless it is already running, in
    which case the caller's models and option values are left as they were.
    """
    import gmsh

    owner = not gmsh.isInitialized()
    if owner:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    options = _gmsh_options()
    saved = {k: gmsh.option.getNumber(k) for k in options}
    try:
        for k, v in options.items():
            gmsh.option.setNumber(k, v)
        gmsh.model.add(name)
        try:
            yield gmsh.model
        finally:
            gmsh.model.remove()
    finally:
        if owner:
            gmsh.finalize()
        else:
            for k, v in saved.items():
                gmsh.option.setNumber(k, v)


def _add_domain(spec: LeafSpec) -> int:
    """The outer surface (OCC tag)."""
    import gmsh

    occ = gmsh.model.occ
    if spec.shape == "rectangle":
        return occ.addRectangle(-0.5 * spec.L, -0.5 * spec.W, 0.0, spec.L, spec.W)
    if spec.shape == "ellipse":
        if spec.L >= spec.W:  # OCC wants the first radius to be the larger one
            return occ.addDisk(0.0, 0.0, 0.0, 0.5 * spec.L, 0.5 * spec.W)
        return occ.addDisk(0.0, 0.0, 0.0, 0.5 * spec.W, 0.5 * spec.L, zAxis=[0.0, 0.0, 1.0], xAxis=[0.0, 1.0, 0.0])
    return _add_polygon(spec.outline)


def _add_polygon(pts) -> int:
    """A plane surface bounded by the closed polygon ``pts`` (OCC tag)."""
    import gmsh

    occ = gmsh.model.occ
    points = [occ.addPoint(float(x), float(y), 0.0) for x, y in pts]
    lines = [occ.addLine(points[i], points[(i + 1) % len(points)]) for i in range(len(points))]
    return occ.addPlaneSurface([occ.addCurveLoop(lines)])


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


def _add_polyline(pts) -> list[tuple[int, int]]:
    """OCC lines through ``pts`` in order (not closed); returns their dimtags."""
    import gmsh

    occ = gmsh.model.occ
    points = [occ.addPoint(float(x), float(y), 0.0) for x, y in pts]
    return [(1, occ.addLine(points[i], points[i + 1])) for i in range(len(points) - 1)]


def _split_regions(spec: LeafSpec, domain: int) -> tuple[list[int], list[int]]:
    """Fragment the domain with the strip and its guide lines; returns (lamina, midvein) surfaces.

    The midvein is the connected set of strip pieces inside the domain that contains the
    origin's neighbourhood; other strip pieces inside the domain (possible only for outlines
    that come back to the axis) are lamina. Everything outside the domain is removed.
    """
    import gmsh

    occ = gmsh.model.occ
    margin = 0.1 * max(spec.W, spec.L)
    band = _add_polygon(band_polygon(spec, margin))
    guides = [dt for line in guide_polylines(spec, margin) for dt in _add_polyline(line)]
    _, pieces = occ.fragment([(2, domain)], [(2, band)] + guides)
    in_domain = {t for _, t in pieces[0]}
    in_band = {t for _, t in pieces[1]}
    occ.remove([(2, t) for t in sorted(in_band - in_domain)], recursive=True)
    occ.synchronize()
    _remove_loose_curves(sorted(in_domain))
    both = sorted(in_domain & in_band)
    vein = _component_at(both, _inside_point(spec))
    return sorted(in_domain - set(vein)), vein


def _inside_point(spec: LeafSpec) -> list[float]:
    """A point strictly inside the middle layer of the strip next to x = 0 (off all guide lines)."""
    c = -1.0 + (2 * (spec.vein_layers // 2) + 1) / spec.vein_layers
    return [0.0, float(c * spec.radius(0.0)), 0.0]


def _remove_loose_curves(surfaces: list[int]) -> None:
    """Remove curves that neither bound nor lie in ``surfaces`` (guide pieces outside the domain)."""
    import gmsh

    model = gmsh.model
    used = _curves(model.getBoundary([(2, t) for t in surfaces], combined=False, oriented=False))
    for t in surfaces:
        used |= _curves(model.mesh.getEmbedded(2, t))
    loose = [(1, t) for _, t in model.getEntities(1) if t not in used]
    if loose:
        model.occ.remove(loose, recursive=True)
        model.occ.synchronize()


def _component_at(surfaces: list[int], point) -> list[int]:
    """The surfaces connected (through shared curves) to the one containing ``point``."""
    import gmsh

    model = gmsh.model
    seed = [t for t in surfaces if model.isInside(2, t, point)]
    if len(seed) != 1:
        raise RuntimeError(f"could not identify the midvein: {len(seed)} of the strip pieces {surfaces} "
                           f"contain the point {point[:2]}")
    curves = {t: _curves(model.getBoundary([(2, t)], combined=False, oriented=False)) for t in surfaces}
    found, todo = {seed[0]}, [seed[0]]
    while todo:
        t = todo.pop()
        for u in surfaces:
            if u not in found and curves[t] & curves[u]:
                found.add(u)
                todo.append(u)
    return sorted(found)


def _curves(dimtags) -> set[int]:
    return {abs(t) for d, t in dimtags if d == 1}


def _tag_physical(lamina: list[int], vein: list[int]) -> tuple[list[int], list[int]]:
    """Physical groups LAMINA/MIDVEIN (surfaces), EDGE/INTERFACE (curves); returns (edge, interface) curves."""
    import gmsh

    model = gmsh.model
    outer = sorted(_curves(model.getBoundary([(2, t) for t in lamina + vein], combined=True, oriented=False)))
    vein_curves = _curves(model.getBoundary([(2, t) for t in vein], combined=False, oriented=False))
    lamina_curves = _curves(model.getBoundary([(2, t) for t in lamina], combined=False, oriented=False))
    interface = sorted(vein_curves & lamina_curves)
    if not interface:
        raise RuntimeError("the midvein has no interface with the lamina")
    model.addPhysicalGroup(2, lamina, LAMINA, name=REGION_NAMES[LAMINA])
    model.addPhysicalGroup(2, vein, MIDVEIN, name=REGION_NAMES[MIDVEIN])
    model.addPhysicalGroup(1, outer, EDGE, name="edge")
    model.addPhysicalGroup(1, interface, INTERFACE, name="midvein_interface")
    return outer, interface


def _num(v) -> str:
    """A float written exactly, for gmsh expressions."""
    return repr(float(v))


def _radius_expr(spec: LeafSpec) -> str:
    """R(x) as a gmsh MathEval expression."""
    if not spec.tapered:
        return _num(spec.R_base)
    t = f"min(max((x - ({_num(spec.x_base)}))/{_num(spec.x_tip - spec.x_base)}, 0), 1)"
    return f"({_num(spec.R_base)} + ({_num(spec.R_tip - spec.R_base)})*{t})"


def _stretch_vein_cells(spec: LeafSpec, vein: list[int], arrangement=None) -> float | None:
    """Make every strip layer a structured band of cells vein_cell_aspect times longer (along the
    strip) than wide: transfinite layers, one cell across each. Only when every layer is a
    four-sided band whose two long sides have about the same length (a constant-width strip
    through a rectangle or an ellipse); returns the cell length along the strip, or None
    (nothing set: the strip is meshed isotropically). arrangement: surface tag -> gmsh's
    diagonal arrangement of its triangles (default 'Alternate'); given, the layers are made
    structured also at vein_cell_aspect 1."""
    import gmsh

    if (spec.vein_cell_aspect <= 1 and arrangement is None) or spec.tapered:
        return None
    model = gmsh.model
    width = 2 * spec.R_max / spec.vein_layers
    long_, short = set(), set()
    for t in vein:
        curves = sorted(_curves(model.getBoundary([(2, t)], combined=False, oriented=False)))
        if len(curves) != 4:
            return None
        sides = sorted(curves, key=_curve_length)
        if _curve_length(sides[1]) > 2 * width or _curve_length(sides[2]) < 0.95 * _curve_length(sides[3]):
            return None
        short.update(sides[:2])
        long_.update(sides[2:])
    longest = max(_curve_length(c) for c in long_)
    nodes = max(2, math.ceil(longest / (spec.h_vein * spec.vein_cell_aspect))) + 1
    for c in long_:
        model.mesh.setTransfiniteCurve(c, nodes)
    for c in short:
        model.mesh.setTransfiniteCurve(c, 2)
    for t in vein:
        model.mesh.setTransfiniteSurface(t, arrangement=arrangement(t) if arrangement else "Alternate")
    return longest / (nodes - 1)


def _set_size_field(spec: LeafSpec, vein: list[int], h_edge: float | None = None) -> None:
    """Background size: h_vein (or h_edge, the cell length of a stretched strip) in the strip
    (scaled with R(x), down to TIP_FLOOR, if tapered) and within R(x) of it, then growing by
    spec.mesh_grading per unit distance up to h_lamina."""
    import gmsh

    model, fld = gmsh.model, gmsh.model.mesh.field
    curves = sorted(_curves(model.getBoundary([(2, t) for t in vein], combined=True, oriented=False)))
    longest = max(_curve_length(c) for c in curves)
    h_target = h_edge or spec.h_vein
    h_min = h_target * (TIP_FLOOR if spec.tapered else 1.0)
    dist = fld.add("Distance")
    fld.setNumbers(dist, "CurvesList", curves)
    fld.setNumber(dist, "Sampling", int(min(50000, math.ceil(4 * longest / h_min) + 2)))
    r = _radius_expr(spec)
    s = _num(h_target) if not spec.tapered else \
        f"({_num(h_target)}*max({r}/{_num(spec.R_max)}, {_num(TIP_FLOOR)}))"
    size = fld.add("MathEval")
    expr = f"min({_num(spec.h_lamina)}, {s} + {_num(spec.mesh_grading)}*max(F{dist} - {r}, 0))"
    if spec.h_edge is not None:  # and from h_edge at the outer edge, growing by the same mesh_grading
        edge = fld.add("Distance")
        outer = sorted(_curves(model.getBoundary(model.getEntities(2), combined=True, oriented=False)))
        fld.setNumbers(edge, "CurvesList", outer)
        total = sum(_curve_length(c) for c in outer)
        fld.setNumber(edge, "Sampling", int(min(100000, math.ceil(4 * total / spec.h_edge) + 2)))
        expr = f"min({expr}, {_num(spec.h_edge)} + {_num(spec.mesh_grading)}*F{edge})"
    fld.setString(size, "F", expr)
    fld.setAsBackgroundMesh(size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", spec.h_lamina)


def _curve_length(tag: int) -> float:
    import gmsh

    # the mass of a curve is its length
    return gmsh.model.occ.getMass(1, tag)


def build_model(spec: LeafSpec) -> None:
    """Build and mesh the leaf in the current gmsh model (call inside a gmsh session, on one rank)."""
    import gmsh

    domain = _add_domain(spec)
    lamina, vein = _split_regions(spec, domain)
    _tag_physical(lamina, vein)
    _set_size_field(spec, vein, _stretch_vein_cells(spec, vein))
    gmsh.model.mesh.generate(2)
    if spec.order > 1:
        gmsh.model.mesh.setOrder(spec.order)


def _gmsh_to_dolfinx(spec: LeafSpec, comm, build=None):
    """Mesh on rank 0 of ``comm`` with ``build(spec)`` (default build_model) and distribute;
    every rank raises if gmsh failed."""
    build = build or build_model  # looked up at the call (a test replaces build_model)
    model, error = None, None
    with contextlib.ExitStack() as stack:
        if comm.rank == 0:
            try:
                model = stack.enter_context(_gmsh_session("leaf"))
                build(spec)
            except Exception as exc:  # reported on every rank below
                error = f"{type(exc).__name__}: {exc}"
        error = comm.bcast(error, root=0)
        if error is not None:
            raise RuntimeError(f"gmsh could not mesh the leaf: {error}")
        return compat.gmsh_model_to_mesh(model, comm, 0, gdim=2, partitioner=compat.shared_facet_partitioner())


# ----------------------------------------------------------------------------- result


@dataclass
class LeafMesh:
    """A distributed leaf mesh with cell tags LAMINA/MIDVEIN and facet tags EDGE/INTERFACE.

    Lengths are in the user's unit. ``R`` is the constant strip half-width (None if ``taper``
    = (R_base, R_tip) is set). Methods reducing over ranks must be called on every rank.
    """

    mesh: object
    cell_tags: object
    facet_tags: object
    W: float
    L: float
    R: float | None
    taper: tuple[float, float] | None
    shape: str
    spec: LeafSpec = field(repr=False)
    region_names: dict = field(default_factory=lambda: dict(REGION_NAMES))

    def radius(self, x):
        """Strip half-width R(x) (array-like x)."""
        return self.spec.radius(x)

    def _owned_cells(self, tag=None):
        n = self.mesh.topology.index_map(self.mesh.topology.dim).size_local
        cells = np.arange(n, dtype=np.int32) if tag is None else self.cell_tags.find(tag)
        return cells[cells < n]

    def _cell_nodes(self, cells) -> np.ndarray:
        """Geometry node coordinates of ``cells``, shape (cells, nodes per cell, 3), vertices first."""
        dofs = dolfinx.mesh.entities_to_geometry(self.mesh, self.mesh.topology.dim, np.asarray(cells, np.int32))
        return self.mesh.geometry.x[dofs]

    def cell_size_range(self) -> tuple[float, float]:
        """(min, max) over all cells of the cell diameter (longest vertex-to-vertex distance); collective."""
        x = self._cell_nodes(self._owned_cells())[:, :3, :2]  # the three vertices come first
        h = np.max([np.linalg.norm(x[:, i] - x[:, j], axis=1) for i, j in ((0, 1), (1, 2), (2, 0))], axis=0) \
            if len(x) else np.zeros(0)
        comm = self.mesh.comm
        lo = comm.allreduce(float(h.min()) if h.size else math.inf, op=MPI.MIN)
        hi = comm.allreduce(float(h.max()) if h.size else 0.0, op=MPI.MAX)
        return lo, hi

    def cells_across_vein(self) -> float:
        """Lower bound on the number of cells any vertical line crosses inside the strip |y| < R(x).

        With eta = y / R(x) (the strip is -1 < eta < 1), this is 2 / max over midvein cells of
        the cell's eta range (eta is extreme at vertices, so a line through a cell covers at most
        that range). In a tapered strip, cells where R(x) < TIP_FLOOR * R_max at a vertex are
        left out: there the strip narrows below the cell size. Collective.
        """
        cells = self._owned_cells(MIDVEIN)
        x = self._cell_nodes(cells)[:, :3, :2]
        r = self.radius(x[:, :, 0])
        keep = r.min(axis=1) >= TIP_FLOOR * self.spec.R_max * (1 - 1e-9)
        eta = x[keep, :, 1] / r[keep]
        local = float(np.ptp(eta, axis=1).max()) if eta.size else 0.0
        widest = self.mesh.comm.allreduce(local, op=MPI.MAX)
        return 2.0 / widest if widest > 0 else math.inf

    def num_cells(self) -> int:
        return self.mesh.topology.index_map(self.mesh.topology.dim).size_global

    def num_vertices(self) -> int:
        return self.mesh.topology.index_map(0).size_global

    def describe(self) -> str:
        """One line: shape and sizes, global cells and vertices, cell size range, cells across the vein.

        Collective (every rank must call it; all get the same string).
        """
        lo, hi = self.cell_size_range()
        width = f"R={self.R:g}" if self.taper is None else f"taper R={self.taper[0]:g}->{self.taper[1]:g}"
        return (f"{self.shape} leaf W={self.W:g} L={self.L:g} {width}: {self.num_cells()} cells, "
                f"{self.num_vertices()} vertices (global), cell size {lo:.3g}..{hi:.3g}, "
                f">= {self.cells_across_vein():.3g} cells across the midvein")


def leaf_mesh(*, W=None, L=None, R=None, shape="rectangle", h_lamina, h_vein=None, taper=None, outline=None,
              cells_across_vein=_MIN_ACROSS, comm=MPI.COMM_WORLD, order=1, mesh_grading=MESH_GRADING,
              vein_cell_aspect=1.0, h_edge=None) -> LeafMesh:
    """Triangle mesh of a leaf: lamina (cell tag LAMINA=1) with the midvein strip |y| < R(x) (MIDVEIN=2).

    W, L: width (y) and length (x) of the rectangle, or the axes of the ellipse (shape="ellipse");
    with ``outline`` (an (n, 2) closed polyline containing the origin) they default to its
    bounding box and only describe it. R: constant strip half-width, or ``taper=(R_base, R_tip)``
    for a linear half-width from the base (x = -L/2, or the outline's left crossing of the x-axis)
    to the tip (R_tip may be 0: the strip then ends in a point).

    h_lamina: mesh size far from the midvein. h_vein: size in and within R of the strip (default
    2 R / cells_across_vein; in a tapered strip 2 R_max / cells_across_vein, scaled with R(x));
    sizes grow by ``mesh_grading`` (default MESH_GRADING) per unit distance in between. The strip is split into
    ceil(2 R_max / h_vein) >= cells_across_vein layers by guide lines y = c R(x) that are mesh
    edges (untagged), so every line across the strip crosses at least that many cells.
    vein_cell_aspect > 1: the layers of a constant-width strip through a rectangle or an ellipse
    become structured bands of cells vein_cell_aspect times longer along the strip than across it,
    and the lamina next to the strip starts from that longer size (far fewer cells; a tapered
    strip or an outline whose layers are not four-sided bands stays isotropic).
    order: geometric order (1 or 2). h_edge: if given, the cell size at the outer edge (where
    edge waves live), growing by ``mesh_grading`` per unit distance from it up to h_lamina.

    Facets: EDGE=1 on the outer boundary, INTERFACE=2 on y = +-R(x) (interior facets). Ghost mode
    is shared_facet. Raises ValueError before any gmsh call for parameters that cannot work, and
    RuntimeError (on every rank) if gmsh fails. The caller checks that the mesh is fine enough
    for its physics (e.g. the boundary layer next to the midvein).
    """
    spec = leaf_spec(W=W, L=L, R=R, shape=shape, h_lamina=h_lamina, h_vein=h_vein, taper=taper,
                     outline=outline, cells_across_vein=cells_across_vein, order=order, mesh_grading=mesh_grading,
                     vein_cell_aspect=vein_cell_aspect, h_edge=h_edge)
    mesh, cell_tags, facet_tags = _gmsh_to_dolfinx(spec, comm)
    return LeafMesh(mesh, cell_tags, facet_tags, spec.W, spec.L, spec.R, spec.taper, spec.shape, spec)
