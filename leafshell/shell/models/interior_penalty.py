"""C0 interior penalty for the bending of displacement-only models (koiter, fvk).

Bending energy on a C0 space: cellwise bending energy, plus on every interior facet
  -{M_nn} [[s]] + (alpha max(D J) / h_F) [[s]]^2 / 2,
where [[s]] is the jump of the normal slope across the facet, M_nn the normal-normal
bending moment (the symmetric interior-penalty method written as an energy), h_F the mean
cell height across the facet (|T| / |F|, right for stretched cells) and max(D J) the larger
bending stiffness of the two sides (robust to jumps in thickness and modulus). Rotation
conditions on boundary edges use the same terms with the slope relative to its target
(Nitsche's method). alpha must be large enough for coercivity (about 10 or more for P2). On a joint's facets
(leafshell.shell.joint) the two terms give way to the joint's spring.

The slope jump, the cell height and the facet length are measured in the reference
surface's metric a0 = F0^T F0, not in the parameter domain: the penalty carries the factor
(t.a0 t / det a0)^2 (t the facet's unit tangent in the parameter domain), which is 1 on a
flat reference phi0 = (x, y, 0) (left out there, and for graph imperfections of the plane:
measured_on_surface) and makes the discretisation the same for any affine
reparameterisation (a plate meshed on a domain stretched s times in one direction gives the
same deflection, and stays coercive for s < 1).
"""

from __future__ import annotations

import ufl

from leafshell.shell.models.base import FacetTerm


def normal_moment(M, nu_f):
    """M_nn = nu . M . nu for the parameter-domain facet normal nu_f."""
    return ufl.dot(nu_f, M * nu_f)


def metric_factor(F0, nu_f):
    """(t.a0 t / det a0)^2 with a0 = F0^T F0 and t the unit facet tangent (nu_f turned by 90
    degrees): converts the parameter-domain penalty D J [[s]]^2 / h_F into the same measured
    on the reference surface (slope per surface length, surface cell height and facet length)."""
    a0 = F0.T * F0
    t = ufl.as_vector([-nu_f[1], nu_f[0]])
    return (ufl.inner(t, a0 * t) / ufl.det(a0)) ** 2


def measured_on_surface(ctx) -> bool:
    """Whether the penalty carries metric_factor: on smooth, non-flat references (cylinders,
    spheres, reparameterised planes). The plane's factor is 1 and is left out (its forms stay
    as they are); a graph imperfection of the plane (a Lagrange height, slopes of order its
    amplitude over its wavelength) keeps the plane's parameter-domain penalty."""
    return not ctx.flat and ctx.smooth


def interior_terms(ctx, M, jump_s, alpha, degree, kink=None):
    """The interior-facet bending terms for a slope jump ``jump_s`` (a dS-restricted scalar);
    on a joint's facets its spring on ``kink`` (the kink angle; default jump_s)."""
    nu_f = ufl.FacetNormal(ctx.mesh)
    h_f = ufl.avg(ufl.CellVolume(ctx.mesh)) / ufl.avg(ufl.FacetArea(ctx.mesh))  # cell height across the facet
    Mnn = normal_moment(M, nu_f)
    DJ = ctx.D * ctx.J
    penalty = alpha * ufl.max_value(DJ("+"), DJ("-")) / h_f
    if measured_on_surface(ctx):
        penalty = penalty * metric_factor(ctx.F0("+"), nu_f("+"))  # one side: a weight, not a measure
    integrand = -ufl.avg(Mnn) * jump_s + 0.5 * penalty * jump_s**2
    if ctx.joint is not None:  # a joint's facets carry only its spring (leafshell.shell.joint)
        on, k = ctx.joint
        kink = jump_s if kink is None else kink
        integrand = (1 - on) * integrand + on * 0.5 * k * kink**2
    return FacetTerm("bending", integrand, "dS", degree)


def boundary_terms(ctx, M, slope, alpha, degree, tag):
    """Nitsche terms imposing slope = 0 on boundary edges tagged ``tag``."""
    nu_f = ufl.FacetNormal(ctx.mesh)
    h = ufl.CellVolume(ctx.mesh) / ufl.FacetArea(ctx.mesh)
    Mnn = normal_moment(M, nu_f)
    penalty = alpha * ctx.D * ctx.J / h
    if measured_on_surface(ctx):
        penalty = penalty * metric_factor(ctx.F0, nu_f)
    return FacetTerm("bending", -Mnn * slope + 0.5 * penalty * slope**2, "ds", degree, tag)


def penalty_constant(mesh, value: float):
    """The penalty as a dolfinx Constant, so that changing it never recompiles the forms."""
    from leafshell.runtime.compat import dolfinx

    if not value > 0:
        raise ValueError(f"interior-penalty parameter must be positive, got {value}")
    return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(value))


def default_penalty(degree: int) -> float:
    """The default interior-penalty parameter alpha for Lagrange degree k.

    Args:
        degree: the Lagrange degree k of the displacement (2 or 3).

    Returns:
        5 k (k - 1), dimensionless: 10 for P2, 30 for P3.
    """
    return 5.0 * degree * (degree - 1)


class DisplacementModel:
    """Shared part of the displacement-only models (koiter, fvk): a [P_degree]^3 state.

    degree: Lagrange degree (2 or 3); penalty: interior-penalty alpha (default by degree);
    quadrature: cell and boundary-edge quadrature degree (default 2 * degree);
    facet_quadrature: interior-facet quadrature degree (default 2 * degree - 1: degree points
    per facet, exact for the linearised flat-plate facet terms, of degree 2 * degree - 2).
    """

    name = "displacement"
    has_shear = False

    def __init__(self, degree: int = 2, penalty: float | None = None, quadrature: int | None = None,
                 facet_quadrature: int | None = None):
        if degree not in (2, 3):
            raise ValueError(f"{self.name} supports degree 2 or 3, got {degree}")
        self.degree = degree
        self.penalty = default_penalty(degree) if penalty is None else float(penalty)
        self.quadrature = 2 * degree if quadrature is None else int(quadrature)
        self.facet_quadrature = 2 * degree - 1 if facet_quadrature is None else int(facet_quadrature)
        for name, value in (("quadrature", self.quadrature), ("facet_quadrature", self.facet_quadrature)):
            if value < 1:
                raise ValueError(f"{self.name}: {name} must be a positive degree, got {value}")

    def element(self, mesh):
        """The basix element of the state: [P_degree]^3."""
        import basix.ufl

        return basix.ufl.element("Lagrange", mesh.basix_cell(), self.degree, shape=(3,))

    def cell_terms(self, ctx, a, b, stretching=None):
        """(ModelTerms with the cells' stretching and bending energies of metric a (or the
        given stretching density) and curvature b, the penalty alpha as a Constant)."""
        from leafshell.shell.models.base import CellTerm, ModelTerms

        out = ModelTerms()
        stretching = ctx.stretching_density(a) if stretching is None else stretching
        out.cells.append(CellTerm("stretching", stretching, self.quadrature))
        out.cells.append(CellTerm("bending", ctx.bending_density(b), self.quadrature))
        return out, penalty_constant(ctx.mesh, self.penalty)

    def displacement(self, q):
        """The displacement: the whole state q."""
        return q

    def displacement_subspace(self, V, i):
        """The sub-space of displacement component ``i`` (0: x, 1: y, 2: z) of V."""
        return V.sub(i)

    def state_layout(self, V):
        """[(sub-space, number of components)] covering the whole state."""
        return [(V, 3)]
