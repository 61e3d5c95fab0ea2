"""Patch tests: a compatible target gives zero energy and zero residual at phi = phi0.

Flat: phi0 = plane, abar = I, bbar = 0. Cylinder: phi0 a cylinder patch with its own
abar, bbar. The residual is reported relative to the residual at a random state of
amplitude 1e-3 (so the number is independent of units).
"""

from __future__ import annotations

import time

import ufl

from leafshell.meshing.rectangle import rectangle
from leafshell.shell import Material, ReferenceSurface, ShellProblem
from leafshell.shell.state_fields import random_state
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import CaseResult


def residual_norm(problem):
    """Euclidean norm of the residual at the current state. Collective.

    Args:
        problem: the ShellProblem.

    Returns:
        ||dE/dq|| over the owned entries of all ranks (force units).
    """
    b = problem.assemble_residual()
    n = b.norm()
    b.destroy()
    return n


def run(model, quick=True):
    """The patch tests, flat and cylindrical (fvk: flat only): energy and residual at phi0. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    out = []
    for name, ref in (("flat", ReferenceSurface.plane()), ("cylinder", ReferenceSurface.cylinder(2.0))):
        if model == "fvk" and not ref.flat:
            continue  # fvk has no curved reference (documented limitation of the model)
        t0 = time.perf_counter()
        mesh, _ = rectangle((-0.5, 0.0), (0.5, 1.0), 4, 4)
        kwargs = {}
        if name == "flat":
            kwargs = dict(abar=ufl.Identity(2), bbar=ufl.as_matrix([[0.0, 0.0], [0.0, 0.0]]))
        prob = ShellProblem(mesh, material=Material(0.01, 1.0e3, 0.3), model=model, reference=ref, **kwargs)
        out.append(at_rest(f"patch {name} (free, shifted)", model, prob, free=True))
        energy0, r0 = prob.energy(), residual_norm(prob)
        random_state(prob, 1e-3)
        energy1, r1 = prob.energy(), residual_norm(prob)
        secs = time.perf_counter() - t0
        rel_r = r0 / r1
        rel_e = abs(energy0) / abs(energy1)
        for what, val in (("residual", rel_r), ("energy", rel_e)):
            out.append(CaseResult(f"patch {name}: {what} at phi0 / at random state", model, val, 0.0, val,
                                  bool(val < 1e-10), secs / 2, 1e-10))
    return out
