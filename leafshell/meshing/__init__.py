"""Meshes of parameter domains: simple structured ones here, gmsh leaf recipes in geometry."""
