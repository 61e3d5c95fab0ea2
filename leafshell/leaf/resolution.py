"""Does the mesh carry the physics? The edge waves a leaf will form against its edge cells.

The paper's scaling for the wavy edge of a folding leaf (section "Scaling Argument for Wavy
Configurations"): lambda(eps0) ~ h^(2/3) eps0^(-1/2) W^(1/3) (prefactor 1: the paper's rough
estimate; lengths in the caller's unit), shortest at the largest strain eps0_max. A P2 mesh
resolves a wave with CELLS_PER_WAVE cells per wavelength. Edge cells coarser than that give a
warning before the run starts: the states it finds are honest, but past the waves' onset they
are this mesh's, without the paper's short edge waves (refine the lamina, h_lamina, or grade
it less, mesh_grading). The critical mode itself is a global mode (C-curl, S-curl or fold,
as long as the leaf) that any leaf mesh resolves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

from leafshell.runtime.compat import dolfinx

CRITICAL_PREFACTOR = 80.0  # eps0_c / (h/W)^2 of the Fig. 3 leaf (4.6e-3 at h/W = 7.5e-3)
CELLS_PER_WAVE = 4.0


def edge_wavelength(h: float, W: float, eps0: float) -> float:
    """The paper's edge-wave length (prefactor 1, a rough estimate).

    Args:
        h: lamina thickness (length, e.g. mm).
        W: lamina width (same unit).
        eps0: shrinkage (dimensionless, > 0).

    Returns:
        h^(2/3) eps0^(-1/2) W^(1/3), in the unit of h and W.
    """
    return h ** (2.0 / 3.0) * eps0 ** -0.5 * W ** (1.0 / 3.0)


def critical_strain_estimate(h: float, W: float) -> float:
    """eps0_c ~ CRITICAL_PREFACTOR (h/W)^2 (paper eq. CritStrainScaling)."""
    return CRITICAL_PREFACTOR * (h / W) ** 2


def edge_cell_size(leaf_mesh, edge_tag) -> float:
    """Longest mesh edge on the outer boundary (facets tagged ``edge_tag``): the resolution of
    a wave along the edge; collective."""
    mesh = leaf_mesh.mesh
    facets = leaf_mesh.facet_tags.find(edge_tag)
    n_owned = mesh.topology.index_map(mesh.topology.dim - 1).size_local
    facets = facets[facets < n_owned].astype(np.int32)
    local = 0.0
    if len(facets):
        nodes = dolfinx.mesh.entities_to_geometry(mesh, mesh.topology.dim - 1, facets)
        x = mesh.geometry.x[nodes[:, :2]]
        local = float(np.linalg.norm(x[:, 0] - x[:, 1], axis=1).max())
    return mesh.comm.allreduce(local, op=MPI.MAX)


@dataclass
class Resolution:
    """The edge-wave length expected at eps0_max and the edge cells that must carry it."""

    edge_wavelength: float
    edge_cell: float

    @property
    def edge_resolved(self) -> bool:
        """Whether the edge cells carry CELLS_PER_WAVE cells per edge wave."""
        return self.edge_wavelength >= CELLS_PER_WAVE * self.edge_cell

    def warnings(self) -> list[str]:
        """The warnings to show before a run.

        Returns:
            One sentence if the edge waves are not resolved, else none.
        """
        if self.edge_resolved:
            return []
        return [f"edge waves (lambda ~ h^(2/3) eps0^(-1/2) W^(1/3) = {self.edge_wavelength:.3g} at eps0_max) are not "
                f"resolved by edge cells of {self.edge_cell:.3g} ({CELLS_PER_WAVE:g} per wave need cells <= "
                f"{self.edge_wavelength / CELLS_PER_WAVE:.3g}): states past their onset are this mesh's, without "
                f"the paper's short edge waves"]


def mesh_resolution(leaf) -> Resolution:
    """Resolution of a built leaf (leafshell.leaf.scenario.Leaf) on its own mesh; collective."""
    from leafshell.leaf.geometry.spec import EDGE

    c, lm = leaf.config, leaf.mesh
    eps = max(c.eps0_max, critical_strain_estimate(c.h, lm.W))
    return Resolution(edge_wavelength(c.h, lm.W, eps), edge_cell_size(lm, EDGE))
