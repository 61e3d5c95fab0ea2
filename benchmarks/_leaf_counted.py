"""Run one leaf and print its summary with counted work, for any leafshell version on sys.path.

    PYTHONPATH=CHECKOUT python benchmarks/_leaf_counted.py OUT_DIR [key=value ...]

Counts every matrix assembly (dolfinx.fem.petsc.assemble_matrix into a PETSc matrix) and
every numeric factorisation (PETSc's MatLUFactorNum and MatCholFctrNum events) during the
run, so two versions of the code are measured the same way. Prints one JSON line:
{"leafshell": path of the package run, "wall_seconds", "assemblies", "factorisations",
"summary": summary.json}. Used by continuation_cost.py --beside.
"""

from __future__ import annotations

import json
import sys
import time

import leafshell
import dolfinx.fem.petsc as fem_petsc
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.leaf import config as lc
from leafshell.leaf import run_leaf

EVENTS = ("MatLUFactorNum", "MatCholFctrNum")


def main(argv):
    out, sets = argv[0], argv[1:]
    counter = {"assemblies": 0}
    original = fem_petsc.assemble_matrix

    def counted(*args, **kwargs):
        if args and isinstance(args[0], PETSc.Mat):
            counter["assemblies"] += 1
        return original(*args, **kwargs)

    fem_petsc.assemble_matrix = counted
    PETSc.Log.begin()
    before = {e: PETSc.Log.Event(e).getPerfInfo()["count"] for e in EVENTS}
    t0 = time.perf_counter()
    summary = run_leaf(lc.load(None, sets), out, progress=False)
    wall = time.perf_counter() - t0
    factorisations = sum(PETSc.Log.Event(e).getPerfInfo()["count"] - before[e] for e in EVENTS)
    if MPI.COMM_WORLD.rank == 0:
        print(json.dumps({"leafshell": leafshell.__file__, "wall_seconds": wall, "assemblies": counter["assemblies"],
                          "factorisations": int(factorisations), "summary": summary}, default=str))


if __name__ == "__main__":
    main(sys.argv[1:])
