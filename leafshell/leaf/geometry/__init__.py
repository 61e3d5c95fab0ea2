"""Leaf geometry: gmsh meshes of the lamina with its midvein strip, and outline helpers.

Cell tags LAMINA=1 and MIDVEIN=2; facet tags EDGE=1 (outer boundary) and INTERFACE=2
(the strip edges y = +-R(x)). Lengths are in the user's unit.
"""

from leafshell.leaf.geometry.leaf_mesh import LeafMesh, leaf_mesh
from leafshell.leaf.geometry.spec import EDGE, INTERFACE, LAMINA, MIDVEIN, REGION_NAMES, LeafSpec, leaf_spec
from leafshell.leaf.geometry.outline import ovate_outline, signed_area

__all__ = ["EDGE", "INTERFACE", "LAMINA", "MIDVEIN", "REGION_NAMES", "LeafMesh", "LeafSpec", "leaf_mesh",
           "leaf_spec", "ovate_outline", "signed_area"]
