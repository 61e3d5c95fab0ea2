"""Cantilever strip rolled up by an end moment (Sze et al. 2004, problem 3.2).

L = 12, b = 1, t = 0.1, E = 1.2e6, nu = 0; M_max = 2 pi E I / L. At M = lam M_max the
strip bends into an arc of angle theta = 2 pi lam: exact tip displacement
u/L = sin(theta)/theta - 1, w/L = (1 - cos(theta))/theta; at lam = 1 a closed circle.
"""

from __future__ import annotations

import time

import numpy as np

from leafshell.meshing.rectangle import LEFT, RIGHT, rectangle
from leafshell.shell import Clamped, EdgeMoment, Material, ShellProblem
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import compare

L, B, T, E = 12.0, 1.0, 0.1, 1.2e6


def exact_tip(lam: float) -> np.ndarray:
    """Exact tip displacement of the rolled cantilever.

    Args:
        lam: M / M_max (> 0).

    Returns:
        (u_x, u_z) of the tip, an array in the case's length unit (L = 12).
    """
    th = 2 * np.pi * lam
    return np.array([L * (np.sin(th) / th - 1), L * (1 - np.cos(th)) / th])


def problem(model, nx, ny, thickness=T, **model_options):
    """The clamped strip with its end moment, M_max at unit load factor. Collective on COMM_WORLD.

    A thickness other than T keeps the bending stiffness E t^3 (E scaled by (T/t)^3), so the
    loads and residuals stay of one size and only the membrane/shear to bending ratio changes
    (the locking test); the exact arcs do not depend on it.

    Args:
        model: a model name.
        nx: cells along the strip.
        ny: cells across it.
        thickness: the strip's thickness (default T = 0.1).
        **model_options: keywords of the model.

    Returns:
        The ShellProblem, at rest.
    """
    mesh, ft = rectangle((0.0, 0.0), (L, B), nx, ny)
    modulus = E * (T / thickness) ** 3
    m_max = 2 * np.pi * modulus * (B * thickness**3 / 12) / L
    return ShellProblem(mesh, material=Material(thickness, modulus, 0.0), model=model, model_options=model_options,
                        facet_tags=ft, conditions=[Clamped(LEFT)],
                        loads=[EdgeMoment(RIGHT, axis=(0.0, -1.0, 0.0), moment=m_max / B)])


def tip_errors(model, nx, ny, lams, steps_per_unit=20, thickness=T, **model_options):
    """Tip position error / L of the rolled cantilever at each load. Collective on COMM_WORLD.

    Args:
        model: a model name.
        nx: cells along the strip.
        ny: cells across it.
        lams: increasing values of M / M_max.
        steps_per_unit: load steps per unit of M / M_max.
        thickness: the strip's thickness.
        **model_options: keywords of the model.

    Returns:
        (errors, seconds): |tip - exact| / L at each lam, and the wall time.
    """
    t0 = time.perf_counter()
    prob = problem(model, nx, ny, thickness=thickness, **model_options)
    errs = []
    for lam in lams:
        n = max(1, int(round((lam - float(prob.load_factor.value)) * steps_per_unit)))
        start = float(prob.load_factor.value)
        load_loop(prob, np.linspace(start, lam, n + 1)[1:])
        u = interpolate_vector(prob.u, prob.mesh)
        tip = evaluate(u, [[L, B / 2]])[0]
        errs.append(float(np.hypot(tip[0] - exact_tip(lam)[0], tip[2] - exact_tip(lam)[1]) / L))
    return errs, time.perf_counter() - t0


def run(model, quick=True):
    """The rolled cantilever's tip at M/M_max = 0.25, 0.5 and 1, within 1 % of L. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    nx, ny = ((48, 2) if model == "koiter" else (24, 2)) if quick else (96, 4)
    lams = (0.25, 0.5, 1.0)
    rest = at_rest("cantilever", model, problem(model, nx, ny))
    errs, secs = tip_errors(model, nx, ny, lams)
    return [rest] + [compare(f"cantilever tip |err|/L at M/Mmax={lam:g}", model, e, 0.0, 0.01, secs / len(lams), scale=1.0,
                    note=f"{nx}x{ny} mesh") for lam, e in zip(lams, errs)]
