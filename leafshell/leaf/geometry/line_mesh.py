"""Gmsh meshes of a leaf whose midvein is a rod on the centre line y = 0 (no midvein region).

The same recipe as leaf_mesh, with the strip |y| < R replaced by a band |y| < band of the
mesh's own choosing: the band is split into an even number of structured layers (so y = 0 is
a line of mesh edges), sizes grade outward from it as in leaf_mesh, and every cell is lamina.
The two layers touching y = 0 have one diagonal direction each, so every interior vertex of
the line has three cells on each side (what the rod's vertex terms need, see
leafshell.shell.rod_line). The mesh does not depend on the rod's radius: R only enters the
rod's stiffness. Rectangles and ellipses only (their layers are four-sided bands).
"""

from __future__ import annotations

from dataclasses import dataclass

from mpi4py import MPI

from leafshell.leaf.geometry.gmsh_model import add_domain, curve_tags, set_size_field, split_regions, stretch_vein_cells
from leafshell.leaf.geometry.leaf_mesh import LeafMesh, gmsh_to_dolfinx
from leafshell.leaf.geometry.spec import EDGE, LAMINA, MESH_GRADING, leaf_spec

SHAPES = ("rectangle", "ellipse")


def _tag_physical(surfaces: list[int]) -> None:
    """Physical groups: every surface LAMINA, the outer boundary EDGE."""
    import gmsh

    model = gmsh.model
    outer = sorted(curve_tags(model.getBoundary([(2, t) for t in surfaces], combined=True, oriented=False)))
    model.addPhysicalGroup(2, surfaces, LAMINA, name="lamina")
    model.addPhysicalGroup(1, outer, EDGE, name="edge")


def _touches_line(t: int, tol: float) -> bool:
    import gmsh

    _, ymin, _, _, ymax, _ = gmsh.model.getBoundingBox(2, t)
    return abs(ymin) < tol or abs(ymax) < tol


def build_line_model(spec) -> None:
    """Build and mesh the leaf with its centre line in the current gmsh model (one rank)."""
    import gmsh

    domain = add_domain(spec)
    lamina, band = split_regions(spec, domain)
    _tag_physical(lamina + band)
    tol = 1e-6 * spec.R_max
    h_edge = stretch_vein_cells(spec, band, lambda t: "Right" if _touches_line(t, tol) else "Alternate")
    if h_edge is None:
        raise ValueError("the layers along the rod's line could not be made structured (they must be four-sided "
                         "bands: a rectangle or an ellipse)")
    set_size_field(spec, band, h_edge)
    gmsh.model.mesh.generate(2)
    if spec.order > 1:
        gmsh.model.mesh.setOrder(spec.order)


@dataclass
class LineLeafMesh(LeafMesh):
    """A leaf mesh with the rod's line y = 0 as mesh edges (cells all LAMINA, facets EDGE).
    ``band`` is the half-width of the structured band around the line (``R`` is None)."""

    band: float = 0.0

    def describe(self) -> str:
        """One line: shape, sizes, the rod band, global cells and vertices, cell sizes. Collective."""
        lo, hi = self.cell_size_range()
        return (f"{self.shape} leaf W={self.W:g} L={self.L:g}, rod on y=0 (band |y| < {self.band:g}, "
                f"{self.spec.vein_layers} structured layers): {self.num_cells()} cells, {self.num_vertices()} "
                f"vertices (global), cell size {lo:.3g}..{hi:.3g}")


def line_mesh(*, W, L, band, shape="rectangle", h_lamina, cells_across_band=4, comm=MPI.COMM_WORLD, order=1,
              mesh_grading=MESH_GRADING, vein_cell_aspect=1.0, h_edge=None) -> LineLeafMesh:
    """Triangle mesh of a W x L rectangle or ellipse (centred at the origin, x along L) whose
    centre line y = 0 is made of mesh edges, for a midvein that is a rod on that line.

    band: half-width of the band of structured layers around the line (length); its
    cells_across_band layers (rounded up to even) are cells 2 band / layers wide and
    vein_cell_aspect times longer along x; sizes grow by ``mesh_grading`` per unit distance up to
    h_lamina. h_edge: as in leaf_mesh (the cell size at the outer edge). Ghost mode
    shared_facet. ValueError for parameters that cannot work (before gmsh) or layers that
    could not be made structured; RuntimeError if gmsh fails.
    """
    if shape not in SHAPES:
        raise ValueError(f"a leaf with a rod midvein is a rectangle or an ellipse, got shape {shape!r}")
    n = int(cells_across_band) + int(cells_across_band) % 2
    spec = leaf_spec(W=W, L=L, R=band, shape=shape, h_lamina=h_lamina, cells_across_vein=n, order=order,
                     mesh_grading=mesh_grading, vein_cell_aspect=vein_cell_aspect, h_edge=h_edge)
    if spec.vein_layers % 2:  # more layers than asked (h_lamina below the layer width): keep y = 0 a mesh line
        spec = leaf_spec(W=W, L=L, R=band, shape=shape, h_lamina=h_lamina, cells_across_vein=spec.vein_layers + 1,
                         order=order, mesh_grading=mesh_grading, vein_cell_aspect=vein_cell_aspect,
                         h_edge=h_edge)
    try:
        mesh, cell_tags, facet_tags = gmsh_to_dolfinx(spec, comm, build_line_model)
    except RuntimeError as exc:
        if "could not be made structured" in str(exc):
            raise ValueError(str(exc).split(": ", 2)[-1]) from None
        raise
    return LineLeafMesh(mesh, cell_tags, facet_tags, spec.W, spec.L, None, None, spec.shape, spec,
                        region_names={LAMINA: "lamina"}, band=float(band))
