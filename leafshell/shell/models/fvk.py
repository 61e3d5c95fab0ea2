"""Foppl-von Karman plate: small slopes on a flat reference, P2 for (u_x, u_y, w).

a ~ I + grad u + grad u^T + grad w (x) grad w, b ~ grad grad w, same elastic norm and targets
as the full models; bending on C0 elements by interior penalty on the jump of dw/dn. Valid
while slopes stay small (onset of buckling, critical strains); cheapest of the three.
"""

from __future__ import annotations

import ufl

from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.models import interior_penalty as ip
from leafshell.shell.models.base import ModelTerms


class FvKModel(ip.DisplacementModel):
    """Foppl-von Karman plate; requires a flat reference surface (phi0 = (x, y, 0))."""

    name = "fvk"
    has_shear = False

    def kinematics(self, ctx, q):
        """(a, b): the metric a = I + grad u + grad u^T + grad w (x) grad w and the curvature b = grad grad w
        (u the in-plane displacement, w the deflection)."""
        uin = ufl.as_vector([q[0], q[1]])
        gw = ufl.grad(q[2])
        a = ufl.Identity(2) + ufl.grad(uin) + ufl.grad(uin).T + ufl.outer(gw, gw)
        b = ufl.grad(gw)
        return a, b

    def terms(self, ctx, q, conditions) -> ModelTerms:
        """The energy terms of the plate (cells, interior facets, rotation conditions); ValueError on a curved reference."""
        if not ctx.flat:
            raise ValueError("the fvk model needs a flat reference surface (ReferenceSurface.plane())")
        a, b = self.kinematics(ctx, q)
        deg = self.quadrature
        out, alpha = self.cell_terms(ctx, a, b)
        nu_f = ufl.FacetNormal(ctx.mesh)
        gw = ufl.grad(q[2])
        jump_s = ufl.dot(gw("+"), nu_f("+")) + ufl.dot(gw("-"), nu_f("-"))
        M = ctx.moment(b)
        out.facets.append(ip.interior_terms(ctx, M, jump_s, alpha, self.facet_quadrature))
        for c in conditions:
            if isinstance(c, (Clamped, Symmetry)):
                if isinstance(c, Symmetry) and abs(c.normal[2]) > 1e-12:
                    raise ValueError("fvk: a symmetry plane must be vertical (normal with zero z component)")
                out.facets.append(ip.boundary_terms(ctx, M, ufl.dot(gw, nu_f), alpha, deg, c.tag))
            elif not isinstance(c, (SimplySupported, FixedComponents, FreeFloating)):
                raise TypeError(f"fvk: unsupported condition {c!r}")
        return out

    def rotation_dirichlet(self, V, c, ctx, edge_mean):
        """No rotation unknowns, so no rotation Dirichlet conditions: []."""
        return []

    def edge_rotation(self, ctx, q, axis, theta_ref):
        """Small-slope rotation about an in-plane ``axis``: (axis x nu) . e3 times dw/dn."""
        nu_f = ufl.FacetNormal(ctx.mesh)
        nu3 = ufl.as_vector([nu_f[0], nu_f[1], 0.0])
        c0 = ufl.cross(ufl.as_vector(axis), nu3)
        return c0[2] * ufl.dot(ufl.grad(q[2]), nu_f)
