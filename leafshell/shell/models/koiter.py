"""Koiter (Kirchhoff-Love) shell: displacement only, C0 Lagrange P2/P3 with interior penalty.

State q = u (3 components); phi = phi0 + u; a = grad(phi)^T grad(phi); b = n . grad grad phi.
No transverse shear, so no shear locking; the C1 requirement of the bending energy is met
weakly on each facet (see interior_penalty).
"""

from __future__ import annotations

import ufl

from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.joint import kink_angle
from leafshell.shell.models import interior_penalty as ip
from leafshell.shell.models.base import ModelTerms
from leafshell.shell.tensors import curvature, metric, unit_normal


class KoiterModel(ip.DisplacementModel):
    """Nonlinear Koiter shell with C0 interior penalty bending.

    Options as DisplacementModel: degree (2 or 3), penalty, quadrature (cells and boundary
    edges, default 2*degree), facet_quadrature (interior facets, default 2*degree - 1);
    membrane: "full" (the membrane strain of the displacement, default) or "regge" (the
    strain interpolated into the Regge space, against membrane locking on curved states;
    degree 2 only: leafshell.shell.models.regge).
    """

    name = "koiter"
    has_shear = False
    MEMBRANES = ("full", "regge")

    def __init__(self, degree: int = 2, penalty: float | None = None, quadrature: int | None = None,
                 facet_quadrature: int | None = None, membrane: str = "full"):
        super().__init__(degree, penalty, quadrature, facet_quadrature)
        if membrane not in self.MEMBRANES:
            raise ValueError(f"koiter: membrane must be one of {self.MEMBRANES}, got {membrane!r}")
        if membrane == "regge" and degree != 2:
            raise ValueError("koiter: membrane='regge' is implemented for degree 2 only")
        self.membrane = membrane
        self._reference_coordinates = None

    def kinematics(self, ctx, q):
        phi = ctx.phi0 + q
        F = ufl.grad(phi)
        n = unit_normal(F)
        return phi, F, n, metric(F), curvature(phi, n)

    def terms(self, ctx, q, conditions) -> ModelTerms:
        phi, F, n, a, b = self.kinematics(ctx, q)
        deg = self.quadrature
        out, alpha = self.cell_terms(ctx, self.membrane_metric(ctx, q, a), b)
        nu_f = ufl.FacetNormal(ctx.mesh)
        navg = ufl.avg(n)
        jump_s = ufl.dot(navg, F("+") * nu_f("+")) + ufl.dot(navg, F("-") * nu_f("-"))
        if not ctx.smooth:  # the reference's own slope jump is stress-free
            n0 = ufl.avg(unit_normal(ctx.F0))
            jump_s -= ufl.dot(n0, ctx.F0("+") * nu_f("+")) + ufl.dot(n0, ctx.F0("-") * nu_f("-"))
        M = ctx.moment(b)
        kink = None
        if ctx.joint is not None:  # the joint's spring acts on the true kink angle
            kink = kink_angle(F, n, nu_f)
            if not ctx.smooth:
                kink -= kink_angle(ctx.F0, unit_normal(ctx.F0), nu_f)
        out.facets.append(ip.interior_terms(ctx, M, jump_s, alpha, self.facet_quadrature, kink))
        for c in conditions:
            slope = self.boundary_slope(ctx, n, c)
            if slope is not None:
                out.facets.append(ip.boundary_terms(ctx, M, slope, alpha, deg, c.tag))
        return out

    def membrane_metric(self, ctx, q, a):
        """The metric whose stretching energy the model integrates: a itself, or (regge)
        a0 + 2 Pi E(q)."""
        if self.membrane == "full":
            return a
        from leafshell.shell.models.regge import reference_coordinates, regge_metric

        X = self._reference_coordinates
        if X is None or X.function_space.mesh is not ctx.mesh:
            X = self._reference_coordinates = reference_coordinates(ctx.mesh)
        return regge_metric(ctx, q, X, ctx.reference)

    def boundary_slope(self, ctx, n, c):
        """Rotation measure to drive to zero on the edge, or None when rotations are free."""
        nu_f = ufl.FacetNormal(ctx.mesh)
        conormal0 = ctx.F0 * nu_f
        if isinstance(c, Clamped):
            return -ufl.dot(n, conormal0)
        if isinstance(c, Symmetry):
            m = ufl.as_vector(c.normal)
            return -ufl.dot(n, m) * ufl.dot(m, conormal0)
        if isinstance(c, (SimplySupported, FixedComponents, FreeFloating)):
            return None
        raise TypeError(f"koiter: unsupported condition {c!r}")

    def rotation_dirichlet(self, V, c, ctx, edge_mean):
        """Rotation dofs to fix strongly: none (rotations are weak in this model)."""
        return []

    def edge_rotation(self, ctx, q, axis, theta_ref):
        """Rotation angle of the edge conormal about ``axis`` (unbranched near theta_ref)."""
        nu_f = ufl.FacetNormal(ctx.mesh)
        F = ufl.grad(ctx.phi0 + q)
        return lifted_angle(F * nu_f, ctx.F0 * nu_f, axis, theta_ref)


def lifted_angle(t_vec, t0_vec, axis, theta_ref):
    """Angle by which t0 turns about ``axis`` into t, as theta_ref + atan2 (no cut within pi of theta_ref)."""
    t = t_vec / ufl.sqrt(ufl.dot(t_vec, t_vec))
    t0 = t0_vec / ufl.sqrt(ufl.dot(t0_vec, t0_vec))
    a = ufl.as_vector(axis)
    c0 = ufl.cross(a, t0)
    t_r = ufl.cos(theta_ref) * t0 + ufl.sin(theta_ref) * c0
    c_r = ufl.cos(theta_ref) * c0 - ufl.sin(theta_ref) * t0
    return theta_ref + ufl.atan2(ufl.dot(t, c_r), ufl.dot(t, t_r))
