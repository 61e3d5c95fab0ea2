"""Meshes from gmsh models: a quiet, reproducible gmsh session, and its mesh brought into dolfinx.

The leaf's recipes (leafshell.leaf.geometry) and :func:`leafshell.meshing.disc` build on these.
"""

from __future__ import annotations

import contextlib
import os

from mpi4py import MPI

from leafshell.runtime.compat import gmsh_model_to_mesh, shared_facet_partitioner

MESH_ALGORITHM = 6  # gmsh Frontal-Delaunay (triangles)


def _gmsh_options() -> dict:
    verbose = os.environ.get("LEAFSHELL_GMSH_VERBOSE", "") == "1"
    return {"General.Terminal": 1 if verbose else 0, "General.NumThreads": 1, "Mesh.MaxNumThreads2D": 1,
            "Mesh.Algorithm": MESH_ALGORITHM, "Mesh.RandomSeed": 1, "Mesh.RecombineAll": 0,
            "Mesh.MeshSizeFromPoints": 0, "Mesh.MeshSizeFromCurvature": 0, "Mesh.MeshSizeExtendFromBoundary": 0,
            "Mesh.MeshSizeMin": 0, "Mesh.MeshSizeMax": 1e22, "Mesh.ElementOrder": 1}


@contextlib.contextmanager
def gmsh_session(name: str):
    """A fresh gmsh model with fixed, quiet options (one thread, seeded, triangles, no size
    from points or curvature); restores gmsh's previous state afterwards.

    Initialises gmsh (without reading user config files) unless it is already running, in
    which case the caller's models and option values are left as they were.
    ``LEAFSHELL_GMSH_VERBOSE=1`` lets gmsh print.

    Args:
        name: name of the gmsh model added for the session.

    Returns:
        A context manager yielding ``gmsh.model`` (the new model is current inside it).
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


def mesh_from_gmsh(model, *, comm=MPI.COMM_WORLD, rank: int = 0, gdim: int = 2):
    """A dolfinx mesh of a gmsh model, partitioned with ghost mode shared_facet. Collective.

    Args:
        model: a gmsh model (``gmsh.model``) holding a 2D mesh and physical groups, built on
            ``rank`` (only ``rank``'s model is read).
        comm: MPI communicator of the mesh.
        rank: the rank whose gmsh model is read.
        gdim: geometric dimension of the mesh's points (2 for a parameter domain).

    Returns:
        (mesh, cell_tags, facet_tags), tagged by the model's physical groups. The caller
        checks that the groups it needs exist (an untagged model gives empty tags).
    """
    return gmsh_model_to_mesh(model, comm, rank, gdim=gdim, partitioner=shared_facet_partitioner())
