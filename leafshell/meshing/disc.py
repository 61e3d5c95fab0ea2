"""Unstructured triangle meshes of a disc, made with gmsh."""

from __future__ import annotations

from mpi4py import MPI

from leafshell.meshing.gmsh_import import gmsh_session, mesh_from_gmsh

BOUNDARY = 1  # facet tag of the circle r = radius
INSIDE = 1  # cell tag


def disc(radius: float, h: float, *, centre=(0.0, 0.0), comm=MPI.COMM_WORLD):
    """Mesh of the disc |x - centre| <= radius with cells of size about ``h``. Collective.

    Args:
        radius: disc radius (length, any consistent unit).
        h: target cell size (length), 0 < h <= radius.
        centre: (x, y) of the centre (length).
        comm: MPI communicator of the mesh.

    Returns:
        (mesh, facet_tags): the boundary circle tagged BOUNDARY = 1.

    Raises:
        ValueError: radius or h not positive, or h > radius.
    """
    if not (radius > 0 and 0 < h <= radius):
        raise ValueError(f"need radius > 0 and 0 < h <= radius, got radius={radius}, h={h}")
    with gmsh_session("disc") as model:
        if comm.rank == 0:
            surface = model.occ.addDisk(centre[0], centre[1], 0.0, radius, radius)
            model.occ.synchronize()
            model.addPhysicalGroup(2, [surface], INSIDE)
            model.addPhysicalGroup(1, [c for _, c in model.getBoundary([(2, surface)], oriented=False)], BOUNDARY)
            import gmsh

            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            model.mesh.generate(2)
        mesh, _, facet_tags = mesh_from_gmsh(model, comm=comm)
    return mesh, facet_tags
