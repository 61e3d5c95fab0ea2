"""Print energy and tip position of the naghdi/koiter cantilever at M = Mmax/2 as JSON
(model "koiter-regge": koiter with the Regge-interpolated membrane strain; "koiter-hhj" as named)."""

import json
import sys

import leafshell  # noqa: F401
import numpy as np
from mpi4py import MPI

from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.solve.load_loop import load_loop
from leafshell.verify import cantilever

model, options = sys.argv[1], {}
if model == "koiter-regge":
    model, options = "koiter", {"membrane": "regge"}
prob = cantilever.problem(model, 16, 2, **options)
load_loop(prob, np.linspace(0, 0.5, 6)[1:])
tip = evaluate(interpolate_vector(prob.u, prob.mesh), [[cantilever.L, cantilever.B / 2]])[0]
energies = prob.energies()  # collective
energy = prob.energy()  # collective
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps({"energy": energy, "bending": energies["bending"]["total"], "tip": tip.tolist()}))
