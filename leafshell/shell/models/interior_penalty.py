"""C0 interior penalty for the bending of displacement-only models (koiter, fvk).

Bending energy on a C0 space: cellwise bending energy, plus on every interior facet
  -{M_nn} [[s]] + (alpha max(D J) / h_F) [[s]]^2 / 2,
where [[s]] is the jump of the normal slope across the facet, M_nn the normal-normal
bending moment (the symmetric interior-penalty method written as an energy), h_F the mean
cell height across the facet (|T| / |F|, right for stretched cells) and max(D J) the larger
bending stiffness of the two sides (robust to jumps in thickness and modulus). Rotation
conditions on boundary edges use the same terms with the slope relative to its target
(Nitsche's method). alpha must be large enough for coercivity (about 10 or more for P2).
"""

from __future__ import annotations

import ufl

from leafshell.shell.models.base import FacetTerm


def normal_moment(M, nu_f):
    """M_nn = nu . M . nu for the parameter-domain facet normal nu_f."""
    return ufl.dot(nu_f, M * nu_f)


def interior_terms(ctx, M, jump_s, alpha, degree):
    """The interior-facet bending terms for a slope jump ``jump_s`` (a dS-restricted scalar)."""
    nu_f = ufl.FacetNormal(ctx.mesh)
    h_f = ufl.avg(ufl.CellVolume(ctx.mesh)) / ufl.avg(ufl.FacetArea(ctx.mesh))  # cell height across the facet
    Mnn = normal_moment(M, nu_f)
    DJ = ctx.D * ctx.J
    penalty = alpha * ufl.max_value(DJ("+"), DJ("-")) / h_f
    return FacetTerm("bending", -ufl.avg(Mnn) * jump_s + 0.5 * penalty * jump_s**2, "dS", degree)


def boundary_terms(ctx, M, slope, alpha, degree, tag):
    """Nitsche terms imposing slope = 0 on boundary edges tagged ``tag``."""
    nu_f = ufl.FacetNormal(ctx.mesh)
    h = ufl.CellVolume(ctx.mesh) / ufl.FacetArea(ctx.mesh)
    Mnn = normal_moment(M, nu_f)
    penalty = alpha * ctx.D * ctx.J / h
    return FacetTerm("bending", -Mnn * slope + 0.5 * penalty * slope**2, "ds", degree, tag)


def penalty_constant(mesh, value: float):
    """The penalty as a dolfinx Constant, so that changing it never recompiles the forms."""
    from leafshell.compat import dolfinx

    if not value > 0:
        raise ValueError(f"interior-penalty parameter must be positive, got {value}")
    return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(value))


def default_penalty(degree: int) -> float:
    """Interior-penalty parameter: 10 (P2) / 20 (P3), scaled like k(k-1) for higher degrees."""
    return 5.0 * degree * (degree - 1)
