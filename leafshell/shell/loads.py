"""External loads, all dead (conservative) and all scaled by the problem's load factor.

Units: forces in force units, distributed edge forces and edge moments per unit length of
the parameter edge, pressure and surface forces per unit reference area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PointForce:
    """Force vector (3,) at a point of the parameter domain, which must be a mesh vertex.

    Args:
        point: (x, y) in the parameter plane (mesh length units); ShellProblem raises
            ValueError if it is not a mesh vertex.
        force: (3,) force (force units, e.g. N).
    """

    point: tuple
    force: tuple


@dataclass(frozen=True)
class EdgeForce:
    """Force per unit length (3,) on edges tagged ``tag``.

    Args:
        tag: facet tag of the edges.
        force: (3,) force per unit length of the parameter edge (e.g. N/mm).
    """

    tag: int
    force: tuple


@dataclass(frozen=True)
class EdgeMoment:
    """Moment per unit length about the 3D ``axis`` on edges tagged ``tag``.

    Its work is moment times the rotation angle of the edge about ``axis``, measured from
    the reference configuration without a branch cut (angles beyond pi are fine).

    Args:
        tag: facet tag of the edges.
        axis: (3,) axis of the rotation.
        moment: moment per unit length of the parameter edge (e.g. N mm/mm).
    """

    tag: int
    axis: tuple
    moment: float


@dataclass(frozen=True)
class RodMoment:
    """Concentrated moment (force x length) about the 3D ``axis`` on a rod (ShellProblem's
    ``rod``) at an end ``point`` of its line. Its work is moment times the rotation angle of the
    rod's tangent about ``axis`` from the reference (within pi of it).

    Args:
        point: (x, y), an end of the rod's line (mesh length units): ShellProblem
            raises ValueError for any other point.
        axis: (3,) axis of the rotation.
        moment: the moment (force x length, e.g. N mm).
    """

    point: tuple
    axis: tuple
    moment: float


@dataclass(frozen=True)
class SurfaceForce:
    """Dead force (3,) per unit reference surface area (e.g. a self weight).

    Args:
        force: (3,) force per unit area of the reference surface phi0 (e.g. N/mm^2); on a
            curved or stretched reference the area is the surface's, not the parameter domain's.
    """

    force: tuple

    def __post_init__(self):
        f = tuple(self.force)
        if len(f) != 3 or not all(math.isfinite(float(v)) for v in f):
            raise ValueError(f"SurfaceForce needs three finite components, got {self.force!r}")


@dataclass(frozen=True)
class Pressure:
    """Dead pressure along the reference normal n0, per unit reference area.

    Args:
        value: pressure (force / length^2, e.g. MPa), positive along n0.
    """

    value: float
