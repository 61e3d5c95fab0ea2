"""Naghdi (5-parameter) shell: [P2 + cubic bubble]^3 displacement, [P2]^2 director angles.

The director d = cos(b1) sin(b2) t1 - sin(b1) t2 + cos(b1) cos(b2) n0 in the reference frame
(t1 along phi0_,1, t2 = n0 x t1): b2 turns n0 about t2 (towards t1), b1 about t1 (towards
-t2). Strains: a = F^T F, b = -sym(F^T grad d), gamma = F^T d. Partial selective reduced
integration (Arnold & Brezzi) against membrane and shear locking: a share
alpha = min(1, h^2 / h_cell^2) of the membrane and shear energies is integrated fully
(degree 4), the rest reduced (degree 2); h_cell is the cell's diameter on the reference
surface (the same for any affine reparameterisation). Singular at b1 = +-pi/2.
"""

from __future__ import annotations

import basix.ufl
import ufl

from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.models.base import CellTerm, ModelTerms
from leafshell.shell.tensors import metric, surface_frame


class NaghdiModel:
    """Nonlinear Naghdi shell with PSRI. full/reduced: quadrature degrees (4 and 2)."""

    name = "naghdi"
    has_shear = True

    def __init__(self, full: int = 4, reduced: int = 2):
        self.full = int(full)
        self.reduced = int(reduced)

    def element(self, mesh):
        """The basix element of the state: [P2 + B3]^3 displacement and P2^2 rotations."""
        cell = mesh.basix_cell()
        P2 = basix.ufl.element("Lagrange", cell, 2)
        B3 = basix.ufl.element("Bubble", cell, 3)
        P2B3 = basix.ufl.enriched_element([P2, B3])
        return basix.ufl.mixed_element([basix.ufl.blocked_element(P2B3, shape=(3,)), basix.ufl.blocked_element(P2, shape=(2,))])

    def displacement(self, q):
        """The displacement part of the state q (a UFL 3-vector)."""
        return ufl.as_vector([q[0], q[1], q[2]])

    def rotation(self, q):
        """The two rotation angles of the director, of the state q."""
        return ufl.as_vector([q[3], q[4]])

    def displacement_subspace(self, V, i):
        """The sub-space of displacement component ``i`` (0: x, 1: y, 2: z) of V."""
        return V.sub(0).sub(i)

    def state_layout(self, V):
        """[(sub-space, number of components)] covering the whole state."""
        return [(V.sub(0), 3), (V.sub(1), 2)]

    def director(self, ctx, beta):
        """The unit director for the rotation angles ``beta`` in the reference frame (t1, t2, n0)."""
        t1, t2, n0 = surface_frame(ctx.F0)
        return ufl.cos(beta[0]) * ufl.sin(beta[1]) * t1 - ufl.sin(beta[0]) * t2 + ufl.cos(beta[0]) * ufl.cos(beta[1]) * n0

    def kinematics(self, ctx, q):
        """(metric a, curvature b, shear strain F^T d) of the state q."""
        F = ctx.F0 + ufl.grad(self.displacement(q))
        d = self.director(ctx, self.rotation(q))
        gd = ufl.grad(d)
        b = -0.5 * (F.T * gd + gd.T * F)
        return metric(F), b, F.T * d

    def terms(self, ctx, q, conditions) -> ModelTerms:
        """The energy terms of naghdi's shell (stretching and shear with PSRI, bending, conditions)."""
        a, b, gamma = self.kinematics(ctx, q)
        mu = ctx.E / (2 * (1 + ctx.nu))
        shear = 0.5 * ctx.shear_factor * mu * ctx.h * ufl.dot(gamma, ctx.abar_inv * gamma) * ctx.J
        stretch = ctx.stretching_density(a)
        alpha = ctx.psri_share()
        out = ModelTerms()
        out.cells.append(CellTerm("bending", ctx.bending_density(b), self.full))
        out.cells.append(CellTerm("stretching", alpha * stretch, self.full))
        out.cells.append(CellTerm("stretching", (1 - alpha) * stretch, self.reduced))
        out.cells.append(CellTerm("shear", alpha * shear, self.full))
        out.cells.append(CellTerm("shear", (1 - alpha) * shear, self.reduced))
        for c in conditions:
            if not isinstance(c, (Clamped, SimplySupported, Symmetry, FixedComponents, FreeFloating)):
                raise TypeError(f"naghdi: unsupported condition {c!r}")
        return out

    def rotation_dirichlet(self, V, c, ctx, edge_mean):
        """Sub-spaces of the angles to fix on the edge: both when clamped; for symmetry the
        angle that turns d out of the plane (b2 when the plane normal is along t1, b1 along t2).

        edge_mean(expr, tag) must return the mean of a UFL scalar over the tagged edge.
        """
        if isinstance(c, Clamped):
            return [V.sub(1).sub(0), V.sub(1).sub(1)]
        if isinstance(c, Symmetry):
            t1, t2, _ = surface_frame(ctx.F0)
            m = ufl.as_vector(c.normal)
            if edge_mean(ufl.dot(t1, m) ** 2, c.tag) > 1 - 1e-8:
                return [V.sub(1).sub(1)]
            if edge_mean(ufl.dot(t2, m) ** 2, c.tag) > 1 - 1e-8:
                return [V.sub(1).sub(0)]
            raise ValueError(f"naghdi: symmetry plane normal {c.normal} is along neither frame tangent on edge {c.tag}")
        return []

    def edge_rotation(self, ctx, q, axis, theta_ref):
        """Rotation angle about ``axis`` (parallel to t1 or t2 on the edge): b1 t1.axis + b2 t2.axis."""
        t1, t2, _ = surface_frame(ctx.F0)
        beta = self.rotation(q)
        a = ufl.as_vector(axis)
        return beta[0] * ufl.dot(t1, a) + beta[1] * ufl.dot(t2, a)
