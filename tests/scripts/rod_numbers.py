"""Print the rod-and-strip arc (8 edges, full end moment) and the coarse rod leaf's eps0_c as JSON."""

import json
import sys
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parents[2]), str(Path(__file__).resolve().parents[1])]  # this tree's

import leafshell  # noqa: E402, F401
import numpy as np  # noqa: E402
from mpi4py import MPI  # noqa: E402

from test_rod import L, strip_with_rod  # noqa: E402
from test_rod_leaf import eps0_c, rod_leaf  # noqa: E402

from leafshell.shell.probe import evaluate, interpolate_vector  # noqa: E402
from leafshell.solve.load_loop import load_loop  # noqa: E402

prob = strip_with_rod(8)
load_loop(prob, np.linspace(0, 1, 5)[1:])
ends = evaluate(interpolate_vector(prob.u, prob.mesh), [[L / 2, 0.0], [-L / 2, 0.0]])
energies = prob.energies()  # collective
energy = prob.energy()  # collective
crit = eps0_c(rod_leaf())
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps({"energy": energy, "rod_bending": energies["bending"]["midvein"], "ends": ends.tolist(),
                      "eps0_c": crit}))
