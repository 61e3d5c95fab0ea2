"""Boundary conditions on tagged edges of the parameter domain (free elsewhere).

Each is a plain record; ShellProblem(conditions=...) imposes it and raises ValueError if its
edge tag is not among the facet tags (or for an unusable Symmetry normal or FreeFloating
points).

How each model imposes them: displacements strongly (Dirichlet); for naghdi the rotations
strongly; for koiter and fvk the rotation conditions weakly by Nitsche's method on the
normal slope (same penalty as the interior-penalty bending term).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Clamped:
    """u = 0 and no rotation on edges tagged ``tag``.

    Args:
        tag: facet tag of the edges.
    """

    tag: int


@dataclass(frozen=True)
class SimplySupported:
    """u = 0 on edges tagged ``tag``; rotation free.

    Args:
        tag: facet tag of the edges.
    """

    tag: int


@dataclass(frozen=True)
class Symmetry:
    """Mirror symmetry about a plane with unit normal ``normal`` (a coordinate axis).

    u . normal = 0, and the director/normal stays in the plane (d . normal = 0). The plane
    normal must be parallel to the edge's conormal of the reference surface (checked).

    Args:
        tag: facet tag of the edges on the plane.
        normal: (3,) normal of the plane, along a coordinate axis (default z).
    """

    tag: int
    normal: tuple = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class FixedComponents:
    """u_i = 0 for the listed components i (0, 1, 2) on edges tagged ``tag``.

    Args:
        tag: facet tag of the edges.
        components: displacement components to fix (0: x, 1: y, 2: z; default z only).
    """

    tag: int
    components: tuple = (2,)


@dataclass(frozen=True)
class FreeFloating:
    """Remove the six rigid-body modes of a free body without restraining it (3-2-1 support).

    The mesh vertices nearest to ``origin`` (all three displacements fixed), ``axis_point``
    (u_y, u_z fixed) and ``side_point`` (u_z fixed) are pinned. The three points must not be
    collinear. The support is statically determinate, so at an equilibrium without external
    loads its reactions vanish: ShellProblem.support_reactions() reports them (check them).

    Args:
        origin: (x, y) of the point where all three displacements are fixed, in the mesh's
            length unit; each pin is at the mesh vertex nearest to its point.
        axis_point: (x, y) where u_y and u_z are fixed (the x axis from ``origin``).
        side_point: (x, y) where u_z is fixed.
    """

    origin: tuple = (0.0, 0.0)
    axis_point: tuple = (1.0, 0.0)
    side_point: tuple = (0.0, 1.0)
