"""A stiff rod tied to a shell along a straight parameter line y = y0 (the midvein as a rod).

Kirchhoff rod in the shell's own Darboux frame along the line: t = phi_,1 / |phi_,1|, the
surface normal n, g = n x t. Energy per unit length of the unshrunk reference line
(ds0 = |phi0_,1| dx, ' = d/ds0):

  EA/2 e^2 + EI_out/2 (k_n - k0_n)^2 + EI_in/2 (k_g - k0_g)^2 + GJ/2 (tau - tau0)^2,

e = (|phi_,1|^2 - |phi0_,1|^2) / (2 |phi0_,1|^2) (Green strain against the unshrunk length:
the rod does not shrink), k_n = t' . n (normal curvature: bending out of the shell's plane),
k_g = t' . g (geodesic curvature: in-plane bending), tau = n' . g (geodesic torsion: twist,
n' from Weingarten, n_,1 = -b_1c a^cd phi_,d), each against the reference's own (0 on a plane).
fvk uses its own small-slope measures: e = u_x,x + w_,x^2/2, k_n = w_,xx, k_g = u_y,xx,
tau = -w_,xy.

Discretisation (koiter, fvk: C0 Lagrange): on the line's edges (interior facets) the mean of
the energy evaluated with each side's surface (each side carries half the rod). The tangent of
a C0 field kinks at the line's vertices, where the edge energy sees nothing: a hinge that
would only cost the lamina. Each side's half-rod therefore gets, at every interior line vertex,
the symmetric interior-penalty terms of a C0 rod

  (1/2) sum_i ( M_i [[theta_i]] + alpha K_i / (2 l) [[theta_i]]^2 )

on each facet of that side's fan (rod_line), evaluated at the vertex (vertex quadrature on the
facet times the vertex indicator), with [[theta]] the relative rotation of the frames of the
two cells (about g: [[t]].n; about n: [[t]].g; about t: [[n]].g) from the cell nearer the
line's start to the other, M_i = K_i k_i the rod's moment in the fan facet's line cell, K_i =
(EI_out, EI_in, GJ), l the line edge's reference length. The fan's jumps add up to the kink
between the two line edges, and every M is that of a cell the rod's energy controls, so the
terms are consistent (a smooth field pays nothing, the exact solution satisfies the discrete
equations) and coercive for alpha large enough (the default 10 is, see tests/test_rod.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import ufl

from leafshell.shell.models.base import FacetTerm
from leafshell.shell.rod_line import ROD_FAN, ROD_LINE, RodLine

DEFAULT_PENALTY = 10.0
AXIAL_QUADRATURE = 3  # two Gauss points per edge: an inextensible P2 arc exists (no membrane locking)
REGION = "midvein"  # the rod's energy is reported under this region name


@dataclass(frozen=True)
class Rod:
    """A rod's stiffness (numbers or UFL scalars of the parameter point, e.g. a taper): EA
    (force), EI_out, EI_in (bending out of / in the shell's plane) and GJ (torsion), all force x
    length^2, per unit reference length; on the line y = y0. penalty: alpha of the vertex
    terms; hinges=False drops them (only to show the hinges they prevent)."""

    EA: object
    EI_out: object
    EI_in: object
    GJ: object
    y0: float = 0.0
    penalty: float = DEFAULT_PENALTY
    hinges: bool = True

    def __post_init__(self):
        for name in ("EA", "EI_out", "EI_in", "GJ"):
            v = getattr(self, name)
            if isinstance(v, (int, float)) and not (math.isfinite(v) and v >= 0):
                raise ValueError(f"rod stiffness {name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.penalty) and self.penalty > 0):
            raise ValueError(f"rod penalty must be positive, got {self.penalty!r}")


def circular_rod(R, E, nu, **kw) -> Rod:
    """A solid circular section of radius R (number or UFL), modulus E, Poisson ratio nu:
    EA = E pi R^2, EI = E pi R^4 / 4 (both bending directions), GJ = E / (2 (1 + nu)) pi R^4 / 2."""
    if isinstance(nu, (int, float)) and not -1.0 < nu <= 0.5:
        raise ValueError(f"rod Poisson ratio must lie in (-1, 0.5], got {nu!r}")
    EI = E * math.pi * R**4 / 4
    return Rod(EA=E * math.pi * R**2, EI_out=EI, EI_in=EI, GJ=E / (2 * (1 + nu)) * math.pi * R**4 / 2, **kw)


def _dot(a, b):
    """a . b written out by components: no free index, so the form's signature does not depend
    on how many UFL indices were created before (the JIT cache then finds it again)."""
    return sum(a[i] * b[i] for i in range(a.ufl_shape[0]))


def _restrict(v, side):
    return v if side is None else v(side)


class KoiterRod:
    """The rod's measures for the koiter model (phi = phi0 + u, exact frame)."""

    @staticmethod
    def measures(p1, p2, p11, p12):
        """(|phi_,1|^2, k_n, k_g, tau) per unit parameter length along x, as rational functions of
        dot products (c = phi_,1 x phi_,2, det a = c . c; 1: along x, 2: across):
        k_n = c . phi_,11 / sqrt(a_11 det a), k_g = (a_11 phi_,2 . phi_,11 - a_12 phi_,1 . phi_,11)
        / (a_11 sqrt(det a)), tau = (a_12 c . phi_,11 - a_11 c . phi_,12) / (a_11 det a)."""
        a11, a12 = _dot(p1, p1), _dot(p1, p2)
        c = ufl.cross(p1, p2)
        det = _dot(c, c)
        c11 = _dot(c, p11)
        kn = c11 / ufl.sqrt(a11 * det)
        kg = (a11 * _dot(p2, p11) - a12 * _dot(p1, p11)) / (a11 * ufl.sqrt(det))
        return a11, kn, kg, (a12 * c11 - a11 * _dot(c, p12)) / (a11 * det)

    def _measures(self, phi, side):
        """measures() in a cell (side None) or on a line edge seen from ``side``: the derivatives
        along the edge, phi_,1 and phi_,11, are the same from both sides ('+' taken)."""
        F = ufl.grad(phi)
        H = ufl.grad(F)
        along = "+" if side is not None else None
        return self.measures(_restrict(F[:, 0], along), _restrict(F[:, 1], side), _restrict(H[:, 0, 0], along),
                             _restrict(H[:, 0, 1], side))

    def strains(self, ctx, q, side=None):
        """(ds0/dx, e, k_n - k0_n, k_g - k0_g, tau - tau0), curvatures per reference length."""
        lam2, kn, kg, tau = self._measures(ctx.phi0 + q, side)
        if ctx.flat:
            return 1.0, (lam2 - 1) / 2, kn, kg, tau
        l02, kn0, kg0, tau0 = self._measures(ctx.phi0, side)
        s0 = ufl.sqrt(l02)
        return s0, (lam2 - l02) / (2 * l02), (kn - kn0) / s0, (kg - kg0) / s0, (tau - tau0) / s0

    def jumps(self, phi):
        """Frame rotation from the '+' cell to the '-' cell, to first order, in the '+' cell's
        frame (t, g, n): about g, [[phi_,1]] . n / |phi_,1|; about n, [[phi_,1]] . g / |phi_,1|;
        about t, [[phi_,2]] . n / (phi_,2 . g) (the turn of the cross-section)."""
        F = ufl.grad(phi)
        p1, p2 = F[:, 0], F[:, 1]
        c = ufl.cross(p1, p2)
        n = (c / ufl.sqrt(_dot(c, c)))("+")
        lam = ufl.sqrt(_dot(p1("+"), p1("+")))
        g = ufl.cross(n, p1("+")) / lam
        d1, d2 = p1("-") - p1("+"), p2("-") - p2("+")
        return ufl.as_vector([_dot(d1, n) / lam, _dot(d1, g) / lam, _dot(d2, n) / _dot(p2("+"), g)])

    def rotation_jumps(self, ctx, q):
        """The rod frame's rotation jump across the line's facets (less the reference's own kinks on a C0 reference)."""
        j = self.jumps(ctx.phi0 + q)
        return j if ctx.smooth else j - self.jumps(ctx.phi0)  # a C0 reference's own kinks are stress-free

    def end_angle(self, ctx, q, axis):
        """The angle by which the rod's reference tangent turns about ``axis`` into its deformed tangent (rad)."""
        from leafshell.shell.models.koiter import lifted_angle

        return lifted_angle(ufl.grad(ctx.phi0 + q)[:, 0], ctx.F0[:, 0], axis, 0.0)


class FvKRod:
    """The rod's measures for the fvk model (small slopes on a flat reference)."""

    def strains(self, ctx, q, side=None):
        """(stretch of the reference, axial strain, normal, geodesic curvature, twist) of the rod, small slopes."""
        along = "+" if side is not None else None
        gw, H = ufl.grad(q[2]), ufl.grad(ufl.grad(q[2]))
        e = _restrict(ufl.grad(q[0])[0] + gw[0] ** 2 / 2, along)
        return 1.0, e, _restrict(H[0, 0], along), _restrict(ufl.grad(ufl.grad(q[1]))[0, 0], along), \
            -_restrict(H[0, 1], side)

    def rotation_jumps(self, ctx, q):
        """The rod's rotation jump across the line's facets, small slopes."""
        gw, guy = ufl.grad(q[2]), ufl.grad(q[1])
        r = ufl.as_vector([gw[0], guy[0], -gw[1]])
        return r("-") - r("+")

    def end_angle(self, ctx, q, axis):
        """The rod end's rotation angle about ``axis``, small slopes."""
        gw, guy = ufl.grad(q[2]), ufl.grad(q[1])
        return -axis[1] * gw[0] + axis[2] * guy[0]


KINEMATICS = {"koiter": KoiterRod, "fvk": FvKRod}


def kinematics(model):
    """The rod's measures for a shell model; ValueError for models without a rod."""
    try:
        return KINEMATICS[model.name]()
    except KeyError:
        raise ValueError(f"a rod is available with the models {', '.join(KINEMATICS)}, not {model.name!r} "
                         "(its director field would need its own rod coupling)") from None


def _point(mesh, weight):
    """Times a vertex-quadrature facet integrand: the integral becomes the integrand's value at the
    facet's vertices where the P1 ``weight`` is 1 (it is 0 at the facet's other vertex)."""
    return weight("+") * 2 / ufl.avg(ufl.FacetArea(mesh))


def _stiffness(mesh, value):
    """A number as a Constant (changing it never recompiles), a UFL field (e.g. a taper) as is."""
    from leafshell.runtime.compat import dolfinx

    if isinstance(value, (int, float)):
        return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(float(value)))
    return value


def rod_terms(model, ctx, q, line: RodLine, rod: Rod) -> list:
    """The rod's FacetTerms (line energy on ROD_LINE; vertex terms on ROD_FAN, vertex quadrature)."""
    kin = kinematics(model)
    q = model.displacement(q)  # the rod follows the displacement (a state may hold multipliers too)
    deg = getattr(model, "quadrature", 4)
    EA, *K = (_stiffness(ctx.mesh, v) for v in (rod.EA, rod.EI_out, rod.EI_in, rod.GJ))
    field = lambda f, side: f if isinstance(f, ufl.constant.Constant) else f(side)  # noqa: E731
    axial, bend = 0, 0
    for side in ("+", "-"):
        s0, e, *kappa = kin.strains(ctx, q, side)
        axial += field(EA, side) * e**2 / 4 * s0
        bend += sum(field(Ki, side) * k**2 for Ki, k in zip(K, kappa)) / 4 * s0
    out = [FacetTerm("stretching", axial, "dS", AXIAL_QUADRATURE, ROD_LINE, region=REGION),
           FacetTerm("bending", bend, "dS", deg, ROD_LINE, region=REGION)]
    if not rod.hinges:
        return out
    lam, ell = line.line_cell, line.edge_length
    w = lam("+") + lam("-")
    pick = lambda f: (lam("+") * f("+") + lam("-") * f("-")) / w  # noqa: E731  the line cell's value
    s0, _, *kappa = kin.strains(ctx, q)
    sigma = ufl.sign(ufl.FacetNormal(ctx.mesh)("+")[0])  # +1: '+' is the cell nearer the line's start
    rot = kin.rotation_jumps(ctx, q)
    jump = [sigma * rot[i] for i in range(3)]
    length = pick(ell * s0) if not isinstance(s0, float) else pick(ell)
    alpha = _stiffness(ctx.mesh, rod.penalty)
    hinge = 0
    for i in range(3):
        Ki = field(K[i], "+")
        # (alpha / l) K, never Constant x Constant: UFL orders such a product by its operands' names,
        # which changes with how many Constants exist (a different signature: a recompilation)
        hinge += Ki * pick(kappa[i]) * jump[i] + Ki * (alpha / (2 * length)) * jump[i] ** 2
    out.append(FacetTerm("bending", 0.5 * _point(ctx.mesh, line.interior) * hinge, "dS", 1, ROD_FAN,
                         scheme="vertex", region=REGION))
    return out


def end_moment_work(model, ctx, q, line: RodLine, point, axis):
    """(integrand on ROD_LINE, quadrature degree) whose integral is the rotation angle about
    ``axis`` of the rod's tangent at the line's end nearest ``point``: moment x this is the work
    of a concentrated moment there. The angle is measured from the reference without a cut
    within pi of zero. It is the end value of theta as the integral of d(psi theta)/dx over the
    line (psi: P1, 1 at the end vertex, 0 at every other vertex), exact up to the quadrature
    (degree 8; theta is smooth on an edge)."""
    x_lo, x_hi = line.x_range
    if not min(abs(point[0] - x_lo), abs(point[0] - x_hi)) <= 1e-9 * max(1.0, x_hi - x_lo) \
            or abs(point[1] - line.y0) > 1e-9 * max(1.0, x_hi - x_lo):
        raise ValueError(f"a rod moment acts at an end of the rod's line ({x_lo:g} or {x_hi:g}, {line.y0:g}), "
                         f"got {tuple(point)}")
    sign = 1.0 if abs(point[0] - x_hi) < abs(point[0] - x_lo) else -1.0
    psi = line.vertex_indicator(ctx.mesh, point)
    theta = kinematics(model).end_angle(ctx, model.displacement(q), ufl.as_vector(axis))
    return sign * ufl.avg(ufl.grad(psi * theta)[0]), 8
