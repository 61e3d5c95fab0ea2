"""Leaf mesh parameters: the checked :class:`LeafSpec` built by :func:`leaf_spec`, and the tags.

Region and facet tags, and the sizes of the mesh recipe, shared by the gmsh model
(leafshell.leaf.geometry.gmsh_model) and the mesh (leafshell.leaf.geometry.leaf_mesh). Lengths are in
the caller's unit. Parameters are checked here (ValueError), without any gmsh call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leafshell.leaf.geometry import outline as poly

LAMINA, MIDVEIN = 1, 2  # cell tags
EDGE, INTERFACE = 1, 2  # facet tags: outer boundary; lamina-midvein interface (interior facets)
REGION_NAMES = {LAMINA: "lamina", MIDVEIN: "midvein"}
SHAPES = ("rectangle", "ellipse")

MESH_GRADING = 0.2  # increase of the mesh size per unit distance away from the midvein
TIP_FLOOR = 0.25  # a tapered strip keeps its layers (and cell size ~ R(x)) while R(x) >= TIP_FLOOR * R_max
MIN_ACROSS = 4


@dataclass(frozen=True)
class LeafSpec:
    """Checked leaf parameters (lengths in the user's unit); build one with :func:`leaf_spec`.

    Attributes:
        shape: "rectangle", "ellipse" or "outline".
        W: width, across the midvein (y).
        L: length, along the midvein (x).
        R_base: midvein half-width at ``x_base``.
        R_tip: midvein half-width at ``x_tip`` (R_base for a constant strip).
        tapered: whether R(x) varies (the spec came with ``taper``).
        x_base: the midvein's end on the x-axis at the base; R(x) stays R_base before it.
        x_tip: its end at the tip; R(x) stays R_tip beyond it.
        h_lamina: mesh size far from the midvein.
        h_vein: mesh size in the strip (resolved, at most h_lamina).
        cells_across_vein: the least number of cells across the strip asked for (>= 4).
        vein_layers: the number of layers the strip is split into (>= cells_across_vein).
        order: geometric order of the triangles (1 or 2).
        outline: the (n, 2) polygon for shape "outline", else None.
        mesh_grading: increase of the mesh size per unit distance.
        vein_cell_aspect: cell length along the strip / across it (>= 1).
        h_edge: cell size at the outer edge (None: no edge refinement).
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
        """The largest half-width of the strip, max(R_base, R_tip)."""
        return max(self.R_base, self.R_tip)

    @property
    def R(self) -> float | None:
        """The constant half-width, or None for a tapered strip."""
        return None if self.tapered else self.R_base

    @property
    def taper(self) -> tuple[float, float] | None:
        """(R_base, R_tip) for a tapered strip, None for a constant one."""
        return (self.R_base, self.R_tip) if self.tapered else None

    def radius(self, x):
        """Half-width R(x) of the midvein strip at x, constant beyond its ends.

        Args:
            x: array-like of x-coordinates (the spec's length unit).

        Returns:
            R(x), a float array of the shape of ``x``.
        """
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
              cells_across_vein=MIN_ACROSS, order=1, mesh_grading=MESH_GRADING, vein_cell_aspect=1.0,
              h_edge=None) -> LeafSpec:
    """Check the leaf parameters of :func:`leaf_mesh` and return them as a :class:`LeafSpec`. No gmsh call.

    Args:
        W: width (y), as in :func:`leaf_mesh` (lengths here and below in any consistent unit,
            e.g. mm).
        L: length (x).
        R: constant strip half-width (give R or ``taper``).
        shape: "rectangle" or "ellipse" (or "outline" with ``outline``).
        h_lamina: mesh size far from the midvein.
        h_vein: mesh size in the strip (None: 2 R_max / cells_across_vein).
        taper: (R_base, R_tip) of a linearly tapered strip.
        outline: an (n, 2) closed polyline containing the origin.
        cells_across_vein: least number of cells across the strip.
        order: geometric order (1 or 2).
        mesh_grading: increase of the mesh size per unit distance.
        vein_cell_aspect: cell length along the strip / across it.
        h_edge: cell size at the outer edge (None: no edge refinement).

    Returns:
        The LeafSpec: the checked values (lengths as floats), h_vein resolved (its default, at most
        h_lamina), vein_layers = max(cells_across_vein, ceil(2 R_max / h_vein)), the midvein's
        ends x_base and x_tip, and h_edge at most h_lamina.

    Raises:
        ValueError: with the reason, for anything gmsh could not mesh as asked: a length that is
            not positive, R and taper both or neither, a strip that leaves no lamina on a side,
            h_vein too coarse for cells_across_vein cells across the strip, cells_across_vein
            not an integer >= 4, order not 1 or 2, vein_cell_aspect below 1, an unknown shape,
            an outline that is not a simple polygon with the origin strictly inside (or comes with
            shape='ellipse').
    """
    if isinstance(cells_across_vein, bool) or not isinstance(cells_across_vein, (int, np.integer)) \
            or cells_across_vein < MIN_ACROSS:
        raise ValueError(f"cells_across_vein must be an integer >= {MIN_ACROSS}, got {cells_across_vein!r}")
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
