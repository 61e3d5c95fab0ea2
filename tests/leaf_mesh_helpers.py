"""Integrals over a leaf mesh and the paper's leaf, shared by tests/test_geometry.py and tests/test_leaf_mesh_build.py."""

import numpy as np
import ufl
from mpi4py import MPI

from leafshell.runtime import compat
from leafshell.runtime.compat import dolfinx
from leafshell.leaf.geometry import EDGE, INTERFACE

W, L, R, H = 10.0, 20.0, 0.25, 0.5  # the paper's leaf; h_lamina = H


def _const(lm):
    return dolfinx.fem.Constant(lm.mesh, compat.scalar_type()(1.0))


def _total(lm, integrand):
    value = dolfinx.fem.assemble_scalar(dolfinx.fem.form(integrand))
    return lm.mesh.comm.allreduce(float(np.real(value)), op=MPI.SUM)


def area(lm, tag=None):
    """Area of region ``tag`` (all cells if None), assembled over all ranks."""
    dx = ufl.Measure("dx", domain=lm.mesh, subdomain_data=lm.cell_tags)
    return _total(lm, _const(lm) * (dx if tag is None else dx(tag)))


def edge_length(lm):
    ds = ufl.Measure("ds", domain=lm.mesh, subdomain_data=lm.facet_tags)
    return _total(lm, _const(lm) * ds(EDGE))


def interface_length(lm):
    dS = ufl.Measure("dS", domain=lm.mesh, subdomain_data=lm.facet_tags)
    return _total(lm, _const(lm) * dS(INTERFACE))
