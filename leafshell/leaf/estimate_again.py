"""A finished run's discretisation error estimated again (``leafshell estimate RUN ...``).

For a run finished without an estimate (``error_estimate = none``), or with one made by an
earlier version, this relaxes the run's end state on the mesh refined once
(leafshell.leaf.error_estimate.estimate_errors) and replaces summary.json's
``error_estimate`` (atomically, holding the folder's lock); nothing else in the folder
changes. A sweep's table (sweep.csv) shows the new numbers when the sweep is run again
(its finished points are read, not recomputed).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path


def estimate_again(run_dir, comm=None, *, say=print) -> dict:
    """Estimate the error of a finished run's end state again and store it in its summary.json.

    Args:
        run_dir: a finished run folder (summary.json and states/).
        comm: MPI communicator (default COMM_WORLD); collective.
        say: where the result line goes (rank 0).

    Returns:
        The new ``error_estimate`` (relative errors; the caller checks ``same_state``).

    Raises:
        UserError: the run is not finished, has no saved states, or its folder is in use.
    """
    from mpi4py import MPI

    from leafshell.io.run_files import write_summary
    from leafshell.leaf.error_estimate import estimate_errors
    from leafshell.leaf.remesh import finished_leaf
    from leafshell.leaf.run_folder import lock

    comm = comm or MPI.COMM_WORLD
    run_dir = Path(run_dir)
    with lock(run_dir, comm, what="estimate"):
        leaf, config, summary = finished_leaf(run_dir, comm)
        values = {k: summary.get(k) for k in ("energy", "kappa_x", "w_max_over_W", "fold_angle")}
        t0 = time.perf_counter()
        config = dataclasses.replace(config, error_estimate="refine")
        estimate = estimate_errors(leaf.problem, config, float(leaf.eps0.value), values, summary.get("mode"), comm)
        seconds = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
        if comm.rank == 0:
            write_summary(run_dir, {**summary, "error_estimate": estimate, "error_estimate_seconds": seconds})
            say(f"{run_dir}: {_line(estimate)} ({seconds:.0f} s)")
    return estimate


def _line(estimate: dict) -> str:
    """One line: the relative errors, or why there are none."""
    if "same_state" not in estimate:
        return estimate["method"]
    if not estimate["same_state"]:
        r = estimate["refined"]
        return "no estimate: " + ("the refined relaxation did not converge" if not r["converged"] else
                                  f"the refined mesh relaxes to another state ({r['mode']})")
    return ", ".join(f"{k} {estimate[k]:.2%}" for k in ("energy", "kappa_x", "w_max_over_W", "fold_angle")
                     if estimate.get(k) is not None)
