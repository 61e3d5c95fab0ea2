"""The size of a mesh, the length scale that scale-free tolerances are measured in."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI


def mesh_size(mesh) -> float:
    """Diagonal of the mesh's bounding box. Collective.

    Args:
        mesh: a dolfinx mesh (any geometric dimension).

    Returns:
        The diagonal's length (mesh units), the same on every rank.
    """
    x = mesh.geometry.x
    lo = x.min(axis=0) if len(x) else np.full(x.shape[1], np.inf)
    hi = x.max(axis=0) if len(x) else np.full(x.shape[1], -np.inf)
    mesh.comm.Allreduce(MPI.IN_PLACE, lo, op=MPI.MIN)
    mesh.comm.Allreduce(MPI.IN_PLACE, hi, op=MPI.MAX)
    return float(np.linalg.norm(hi - lo))
