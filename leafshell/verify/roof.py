"""Hinged cylindrical roof under a central point load: a snap-through (limit-point) problem.

Radius 2540, a square 508 x 508 panel (arc length x axial) on the cylinder, straight edges
hinged (u = 0, rotation free), curved edges free, load P_UNIT * load_factor downwards at the
centre; E = 3102.75, nu = 0.3, thickness 12.7 (or 6.35: snap-back). Units N, mm. The
parameter x is the arc length, so the parameter mesh has physical proportions.
"""

from __future__ import annotations

import ufl

from leafshell.meshing.rectangle import LEFT, RIGHT, rectangle
from leafshell.shell import Material, PointForce, ReferenceSurface, ShellProblem
from leafshell.shell.conditions import SimplySupported

RADIUS, HALF, E, NU, P_UNIT = 2540.0, 254.0, 3102.75, 0.3, 1000.0


def reference_surface() -> ReferenceSurface:
    """The roof's cylinder of radius RADIUS, parameterised by arc length x and axial y.

    Returns:
        The ReferenceSurface.
    """
    r = RADIUS
    return ReferenceSurface("roof", lambda x: ufl.as_vector([r * ufl.sin(x[0] / r), x[1], r * ufl.cos(x[0] / r)]))


def problem(thickness=12.7, n=8, model="koiter", comm=None) -> ShellProblem:
    """The hinged roof on an n x n (crossed) mesh. Collective on ``comm``.

    Args:
        thickness: 12.7 (snap-through) or 6.35 (snap-back), mm.
        n: cells in each direction.
        model: a model name.
        comm: the mesh's communicator (None: COMM_WORLD).

    Returns:
        The ShellProblem; the load is P_UNIT * problem.load_factor (N).
    """
    kw = {} if comm is None else {"comm": comm}
    mesh, ft = rectangle((-HALF, -HALF), (HALF, HALF), n, n, diagonal="crossed", **kw)
    return ShellProblem(mesh, material=Material(thickness, E, NU), model=model, reference=reference_surface(),
                        facet_tags=ft, conditions=[SimplySupported(LEFT), SimplySupported(RIGHT)],
                        loads=[PointForce((0.0, 0.0), (0.0, 0.0, -P_UNIT))])
