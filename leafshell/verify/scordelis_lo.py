"""Scordelis-Lo roof (MacNeal & Harder 1985): a cylindrical roof under its own weight.

R = 25, L = 50, t = 0.25, E = 4.32e8, nu = 0, weight 90 per unit area (downwards, -z), an
opening of 80 degrees; the curved ends rest on rigid diaphragms (u_x = u_z = 0), the straight
edges are free. Reference: vertical displacement 0.3024 at the midpoint of a free edge
(linear theory). One quarter is meshed: angle [0, 40 deg] (crown to free edge) x axial
[0, L/2] (diaphragm to mid-section), symmetric about the crown and the mid-section. The
parameter domain is 0.70 by 25 (the angle in radians): a strongly uneven parameterisation.

The code is nonlinear: the weight is applied at load factor LOAD (1e-4), where the response
is linear to about 1e-5, and the deflection divided by it.
"""

from __future__ import annotations

import math
import time

from leafshell.meshing.rectangle import BOTTOM, LEFT, TOP, rectangle
from leafshell.shell import FixedComponents, Material, ReferenceSurface, ShellProblem, SurfaceForce, Symmetry
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import compare

R, L, T, E, NU, WEIGHT = 25.0, 50.0, 0.25, 4.32e8, 0.0, 90.0
ANGLE = math.radians(40.0)
REFERENCE = 0.3024
LOAD = 1e-4


def problem(model, n=16, **model_options):
    """The quarter roof, its weight at unit load factor. Collective on COMM_WORLD.

    Args:
        model: a model name.
        n: cells in each direction (crown x = 0 is LEFT, free edge RIGHT, diaphragm BOTTOM).
        **model_options: keywords of the model.

    Returns:
        The ShellProblem, at rest.
    """
    mesh, ft = rectangle((0.0, 0.0), (ANGLE, L / 2), n, n, diagonal="right")
    return ShellProblem(mesh, material=Material(T, E, NU), model=model, model_options=model_options,
                        reference=ReferenceSurface.cylinder(R), facet_tags=ft,
                        conditions=[FixedComponents(BOTTOM, (0, 2)), Symmetry(LEFT, (1.0, 0.0, 0.0)),
                                    Symmetry(TOP, (0.0, 1.0, 0.0))],
                        loads=[SurfaceForce((0.0, 0.0, -WEIGHT))])


def midside_deflection(prob) -> float:
    """Solve at load factor LOAD and measure the free edge's midpoint. Collective.

    Args:
        prob: the problem of :func:`problem` (its state is changed).

    Returns:
        The downward displacement per unit weight factor (length).
    """
    load_loop(prob, [LOAD])
    u = interpolate_vector(prob.u, prob.mesh)
    return float(-evaluate(u, [[ANGLE, L / 2]])[0][2] / LOAD)


def run(model, quick=True):
    """The Scordelis-Lo roof's free-edge deflection against 0.3024. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    n = 16 if quick else 32
    t0 = time.perf_counter()
    prob = problem(model, n)
    rest = at_rest("Scordelis-Lo", model, prob)
    w = midside_deflection(prob)
    return [rest, compare("Scordelis-Lo w(free edge midpoint)", model, w, REFERENCE, 0.02, time.perf_counter() - t0,
                          note=f"{n}x{n} quarter, linear (weight x {LOAD:g})")]
