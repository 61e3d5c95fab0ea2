"""Meshes of parameter domains: structured rectangles, gmsh discs, and any gmsh model.

The leaf's own meshes (lamina, midvein strip, graded edges) are in :mod:`leafshell.leaf.geometry`.
Every mesh here has ghost mode shared_facet, which interior-facet integrals need in parallel.
"""

from leafshell.meshing.disc import BOUNDARY, disc
from leafshell.meshing.gmsh_import import gmsh_session, mesh_from_gmsh
from leafshell.meshing.extent import mesh_size
from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, TOP, rectangle

__all__ = ["rectangle", "LEFT", "RIGHT", "BOTTOM", "TOP", "disc", "BOUNDARY", "mesh_from_gmsh", "gmsh_session",
           "mesh_size"]
