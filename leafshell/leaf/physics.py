"""Targets and material fields of the drying-leaf shell (paper, section 2).

Lamina (cell tag LAMINA) shrinks by eta = 1 - eps0, the midvein strip (tag MIDVEIN, |y| < R)
does not: abar = eta^2 I, bbar = 0. With a geometric imperfection (reference z = w0(x, y))
the stress-free state is the imperfect surface shrunk isotropically: abar = eta^2 a0,
bbar = eta b0 with a0, b0 its metric and curvature. The midvein, a cylinder of radius R and modulus E_v in
the paper, is a strip of width 2R whose thickness and modulus match the cylinder's axial
and bending stiffness: E' t 2R = E_v pi R^2 and E' t^3 2R / 12 = E_v pi R^4 / 4, so
t = sqrt(3) R and E' = E_v pi / (2 sqrt 3). B_v / B_l = (E_v pi R^4 / 4) / (E_l h^3 W / 12).
A rod midvein (leaf_rod) is the cylinder itself, on the line y = 0 of a mesh without a
midvein region: the lamina's target is eta = 1 - eps0 everywhere, the rod keeps its length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import ufl

from leafshell.runtime.compat import dolfinx
from leafshell.leaf.geometry.spec import LAMINA, MIDVEIN
from leafshell.shell import fields
from leafshell.shell.material import Material
from leafshell.shell.tensors import curvature, metric, unit_normal


def equivalent_strip(R: float, E_v: float) -> tuple[float, float]:
    """The strip of width 2R with a cylinder's axial and bending stiffness.

    Args:
        R: the cylinder's radius (length, e.g. mm).
        E_v: its Young's modulus (e.g. MPa).

    Returns:
        (thickness, modulus) = (sqrt(3) R, E_v pi / (2 sqrt 3)), in the units of R and E_v.
    """
    return math.sqrt(3.0) * R, E_v * math.pi / (2.0 * math.sqrt(3.0))


def stiffness_ratio(*, R, E_v, E_l, h, W) -> float:
    """The bending stiffness ratio of a cylinder midvein to its lamina.

    Args:
        R: midvein (cylinder) radius (length; any consistent unit, e.g. mm).
        E_v: midvein Young's modulus (e.g. MPa).
        E_l: lamina Young's modulus (same unit).
        h: lamina thickness (length).
        W: lamina width (length).

    Returns:
        B_v / B_l with B_v = E_v pi R^4 / 4 and B_l = E_l h^3 W / 12 (dimensionless).
    """
    return (E_v * math.pi * R**4 / 4.0) / (E_l * h**3 * W / 12.0)


def strip_stiffness_ratio(*, R, strip_thickness, strip_modulus, E_l, h, W) -> float:
    """B_v / B_l of an explicit strip (width 2R, thickness t, modulus E'): (E' t^3 2R / 12) /
    (E_l h^3 W / 12), equal to stiffness_ratio for the cylinder-equivalent strip."""
    return (strip_modulus * strip_thickness**3 * 2 * R) / (E_l * h**3 * W)


@dataclass
class LeafPhysics:
    """UFL targets and material of a leaf on a mesh with LAMINA/MIDVEIN cell tags.

    eps0: dolfinx Constant (the continuation parameter); profile 'step' (per region) or
    'tanh' (paper eq. smoothShrinkage, width zeta0, midvein half-width R, about y = 0).
    """

    material: Material
    abar: object
    bbar: object
    eps0: object
    strip_thickness: float
    strip_modulus: float


def leaf_physics(mesh, cell_tags, *, h, E_l, nu, R, E_v=None, strip_thickness=None, strip_modulus=None,
                 profile="step", zeta0=None, reference=None) -> LeafPhysics:
    """Build the leaf's targets and fields. Give E_v (cylinder-equivalent strip) or both
    strip_thickness and strip_modulus (explicit strip). reference: an imperfect stress-free
    ReferenceSurface (default: the plane)."""
    if strip_thickness is None and strip_modulus is None:
        if E_v is None:
            raise ValueError("give E_v (cylinder midvein) or strip_thickness and strip_modulus")
        strip_thickness, strip_modulus = equivalent_strip(R, E_v)
    elif strip_thickness is None or strip_modulus is None:
        raise ValueError("an explicit midvein strip needs both strip_thickness and strip_modulus")
    eps0 = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(0.0))
    if profile == "step":
        chi = fields.region_field({LAMINA: 1.0, MIDVEIN: 0.0}, mesh, cell_tags, name="lamina")
        eta = 1 - eps0 * chi
    elif profile == "tanh":
        if zeta0 is None or not zeta0 > 0:
            raise ValueError("the tanh shrinkage profile needs zeta0 > 0")
        y = ufl.SpatialCoordinate(mesh)[1]
        eta0 = 1 - eps0
        eta = (1 + eta0) / 2 + (1 - eta0) / 2 * ufl.tanh((R - abs(y)) / zeta0)
    else:
        raise ValueError(f"unknown shrinkage profile {profile!r} (step or tanh)")
    material = Material({LAMINA: h, MIDVEIN: strip_thickness}, {LAMINA: E_l, MIDVEIN: strip_modulus}, nu)
    a0, b0 = _reference_forms(mesh, reference)
    return LeafPhysics(material, eta**2 * a0, eta * b0, eps0, strip_thickness, strip_modulus)


def _reference_forms(mesh, reference):
    """(a0, b0) of the stress-free reference surface (the plane by default)."""
    if reference is None or reference.flat:
        return ufl.Identity(2), ufl.as_matrix([[0.0, 0.0], [0.0, 0.0]])
    phi0 = reference(ufl.SpatialCoordinate(mesh))
    F0 = ufl.grad(phi0)
    return metric(F0), curvature(phi0, unit_normal(F0))


def leaf_rod(mesh, *, h, E_l, nu, R, E_v, taper=None, x_range=None, reference=None):
    """(LeafPhysics of a lamina shrinking everywhere, Rod) for a rod midvein of radius R
    (or taper = (R_base, R_tip), linear over x_range = (x_base, x_tip)), modulus E_v and
    Poisson ratio nu (leafshell.shell.rod.circular_rod). All cells are lamina."""
    from leafshell.shell.rod import circular_rod

    eps0 = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(0.0))
    radius = R
    if taper is not None:
        (r0, r1), (x0, x1) = taper, x_range
        s = ufl.min_value(ufl.max_value((ufl.SpatialCoordinate(mesh)[0] - x0) / (x1 - x0), 0.0), 1.0)
        radius = r0 + (r1 - r0) * s
    a0, b0 = _reference_forms(mesh, reference)
    eta = 1 - eps0
    return LeafPhysics(Material(h, E_l, nu), eta**2 * a0, eta * b0, eps0, 0.0, 0.0), circular_rod(radius, E_v, nu)
