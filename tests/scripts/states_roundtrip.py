"""Save or load a solved semi-cylinder state and print its energy as JSON (any number of ranks).

Usage: states_roundtrip.py save|load FILE MODEL. ``save`` solves the semi-cylinder (load
factor 0.05) and writes its state to FILE; ``load`` reads FILE into a fresh problem.
"""

import json
import sys

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.io import states
from leafshell.solve.newton import NewtonSolver
from leafshell.verify import semicylinder

action, path, model = sys.argv[1:4]
prob = semicylinder.problem(model, 6)
prob.load_factor.value = 0.05
if action == "save":
    res = NewtonSolver(prob).solve()
    assert res.converged, res
    states.save(path, prob, {"state": prob.q.x.array})
else:
    prob.q.x.array[:] = states.load(path, prob)["state"]
energy = prob.energy()  # collective
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps({"energy": energy, "ranks": MPI.COMM_WORLD.size}))
