"""A leaf's shape measures at chosen strains, without a run folder (for comparisons of models).

The leaf is followed from eps0 = 0 as a run would follow it (branch switching at its
critical points), landing exactly on each of ``stations``; at each the deformed surface is
sampled and measured (leafshell.analysis.measure_all) and classified.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from leafshell.analysis import classify, measure_all
from leafshell.leaf.config import LeafConfig
from leafshell.leaf.options import continuation_options
from leafshell.leaf.scenario import build_leaf
from leafshell.solve.continuation import Continuation


@dataclass
class ShapeAt:
    """A leaf's shapes at chosen strains.

    Attributes:
        eps0_c: the first critical strain on the way (None if none).
        stations: {eps0: {"measures": dict of measure_all, "mode": classify's name, "stable":
            the state's Hessian check}}.
        dofs: the mesh's number of unknowns.
    """

    eps0_c: float | None
    stations: dict
    dofs: int


def shape_at(config: LeafConfig, stations, *, sample_R=None, comm=None, rod_options=None) -> ShapeAt:
    """Follow ``config``'s leaf to max(stations) and measure it at each station. Collective.

    Args:
        config: the LeafConfig (checked); its eps0_stations are replaced by ``stations``.
        stations: the eps0 values (dimensionless strains) to measure at.
        sample_R: the midvein half-width the fold angle's lamina halves start from (|y| >
            sample_R; default config.R, length), the same for models whose R means different
            things (a rod, a strip of another width).
        comm: MPI communicator (None: COMM_WORLD).
        rod_options: see :func:`leafshell.leaf.build_leaf`.

    Returns:
        The ShapeAt; the caller checks each station's ``stable``.

    Raises:
        ContinuationError: the path cannot reach the last station.
    """
    from leafshell.leaf.run import SurfaceSampler

    stations = tuple(sorted(float(s) for s in stations))
    leaf = build_leaf(config, comm, rod_options=rod_options)
    sampler = SurfaceSampler(leaf, config.sample_nx, config.sample_ny)
    sampler.R = config.R if sample_R is None else sample_R
    found = {}

    def on_state(problem, rec):
        hit = [s for s in stations if abs(rec.parameter - s) <= 1e-12 * max(1.0, s)]
        if hit:  # the last state at a station is the one the path goes on from
            sample = sampler.sample()
            m = measure_all(sample)
            found[hit[0]] = {"measures": m, "mode": classify(m, sample), "stable": bool(rec.stable)}
        return {}

    opts = continuation_options(replace(config, eps0_stations=list(stations)), progress=False)
    with Continuation(leaf.problem, leaf.eps0, options=opts, on_state=on_state, name="eps0") as cont:
        path = cont.run(stations[-1])
    crit = path.critical[0]["parameter"] if path.critical else None
    return ShapeAt(crit, found, leaf.problem.num_dofs)
