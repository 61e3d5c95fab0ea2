"""Cold form compilation time per model: all forms of a representative problem compiled
into an empty cache directory (so nothing is reused), against the 60 s budget.

The representative problem is the clamped semi-cylinder (curved reference, Dirichlet and,
for koiter, Nitsche edges, point load); fvk gets a flat plate with the same conditions.
"""

from __future__ import annotations

import tempfile
import time

import numpy as np

from leafshell.meshing.rectangle import BOTTOM, LEFT, RIGHT, rectangle
from leafshell.shell import Clamped, Material, PointForce, ReferenceSurface, ShellProblem, Symmetry
from leafshell.verify.result import CaseResult

BUDGET = 60.0  # seconds


def _cpu_seconds() -> float:
    import resource

    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def cold_compile_seconds(model) -> tuple[float, float]:
    """The time to build a ShellProblem (all forms compiled) with an empty JIT cache.

    Args:
        model: a model name.

    Returns:
        (CPU seconds including the C compiler, wall seconds); the CPU time is what counts on
        a shared machine.
    """
    mesh, ft = rectangle((-np.pi / 2, 0.0), (np.pi / 2, 3.0), 4, 4, diagonal="right")
    ref = ReferenceSurface.plane() if model == "fvk" else ReferenceSurface.cylinder(1.0)
    normal = (0, 1, 0) if model == "fvk" else (0, 0, 1)
    with tempfile.TemporaryDirectory(prefix="leafshell-jit-") as cache:
        t0, c0 = time.perf_counter(), _cpu_seconds()
        ShellProblem(mesh, material=Material(0.03, 2e7, 0.3), model=model, reference=ref, facet_tags=ft,
                     conditions=[Clamped(BOTTOM), Symmetry(LEFT, (1, 0, 0) if model == "fvk" else normal),
                                 Symmetry(RIGHT, (1, 0, 0) if model == "fvk" else normal)],
                     loads=[PointForce((0.0, 3.0), (0.0, 0.0, -1.0))], jit_options={"cache_dir": cache})
        return _cpu_seconds() - c0, time.perf_counter() - t0


def run(model, quick=True):
    """Cold compilation CPU time against the 60 s budget. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    cpu, wall = cold_compile_seconds(model)
    return [CaseResult("cold form compilation, CPU s (budget 60 s)", model, cpu, BUDGET, cpu / BUDGET,
                       bool(cpu <= BUDGET), wall, 1.0, f"empty JIT cache; wall {wall:.1f} s; rel_error = s / budget")]
