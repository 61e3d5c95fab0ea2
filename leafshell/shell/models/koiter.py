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
    degree 2 only: leafshell.shell.models.regge); bending: "penalty" (C0 interior penalty,
    default) or "hhj" (the bending moment as a second unknown in the HHJ space, no penalty:
    leafshell.shell.models.hhj; its Hessian is a saddle point whose extra negative directions
    ShellProblem.multipliers counts; no joint).
    """

    name = "koiter"
    has_shear = False
    MEMBRANES = ("full", "regge", "blend")
    BENDINGS = ("penalty", "hhj")

    def __init__(self, degree: int = 2, penalty: float | None = None, quadrature: int | None = None,
                 facet_quadrature: int | None = None, membrane: str = "full", bending: str = "penalty"):
        super().__init__(degree, penalty, quadrature, facet_quadrature)
        if membrane not in self.MEMBRANES:
            raise ValueError(f"koiter: membrane must be one of {self.MEMBRANES}, got {membrane!r}")
        if membrane != "full" and degree != 2:
            raise ValueError(f"koiter: membrane={membrane!r} is implemented for degree 2 only")
        if bending not in self.BENDINGS:
            raise ValueError(f"koiter: bending must be one of {self.BENDINGS}, got {bending!r}")
        if bending == "hhj" and penalty is not None:
            raise ValueError("koiter: bending='hhj' has no interior penalty (leave penalty unset)")
        self.membrane = membrane
        self.bending = bending
        self._reference_coordinates = None

    @property
    def saddle_point(self) -> bool:
        """Whether the state holds multipliers (bending = hhj): the Hessian is a saddle point."""
        return self.bending == "hhj"

    # the state: u alone, or (bending = hhj) u and the moment unknown
    def element(self, mesh):
        """The basix element of the state: [P_degree]^3, with the moment unknown for bending = hhj."""
        if self.bending == "hhj":
            from leafshell.shell.models import hhj

            return hhj.element(mesh, self.degree)
        return super().element(mesh)

    def displacement(self, q):
        """The displacement part of the state q (a UFL 3-vector)."""
        return ufl.as_vector([q[0], q[1], q[2]]) if self.bending == "hhj" else q

    def displacement_subspace(self, V, i):
        """The sub-space of displacement component ``i`` (0: x, 1: y, 2: z) of V."""
        return V.sub(0).sub(i) if self.bending == "hhj" else V.sub(i)

    def state_layout(self, V):
        """[(sub-space, number of components)]: the displacement (hhj: the moment, a
        multiplier that Newton recovers, is not carried)."""
        return [(V.sub(0), 3)] if self.bending == "hhj" else [(V, 3)]

    def multiplier_layout(self, V):
        """[(sub-space, number of value components)] of the multipliers (hhj: the moment
        tau, a symmetric 2x2 tensor; none otherwise)."""
        return [(V.sub(1), 4)] if self.bending == "hhj" else []

    def extra_dirichlet(self, V, mesh, facet_tags, conditions, loads=()):
        """Dirichlet conditions beyond the conditions' own (hhj: m_nn = 0 on edges whose
        rotation is free and that carry no edge moment)."""
        if self.bending != "hhj":
            return []
        from leafshell.shell.models import hhj

        return hhj.moment_dirichlet(V, mesh, facet_tags, conditions, loads)

    def multipliers(self, V, extra_bcs, comm) -> int:
        """Global number of Lagrange-multiplier dofs in the state (hhj: the free moment dofs)."""
        if self.bending != "hhj":
            return 0
        from leafshell.shell.models import hhj

        return hhj.multipliers(V, extra_bcs, comm)

    def kinematics(self, ctx, q):
        """(phi, F, n, a, b) of the deformed surface phi = phi0 + q: gradient, unit normal, metric, curvature."""
        phi = ctx.phi0 + q
        F = ufl.grad(phi)
        n = unit_normal(F)
        return phi, F, n, metric(F), curvature(phi, n)

    def terms(self, ctx, q, conditions) -> ModelTerms:
        """The energy terms of koiter's shell (cells, interior facets, rotation conditions) for this membrane and bending."""
        u = self.displacement(q)
        phi, F, n, a, b = self.kinematics(ctx, u)
        deg = self.quadrature
        nu_f = ufl.FacetNormal(ctx.mesh)
        navg = ufl.avg(n)
        jump_s = ufl.dot(navg, F("+") * nu_f("+")) + ufl.dot(navg, F("-") * nu_f("-"))
        if not ctx.smooth:  # the reference's own slope jump is stress-free
            n0 = ufl.avg(unit_normal(ctx.F0))
            jump_s -= ufl.dot(n0, ctx.F0("+") * nu_f("+")) + ufl.dot(n0, ctx.F0("-") * nu_f("-"))
        if self.bending == "hhj":
            return self._hhj_terms(ctx, q, u, conditions, n, a, b, jump_s)
        out, alpha = self.cell_terms(ctx, a, b, self.stretching(ctx, u, a))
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

    def _hhj_terms(self, ctx, q, u, conditions, n, a, b, jump_s) -> ModelTerms:
        from leafshell.shell.models import hhj
        from leafshell.shell.models.base import CellTerm, FacetTerm

        if ctx.joint is not None:
            raise ValueError("koiter: bending='hhj' does not support a joint")
        m = hhj.moment(ctx, q, hhj.moment_scale(ctx.mesh, ctx.E, ctx.h))
        out = ModelTerms()
        out.cells.append(CellTerm("stretching", self.stretching(ctx, u, a), self.quadrature))
        # reported: psi*(m), the bending energy per region at equilibrium (where the Lagrangian's
        # bending terms sum to int psi*(m)); off equilibrium the split's bending is psi*(m) >= 0
        out.cells.append(CellTerm("bending", hhj.cell_density(ctx, m, b), self.quadrature,
                                  report=hhj.complementary_density(ctx, m)))
        out.facets.append(FacetTerm("bending", hhj.interior_integrand(ctx, m, jump_s), "dS", self.facet_quadrature,
                                    report=0))
        for c in conditions:
            slope = self.boundary_slope(ctx, n, c)
            if slope is not None and hhj.held_rotation(c):
                out.facets.append(FacetTerm("bending", hhj.boundary_integrand(ctx, m, slope), "ds",
                                            self.quadrature, c.tag, report=0))
        return out

    def stretching(self, ctx, u, a):
        """The stretching energy density the model integrates (per unit parameter area): of
        a itself (full); of the Regge-interpolated metric a0 + 2 Pi E(u) (regge); or (blend)
        a share min(1, h^2 / h_cell^2) of the full density and the rest of Regge's, as
        naghdi's PSRI splits its membrane energy: the full share removes the spurious soft
        modes pure Regge leaves to a bending form without penalty (hhj)."""
        if self.membrane == "full":
            return ctx.stretching_density(a)
        from leafshell.shell.models.regge import reference_coordinates, regge_metric

        X = self._reference_coordinates
        if X is None or X.function_space.mesh is not ctx.mesh:
            X = self._reference_coordinates = reference_coordinates(ctx.mesh)
        regge = ctx.stretching_density(regge_metric(ctx, u, X, ctx.reference))
        if self.membrane == "regge":
            return regge
        share = ctx.psri_share()
        return share * ctx.stretching_density(a) + (1 - share) * regge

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
        F = ufl.grad(ctx.phi0 + self.displacement(q))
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
