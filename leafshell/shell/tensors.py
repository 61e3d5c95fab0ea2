"""Surface geometry in UFL: normal, metric, curvature, the elastic norm of the paper.

All tensors are components in the parameter coordinates xi = (xi_1, xi_2) of the mesh.
"""

from __future__ import annotations

import ufl
import ufl.geometry


def metric(F):
    """First fundamental form a = F^T F of a 3x2 tangent map F = grad(phi)."""
    return F.T * F


def unit_normal(F):
    """n = (phi_,1 x phi_,2) / |phi_,1 x phi_,2|."""
    c = ufl.cross(F[:, 0], F[:, 1])
    return c / ufl.sqrt(ufl.dot(c, c))


def curvature(phi, n):
    """Second fundamental form b_ab = n . phi_,ab (phi a 3-vector UFL expression)."""
    H = ufl.grad(ufl.grad(phi))  # 3 x 2 x 2
    return ufl.as_matrix([[ufl.dot(n, H[:, a, b]) for b in range(2)] for a in range(2)])


def elastic_norm_sq(T, abar_inv, nu):
    """|T|^2 = nu tr^2(abar^-1 T) + (1 - nu) tr((abar^-1 T)^2)  (paper, eq. totalEnergy0)."""
    A = abar_inv * T
    return nu * ufl.tr(A) ** 2 + (1 - nu) * ufl.tr(A * A)


def stress_like(T, abar_inv, nu):
    """Derivative of |T|^2 / 2 with respect to T (contravariant): nu tr(abar^-1 T) abar^-1 + (1 - nu) abar^-1 T abar^-1."""
    return nu * ufl.tr(abar_inv * T) * abar_inv + (1 - nu) * abar_inv * T * abar_inv


def surface_frame(F0):
    """Orthonormal frame (t1, t2, n0) of a reference surface: t1 along phi0_,1."""
    t1 = F0[:, 0] / ufl.sqrt(ufl.dot(F0[:, 0], F0[:, 0]))
    n0 = unit_normal(F0)
    t2 = ufl.cross(n0, t1)
    return t1, t2, n0


def surface_cell_diameter(mesh, F0):
    """Longest edge of each triangle measured on the reference surface, sqrt(e . a0 e) with
    a0 = F0^T F0 at the evaluation point (the cell's diameter on a flat, unstretched reference;
    the same for any affine reparameterisation of a curved one)."""
    edges = ufl.geometry.CellEdgeVectors(mesh)
    a0 = metric(F0)
    lengths = [ufl.sqrt(ufl.dot(edges[i, :], a0 * edges[i, :])) for i in range(3)]
    return ufl.max_value(lengths[0], ufl.max_value(lengths[1], lengths[2]))
