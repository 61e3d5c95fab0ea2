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
from dataclasses import dataclass, field

import numpy as np
from mpi4py import MPI

from leafshell.runtime import compat
from leafshell.runtime.compat import dolfinx
from leafshell.leaf.geometry.gmsh_model import build_model
from leafshell.meshing.gmsh_import import MESH_ALGORITHM, gmsh_session
from leafshell.leaf.geometry.spec import (MIN_ACROSS, EDGE, INTERFACE, LAMINA, MESH_GRADING, MIDVEIN, REGION_NAMES, SHAPES,
                                     TIP_FLOOR, LeafSpec, leaf_spec)
from leafshell.leaf.geometry.strip import band_polygon, guide_polylines

__all__ = ["EDGE", "INTERFACE", "LAMINA", "MESH_ALGORITHM", "MESH_GRADING", "MIDVEIN", "REGION_NAMES", "SHAPES",
           "TIP_FLOOR", "LeafMesh", "LeafSpec", "band_polygon", "build_model", "guide_polylines", "leaf_mesh",
           "leaf_spec"]


def gmsh_to_dolfinx(spec: LeafSpec, comm, build=None):
    """Mesh on rank 0 of ``comm`` with ``build(spec)`` (default build_model) and distribute;
    every rank raises if gmsh failed."""
    build = build or build_model  # looked up at the call (a test replaces build_model)
    model, error = None, None
    with contextlib.ExitStack() as stack:
        if comm.rank == 0:
            try:
                model = stack.enter_context(gmsh_session("leaf"))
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

    Lengths are in the user's unit. Methods reducing over ranks must be called on every rank.

    Attributes:
        mesh: the dolfinx mesh (ghost mode shared_facet).
        cell_tags: MeshTags of the cells, LAMINA=1 and MIDVEIN=2.
        facet_tags: MeshTags of the facets, EDGE=1 (outer boundary) and INTERFACE=2 (y = +-R(x)).
        W: width (y).
        L: length (x).
        R: the constant strip half-width (None if ``taper`` is set).
        taper: (R_base, R_tip) of a tapered strip, else None.
        shape: "rectangle", "ellipse" or "outline".
        spec: the LeafSpec the mesh was made from.
        region_names: {cell tag: name} for ShellProblem(region_names=...).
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
        """Strip half-width R(x), constant beyond the midvein's ends.

        Args:
            x: array-like of x-coordinates (the mesh's length unit).

        Returns:
            R(x), a float array of the shape of ``x``.
        """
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
        """Smallest and largest cell diameter (longest vertex-to-vertex distance); collective.

        Returns:
            (min, max) over all cells of all ranks, in the mesh's length unit.
        """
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

        Returns:
            The bound (a float; inf if no midvein cell is counted).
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
        """Global number of cells (no communication).

        Returns:
            The number of cells over all ranks.
        """
        return self.mesh.topology.index_map(self.mesh.topology.dim).size_global

    def num_vertices(self) -> int:
        """Global number of vertices (no communication).

        Returns:
            The number of vertices over all ranks.
        """
        return self.mesh.topology.index_map(0).size_global

    def describe(self) -> str:
        """A one-line description of the mesh. Collective (every rank must call it).

        Returns:
            Shape and sizes, global cells and vertices, cell size range and cells across the
            vein; the same string on every rank.
        """
        lo, hi = self.cell_size_range()
        width = f"R={self.R:g}" if self.taper is None else f"taper R={self.taper[0]:g}->{self.taper[1]:g}"
        return (f"{self.shape} leaf W={self.W:g} L={self.L:g} {width}: {self.num_cells()} cells, "
                f"{self.num_vertices()} vertices (global), cell size {lo:.3g}..{hi:.3g}, "
                f">= {self.cells_across_vein():.3g} cells across the midvein")


def leaf_mesh(*, W=None, L=None, R=None, shape="rectangle", h_lamina, h_vein=None, taper=None, outline=None,
              cells_across_vein=MIN_ACROSS, comm=MPI.COMM_WORLD, order=1, mesh_grading=MESH_GRADING,
              vein_cell_aspect=1.0, h_edge=None) -> LeafMesh:
    """Triangle mesh of a leaf: lamina (cell tag LAMINA=1) with the midvein strip |y| < R(x) (MIDVEIN=2).

    Facets: EDGE=1 on the outer boundary, INTERFACE=2 on y = +-R(x) (interior facets). Ghost mode
    is shared_facet. The strip is split into ceil(2 R_max / h_vein) >= cells_across_vein layers
    by guide lines y = c R(x) that are mesh edges (untagged), so every line across the strip
    crosses at least that many cells. gmsh meshes on rank 0 of ``comm``: collective. The caller
    checks that the mesh is fine enough for its physics (e.g. the boundary layer next to the
    midvein).

    Args:
        W: width (y) of the rectangle, or the y axis of the ellipse (shape="ellipse"); with
            ``outline`` it defaults to its bounding box and only describes it. Lengths here and
            below in any consistent unit (e.g. mm).
        L: length (x) of the rectangle or the ellipse's x axis (with ``outline``, as ``W``).
        R: constant strip half-width (give R or ``taper``).
        shape: "rectangle" or "ellipse".
        h_lamina: mesh size far from the midvein.
        h_vein: size in and within R of the strip (default 2 R / cells_across_vein; in a tapered
            strip 2 R_max / cells_across_vein, scaled with R(x)); sizes grow by ``mesh_grading``
            per unit distance in between.
        taper: (R_base, R_tip) for a linear half-width from the base (x = -L/2, or the outline's
            left crossing of the x-axis) to the tip (R_tip may be 0: the strip then ends in a point).
        outline: an (n, 2) closed polyline containing the origin, instead of ``shape``.
        cells_across_vein: least number of cells across the strip, an integer >= 4.
        comm: MPI communicator of the mesh.
        order: geometric order (1 or 2).
        mesh_grading: increase of the mesh size per unit distance (default MESH_GRADING).
        vein_cell_aspect: >= 1; above 1 the layers of a constant-width strip through a rectangle
            or an ellipse become structured bands of cells vein_cell_aspect times longer along the
            strip than across it, and the lamina next to the strip starts from that longer size
            (far fewer cells; a tapered strip or an outline whose layers are not four-sided bands
            stays isotropic).
        h_edge: if given, the cell size at the outer edge (where edge waves live), growing by
            ``mesh_grading`` per unit distance from it up to h_lamina.

    Returns:
        The LeafMesh: the dolfinx mesh, its cell and facet tags, the sizes and the LeafSpec.

    Raises:
        ValueError: before any gmsh call, for parameters that cannot work (see :func:`leaf_spec`).
        RuntimeError: on every rank, if gmsh fails.
    """
    spec = leaf_spec(W=W, L=L, R=R, shape=shape, h_lamina=h_lamina, h_vein=h_vein, taper=taper,
                     outline=outline, cells_across_vein=cells_across_vein, order=order, mesh_grading=mesh_grading,
                     vein_cell_aspect=vein_cell_aspect, h_edge=h_edge)
    mesh, cell_tags, facet_tags = gmsh_to_dolfinx(spec, comm)
    return LeafMesh(mesh, cell_tags, facet_tags, spec.W, spec.L, spec.R, spec.taper, spec.shape, spec)
