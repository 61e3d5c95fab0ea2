"""Print (JSON, rank 0) the arclength path of the hinged roof: loads, deflections, inertia."""

import json

import leafshell  # noqa: F401
from mpi4py import MPI

from leafshell.solve.continuation import Continuation, ContinuationOptions
from leafshell.verify import roof

prob = roof.problem()
opts = ContinuationOptions(step=0.1, max_step=0.5, min_step=1e-5, target_its=5, switch=False, progress=False,
                           method="arclength")
path = Continuation(prob, prob.load_factor, options=opts, name="load").run(3.0)
out = {"load": [r.parameter for r in path.records], "w": [r.max_deflection for r in path.records],
       "negative": [r.negative for r in path.records], "its": [r.newton_its for r in path.records],
       "limits": [c["parameter"] for c in path.critical],
       "kinds": [c["kind"] for c in path.critical], "located": [c.get("located", False) for c in path.critical],
       "end": prob.energy()}
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps(out))
