"""Clamped semi-cylinder under an end point load (Sze, Liu & Lo 2004).

R = 1.016, L = 3.048, t = 0.03, E = 2.0685e7, nu = 0.3. Parameter domain
[-pi/2, pi/2] x [0, L] (angle, axial); one curved end clamped; straight edges symmetric
about z = 0; point load P downwards at the crown of the free end. Reference: Abaqus S4R 40x40,
../shared/reference/sze2004_clamped_semicylinder.csv (w = 1.71505 at P = 2000).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, rectangle
from leafshell.shell import Clamped, Material, PointForce, ReferenceSurface, ShellProblem, Symmetry
from leafshell.shell.fields import as_field
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import compare

R, L, T, E, NU, P_MAX = 1.016, 3.048, 0.03, 2.0685e7, 0.3, 2000.0
W_REFERENCE = 1.71505  # w at P = P_MAX
REFERENCE_CSV = Path(__file__).with_name("data") / "sze2004_clamped_semicylinder.csv"


def reference_curve():
    """The reference load-deflection curve (Abaqus S4R 40x40).

    Returns:
        (P, w): arrays of loads (force) and deflections under the load (length).
    """
    data = np.loadtxt(REFERENCE_CSV, delimiter=",", comments="#", skiprows=0, usecols=(0, 1), dtype=str)
    rows = [r for r in data if r[0].strip().replace(".", "").isdigit()]
    arr = np.array(rows, dtype=float)
    return arr[:, 0], arr[:, 1]


def problem(model, n=20, stretch=1.0, **model_options):
    """The semi-cylinder, P_MAX at unit load factor. Collective on COMM_WORLD.

    Args:
        model: a model name.
        n: cells in each direction of the n x n mesh of [-s pi/2, s pi/2] x [0, L] (even).
        stretch: s, the angle being x / s.
        **model_options: keywords of the model.

    Returns:
        The ShellProblem, at rest.

    Raises:
        ValueError: an odd n (the load sits at the crown).
    """
    if n % 2:
        raise ValueError("the semi-cylinder mesh needs an even number of cells around (load at the crown)")
    s = float(stretch)
    mesh, ft = rectangle((-s * np.pi / 2, 0.0), (s * np.pi / 2, L), n, n, diagonal="right")
    reference = ReferenceSurface.cylinder(R)
    if s != 1.0:  # a Constant: every stretch shares one compiled form
        reference = reference.stretched(as_field(s, mesh))
    return ShellProblem(mesh, material=Material(T, E, NU), model=model, model_options=model_options,
                        reference=reference, facet_tags=ft,
                        conditions=[Clamped(BOTTOM), Symmetry(LEFT, (0, 0, 1)), Symmetry(RIGHT, (0, 0, 1))],
                        loads=[PointForce((0.0, L), (0.0, 0.0, -P_MAX))])


def load_deflection(model, n=20, steps=10, **model_options):
    """Deflection under the load at the reference loads up to P_MAX. Collective on COMM_WORLD.

    Args:
        model: a model name.
        n: cells in each direction.
        steps: equal load steps to P_MAX (the reference loads are added to them).
        **model_options: keywords of the model.

    Returns:
        (P, w, iterations, seconds): the reference loads, the deflections there (length),
        the total Newton iterations and the wall time.
    """
    t0 = time.perf_counter()
    prob = problem(model, n, **model_options)
    P_ref, _ = reference_curve()
    targets = np.linspace(0, 1, steps + 1)[1:]
    its = 0
    ws = []
    for lam in sorted(set(np.round(np.concatenate([targets, P_ref[1:] / P_MAX]), 12))):
        its += load_loop(prob, [lam])
        if np.any(np.isclose(lam * P_MAX, P_ref[1:])):
            u = interpolate_vector(prob.u, prob.mesh)
            ws.append((lam * P_MAX, -evaluate(u, [[0.0, L]])[0][2]))
    P, w = np.array(ws).T
    return P, w, its, time.perf_counter() - t0


def run(model, quick=True):
    """The semi-cylinder's load-deflection curve against the reference. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    n = 20 if quick else 32
    rest = at_rest("semi-cylinder", model, problem(model, n))
    P, w, its, secs = load_deflection(model, n)
    P_ref, w_ref = reference_curve()
    w_ref_at = np.interp(P, P_ref, w_ref)
    known = "docs/models.md" if model == "koiter" else ""  # membrane locking: not met by koiter P2
    end = compare("semi-cylinder w(P=2000)", model, w[-1], W_REFERENCE, 0.005, secs,
                  note=f"{n}x{n} mesh, {its} Newton its", known=known)
    curve_err = float(np.max(np.abs(w - w_ref_at)) / np.max(w_ref))
    curve = compare("semi-cylinder max curve error / w_max", model, curve_err, 0.0, 0.02, secs, scale=1.0,
                    note=f"{len(P)} reference loads", known=known)
    return [rest, end, curve]
