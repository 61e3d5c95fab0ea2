"""Membrane strain interpolated into the Regge space (Neunteufel & Schoeberl 2021), koiter P2.

Membrane locking of C0 displacement elements on curved states: the full membrane strain
E(u) = (a - a0) / 2 of a P2 displacement cannot vanish for most bending modes, so a thin
shell's energy is dominated by spurious stretching. Interpolating E into the Regge space
Reg_1 (piecewise linear symmetric tensors with continuous tangential-tangential components)
relaxes exactly the constraints that lock while keeping the energy consistent.

The canonical Regge_1 interpolant is defined cell by cell by
- the tangential-tangential moments of E against P1 on each edge (2 per edge), here the
  values t.E.t at the edge's two Gauss points (the same numbers while t.E.t is at most
  quadratic along the edge, as it is for P2 on a flat reference and affine cells; on curved
  references E is not polynomial and the values approximate the moments), and
- the cell mean of E (3 components), by the three-point rule of degree 2.
E at those nine points of the cell comes from its value at the quadrature point: on an
affine cell grad u of a P2 field is linear, so grad u(p) = grad u(x) + grad grad u (p - x)
exactly; the reference's slope at p is evaluated from phi0 itself (smooth references) or
from its own Taylor expansion (Lagrange graph references). p - x = J (P - X) with P the
point on the reference cell and X the quadrature point's reference coordinate, held by a
discontinuous P1 field (UFL's CellCoordinate is not compiled by FFCx).

The interpolant is formed on the reference cell (covariant components J^T E J) and mapped
back. Only the displacement's strain (a - a0) / 2 is interpolated; the target's own part
a0 - abar is kept as it is. That is consistent (a state with a = abar has no stretching
energy) when abar - a0 is linear on every cell: compatible shells (abar = a0) and the leaf's
step shrinkage of a flat reference (constant per cell). For other targets (a smooth
shrinkage profile, an imperfect reference shrunk) a stress-free state would keep the
residual strain (I - Pi)(abar - a0); the leaf refuses those combinations.
Triangles with affine geometry only (checked).
"""

from __future__ import annotations

import math

import numpy as np
import ufl

_G = 0.5 / math.sqrt(3.0)
_VERTICES = ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0))
_EDGES = ((1, 2), (2, 0), (0, 1))
_INTERIOR = ((1 / 6, 1 / 6), (2 / 3, 1 / 6), (1 / 6, 2 / 3))


def _edge_points():
    """[(point, tangent)] of the six edge Gauss points of the reference triangle."""
    out = []
    for a, b in _EDGES:
        A, B = np.array(_VERTICES[a]), np.array(_VERTICES[b])
        for s in (0.5 - _G, 0.5 + _G):
            out.append((A + s * (B - A), B - A))
    return out


def _barycentric(P):
    return np.array([1.0 - P[0] - P[1], P[0], P[1]])


def _interpolation_matrix() -> np.ndarray:
    """(9, 9) map from the nine dof values (six edge t.E.t, three mean components) to the
    vertex values (T_v00, T_v01, T_v11 for v = 0, 1, 2) of the P1 tensor field."""
    M = np.zeros((9, 9))
    for row, (P, t) in enumerate(_edge_points()):
        lam = _barycentric(P)
        for v in range(3):
            M[row, 3 * v: 3 * v + 3] = lam[v] * np.array([t[0] ** 2, 2 * t[0] * t[1], t[1] ** 2])
    for c in range(3):
        for v in range(3):
            M[6 + c, 3 * v + c] = 1.0 / 3.0
    return np.linalg.inv(M)


MINV = _interpolation_matrix()


def reference_coordinates(mesh):
    """Discontinuous P1 2-vector field equal to the reference-cell coordinate X in every cell."""
    from leafshell.runtime.compat import dolfinx

    check_mesh(mesh)
    V = dolfinx.fem.functionspace(mesh, ("Discontinuous Lagrange", 1, (2,)))
    X = dolfinx.fem.Function(V, name="reference_coordinate")
    dofs = V.dofmap.list
    values = X.x.array.reshape(-1, 2)
    for v, (X0, X1) in enumerate(_VERTICES):
        values[dofs[:, v], 0] = X0
        values[dofs[:, v], 1] = X1
    X.x.scatter_forward()
    return X


def _taylor(G, d):
    """G + grad G . d for a 3x2 UFL field G: its value at the offset d (exact for G linear)."""
    H = ufl.grad(G)
    return G + ufl.as_tensor([[sum(H[i, a, b] * d[b] for b in range(2)) for a in range(2)] for i in range(3)])


def _reference_slope(ctx, reference, d):
    """F0 at the point x + d (d a 2-vector UFL offset in the parameter plane)."""
    if ctx.flat:
        return ctx.F0
    if ctx.smooth and reference is not None:
        p = ufl.variable(ctx.x + d)
        return ufl.diff(reference(p), p)
    return _taylor(ctx.F0, d)


def check_mesh(mesh):
    """ValueError unless ``mesh`` is of affine triangles (the exact Taylor step needs both)."""
    from leafshell.runtime.compat import dolfinx, geometry_degree

    degree = geometry_degree(mesh)
    if mesh.topology.cell_type != dolfinx.mesh.CellType.triangle or degree != 1:
        raise ValueError("koiter membrane='regge' needs a mesh of affine (straight-sided) triangles, got "
                         f"{mesh.topology.cell_type.name} cells of geometry degree {degree}")


def regge_metric(ctx, u, X, reference=None):
    """a_h = a0 + 2 Pi E(u): the metric whose stretching energy is the Regge-interpolated
    membrane strain's (u a P2 displacement on affine triangles; X from reference_coordinates)."""
    J = ufl.Jacobian(ctx.mesh)
    K = ufl.JacobianInverse(ctx.mesh)
    Gu = ufl.grad(u)

    def strain_ref(P):
        d = J * (ufl.as_vector(list(P)) - X)
        du = _taylor(Gu, d)
        F0 = _reference_slope(ctx, reference, d)
        E = 0.5 * (F0.T * du + du.T * F0) + 0.5 * du.T * du
        return J.T * E * J

    dofs = []
    for P, t in _edge_points():
        tt = ufl.as_vector(list(t))
        dofs.append(ufl.dot(tt, strain_ref(P) * tt))
    interior = [strain_ref(P) for P in _INTERIOR]
    mean = sum(interior[1:], interior[0]) / 3.0
    dofs += [mean[0, 0], mean[0, 1], mean[1, 1]]
    vertex = [[sum(float(MINV[3 * v + c, i]) * dofs[i] for i in range(9) if abs(MINV[3 * v + c, i]) > 1e-12)
               for c in range(3)] for v in range(3)]
    lam = [1 - X[0] - X[1], X[0], X[1]]
    comp = [sum(lam[v] * vertex[v][c] for v in range(3)) for c in range(3)]
    E_ref = ufl.as_matrix([[comp[0], comp[1]], [comp[1], comp[2]]])
    return ctx.F0.T * ctx.F0 + 2 * K.T * E_ref * K
