"""The same shell on parameter domains stretched along one direction: the answer must not move.

A model whose numerics (penalties, cell sizes) are measured in the parameter domain rather
than on the surface locks on a stretched parameterisation and loses coercivity on a
compressed one. Two shells, each meshed n x n on its own domain and on that domain
stretched STRETCHES times along x (the same cells, mapped affinely):

- plate: a simply supported square plate (a = 1, t = 0.01, nu = 0.3) under a small uniform
  pressure, against Navier's series solution (linear);
- semi-cylinder: the clamped semi-cylinder of ``semicylinder`` at P = 2000, the angle
  stretched.

Each stretched answer must be within 1 % of the unstretched one (``TOLERANCE``), and every
problem's unloaded state must have no negative direction.
"""

from __future__ import annotations

import math
import time

import numpy as np

from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, TOP, rectangle
from leafshell.shell import Material, Pressure, ReferenceSurface, ShellProblem, SimplySupported
from leafshell.shell.fields import as_field
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify import semicylinder
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import compare

STRETCHES = (4.0, 8.0)
TOLERANCE = 0.01
A, T_PLATE, E_PLATE, NU_PLATE, Q_PLATE = 1.0, 0.01, 1.0e4, 0.3, 1.0e-6


def navier_centre(a=A, t=T_PLATE, E=E_PLATE, nu=NU_PLATE, q=Q_PLATE, terms=201) -> float:
    """Centre deflection of a simply supported a x a Kirchhoff plate under a uniform pressure.

    Navier's double sine series, converged to about 1e-9 relative with the default terms.

    Args:
        a: the side (length).
        t: the thickness (length).
        E: Young's modulus (force / length^2).
        nu: Poisson ratio.
        q: the pressure (force / length^2).
        terms: the largest (odd) term index in each direction.

    Returns:
        The deflection (length).
    """
    D = E * t**3 / (12 * (1 - nu**2))
    m = np.arange(1, terms + 1, 2, dtype=float)
    M, N = np.meshgrid(m, m)
    signs = np.sin(M * math.pi / 2) * np.sin(N * math.pi / 2)
    return float(16 * q / (math.pi**6 * D) * np.sum(signs / (M * N * ((M / a) ** 2 + (N / a) ** 2) ** 2)))


def plate(model, n, s=1.0, **model_options):
    """The simply supported plate under its pressure. Collective on COMM_WORLD.

    Args:
        model: a model name.
        n: cells in each direction of the n x n mesh of [0, s a] x [0, a].
        s: the stretch (phi0 = (x / s, y, 0) unless s = 1).
        **model_options: keywords of the model.

    Returns:
        The ShellProblem, at rest.
    """
    mesh, ft = rectangle((0.0, 0.0), (s * A, A), n, n, diagonal="right")
    ref = ReferenceSurface.plane() if s == 1.0 else ReferenceSurface.plane().stretched(as_field(s, mesh))  # one form for all s
    return ShellProblem(mesh, material=Material(T_PLATE, E_PLATE, NU_PLATE), model=model, model_options=model_options,
                        reference=ref, facet_tags=ft, conditions=[SimplySupported(t) for t in (LEFT, RIGHT, BOTTOM, TOP)],
                        loads=[Pressure(-Q_PLATE)])


def plate_centre(prob, s=1.0) -> float:
    """Solve a :func:`plate` problem at unit load factor and measure its centre. Collective.

    Args:
        prob: the problem (its state is changed).
        s: its stretch (the centre is at x = s a / 2).

    Returns:
        The downward centre deflection (length).
    """
    load_loop(prob, [1.0])
    return float(-evaluate(interpolate_vector(prob.u, prob.mesh), [[s * A / 2, A / 2]])[0][2])


def cylinder(model, n, s=1.0, **model_options):
    """The semi-cylinder with the angle stretched ``s`` times. Collective on COMM_WORLD.

    Args:
        model: a model name.
        n: cells in each direction.
        s: the stretch.
        **model_options: keywords of the model.

    Returns:
        The ShellProblem of :func:`leafshell.verify.semicylinder.problem`.
    """
    return semicylinder.problem(model, n, stretch=s, **model_options)


def cylinder_end(prob, s=1.0) -> float:
    """Solve a :func:`cylinder` problem to P = 2000 (10 steps) and measure under the load. Collective.

    Args:
        prob: the problem (its state is changed).
        s: its stretch (unused: the load point x = 0 does not move).

    Returns:
        The downward deflection under the load (length).
    """
    load_loop(prob, list(np.linspace(0.1, 1.0, 10)))
    return float(-evaluate(interpolate_vector(prob.u, prob.mesh), [[0.0, semicylinder.L]])[0][2])


def run(model, quick=True):
    """The plate and the semi-cylinder on stretched parameter domains against the unstretched. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    out = []
    n_plate, n_cyl = (8, 12) if quick else (16, 20)
    for name, build, measure, n in (("plate", plate, plate_centre, n_plate),
                                    ("semi-cylinder", cylinder, cylinder_end, n_cyl)):
        t0 = time.perf_counter()
        prob = build(model, n)
        out.append(at_rest(f"{name}", model, prob))
        base = measure(prob)
        if name == "plate":
            known = "docs/models.md" if model == "koiter" else ""  # the interior penalty's stiffness
            out.append(compare("plate w(centre) against Navier", model, base, navier_centre(), 0.02,
                               time.perf_counter() - t0, note=f"{n}x{n} mesh", known=known))
        for s in STRETCHES:
            t0 = time.perf_counter()
            prob = build(model, n, s)
            out.append(at_rest(f"{name} stretched {s:g}x", model, prob))
            out.append(compare(f"{name} stretched {s:g}x against 1x", model, measure(prob, s), base, TOLERANCE,
                               time.perf_counter() - t0, note=f"{n}x{n} mesh, 1x: {base:.6g}"))
    return out
