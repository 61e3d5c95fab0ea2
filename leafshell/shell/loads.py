"""External loads, all dead (conservative) and all scaled by the problem's load factor.

Units: forces in force units, distributed edge forces and edge moments per unit length of
the parameter edge, pressure per unit reference area.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PointForce:
    """Force vector (3,) at a point of the parameter domain, which must be a mesh vertex."""

    point: tuple
    force: tuple


@dataclass(frozen=True)
class EdgeForce:
    """Force per unit length (3,) on edges tagged ``tag``."""

    tag: int
    force: tuple


@dataclass(frozen=True)
class EdgeMoment:
    """Moment per unit length about the 3D ``axis`` on edges tagged ``tag``.

    Its work is moment times the rotation angle of the edge about ``axis``, measured from
    the reference configuration without a branch cut (angles beyond pi are fine).
    """

    tag: int
    axis: tuple
    moment: float


@dataclass(frozen=True)
class RodMoment:
    """Concentrated moment (force x length) about the 3D ``axis`` on a rod (ShellProblem's
    ``rod``) at its line vertex nearest ``point``, usually an end. Its work is moment times the
    rotation angle of the rod's tangent about ``axis`` from the reference (within pi of it)."""

    point: tuple
    axis: tuple
    moment: float


@dataclass(frozen=True)
class Pressure:
    """Dead pressure along the reference normal n0, per unit reference area."""

    value: float
