"""Boundary conditions on tagged edges of the parameter domain (free elsewhere).

How each model imposes them: displacements strongly (Dirichlet); for naghdi the rotations
strongly; for koiter and fvk the rotation conditions weakly by Nitsche's method on the
normal slope (same penalty as the interior-penalty bending term).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Clamped:
    """u = 0 and no rotation on edges tagged ``tag``."""

    tag: int


@dataclass(frozen=True)
class SimplySupported:
    """u = 0 on edges tagged ``tag``; rotation free."""

    tag: int


@dataclass(frozen=True)
class Symmetry:
    """Mirror symmetry about a plane with unit normal ``normal`` (a coordinate axis).

    u . normal = 0, and the director/normal stays in the plane (d . normal = 0). The plane
    normal must be parallel to the edge's conormal of the reference surface (checked).
    """

    tag: int
    normal: tuple = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class FixedComponents:
    """u_i = 0 for the listed components i (0, 1, 2) on edges tagged ``tag``."""

    tag: int
    components: tuple = (2,)
