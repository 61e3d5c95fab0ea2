"""A joint: the interior facets between two tagged regions, across which a displacement-only
shell (koiter, fvk) carries no bending moment beyond a rotational spring.

On the joint's facets the interior-penalty bending terms (which make the C0 shell's slope
continuous) are replaced by the spring energy stiffness theta^2 / 2 per unit length, theta
the kink angle across the line (koiter: the exact dihedral angle between the two sides'
surfaces, blind to stretching and shear; fvk: the jump of dw/dn, its small-slope model). The
spring is integrated over every interior facet times the joint's indicator (0 off the joint).
The displacement stays continuous: the two regions are tied along the line as a hinge with a
spring. A free hinge (stiffness 0) is a mechanism at rest (a flap turning about the line
costs nothing), so Joint refuses it.
"""

from __future__ import annotations

from dataclasses import dataclass

import ufl

from leafshell.shell import fields


@dataclass(frozen=True)
class Joint:
    """Facets between cells tagged ``between[0]`` and ``between[1]``, with a rotational spring
    of ``stiffness`` (moment per unit length per radian, i.e. force: N for N mm/mm; > 0)."""

    between: tuple[int, int]
    stiffness: float

    def __post_init__(self):
        if len(self.between) != 2 or self.between[0] == self.between[1]:
            raise ValueError(f"a joint lies between two different cell tags, got {self.between!r}")
        if not self.stiffness > 0:
            raise ValueError(f"a joint's rotational stiffness must be positive (a free hinge is a mechanism), "
                             f"got {self.stiffness!r}")


def on_joint(joint: Joint, mesh, cell_tags):
    """A dS-restricted UFL expression: 1 on the joint's facets, 0 on every other interior facet.

    Collective. Raises ValueError without cell tags or when a tag of the joint is on no cell.
    """
    if cell_tags is None:
        raise ValueError("a joint needs cell tags on the mesh")
    present = fields.tag_values(cell_tags, mesh.comm)
    absent = [t for t in joint.between if t not in present]
    if absent:
        raise ValueError(f"joint between cell tags {joint.between}: tags {absent} are on no cell "
                         f"(mesh tags: {sorted(present)})")
    a, b = (fields.indicator(mesh, cell_tags, t) for t in joint.between)
    return a("+") * b("-") + b("+") * a("-")


def kink_angle(F, n, nu_f):
    """The signed angle (radians) between the two sides' surfaces across an interior facet:
    atan2((n+ x n-) . e, n+ . n-), e the unit tangent F tau of the facet's image (common to both
    sides), n the unit normal. Both normals are orthogonal to e, so this is the exact dihedral
    kink for any angle below pi, blind to stretching and shearing of the two sides. F: grad phi
    (3x2); nu_f: the facet normal of the parameter domain."""
    tau = ufl.as_vector([-nu_f("+")[1], nu_f("+")[0]])
    e = F("+") * tau
    e = e / ufl.sqrt(ufl.dot(e, e))
    return ufl.atan2(ufl.dot(ufl.cross(n("+"), n("-")), e), ufl.dot(n("+"), n("-")))
