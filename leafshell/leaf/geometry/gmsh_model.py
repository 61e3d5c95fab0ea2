"""The gmsh model of a leaf: session, domain, lamina and midvein regions, tags and size fields.

:func:`build_model` builds and meshes the leaf of a :class:`~leafshell.leaf.geometry.spec.LeafSpec`
in the current gmsh model; :func:`leafshell.meshing.gmsh_session` provides that model with fixed, quiet options.
The helpers are shared with leafshell.leaf.geometry.line_mesh.
"""

from __future__ import annotations

import math

from leafshell.leaf.geometry.spec import EDGE, INTERFACE, LAMINA, MIDVEIN, REGION_NAMES, TIP_FLOOR, LeafSpec
from leafshell.leaf.geometry.strip import band_polygon, guide_polylines




def add_domain(spec: LeafSpec) -> int:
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


def _add_polyline(pts) -> list[tuple[int, int]]:
    """OCC lines through ``pts`` in order (not closed); returns their dimtags."""
    import gmsh

    occ = gmsh.model.occ
    points = [occ.addPoint(float(x), float(y), 0.0) for x, y in pts]
    return [(1, occ.addLine(points[i], points[i + 1])) for i in range(len(points) - 1)]


def split_regions(spec: LeafSpec, domain: int) -> tuple[list[int], list[int]]:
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
    used = curve_tags(model.getBoundary([(2, t) for t in surfaces], combined=False, oriented=False))
    for t in surfaces:
        used |= curve_tags(model.mesh.getEmbedded(2, t))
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
    curves = {t: curve_tags(model.getBoundary([(2, t)], combined=False, oriented=False)) for t in surfaces}
    found, todo = {seed[0]}, [seed[0]]
    while todo:
        t = todo.pop()
        for u in surfaces:
            if u not in found and curves[t] & curves[u]:
                found.add(u)
                todo.append(u)
    return sorted(found)


def curve_tags(dimtags) -> set[int]:
    """The curve tags among gmsh (dim, tag) pairs, signs dropped."""
    return {abs(t) for d, t in dimtags if d == 1}


def _tag_physical(lamina: list[int], vein: list[int]) -> tuple[list[int], list[int]]:
    """Physical groups LAMINA/MIDVEIN (surfaces), EDGE/INTERFACE (curves); returns (edge, interface) curves."""
    import gmsh

    model = gmsh.model
    outer = sorted(curve_tags(model.getBoundary([(2, t) for t in lamina + vein], combined=True, oriented=False)))
    vein_curves = curve_tags(model.getBoundary([(2, t) for t in vein], combined=False, oriented=False))
    lamina_curves = curve_tags(model.getBoundary([(2, t) for t in lamina], combined=False, oriented=False))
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


def stretch_vein_cells(spec: LeafSpec, vein: list[int], arrangement=None) -> float | None:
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
        curves = sorted(curve_tags(model.getBoundary([(2, t)], combined=False, oriented=False)))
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


def set_size_field(spec: LeafSpec, vein: list[int], h_edge: float | None = None) -> None:
    """Background size: h_vein (or h_edge, the cell length of a stretched strip) in the strip
    (scaled with R(x), down to TIP_FLOOR, if tapered) and within R(x) of it, then growing by
    spec.mesh_grading per unit distance up to h_lamina."""
    import gmsh

    model, fld = gmsh.model, gmsh.model.mesh.field
    curves = sorted(curve_tags(model.getBoundary([(2, t) for t in vein], combined=True, oriented=False)))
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
        outer = sorted(curve_tags(model.getBoundary(model.getEntities(2), combined=True, oriented=False)))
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

    domain = add_domain(spec)
    lamina, vein = split_regions(spec, domain)
    _tag_physical(lamina, vein)
    set_size_field(spec, vein, stretch_vein_cells(spec, vein))
    gmsh.model.mesh.generate(2)
    if spec.order > 1:
        gmsh.model.mesh.setOrder(spec.order)
