"""One leaf run: continuation in eps0 with stability, measurements and outputs in one folder.

Outputs (OUT/): config.toml, path.h5 (every accepted state: eps0, energies by kind and
region, measurements, inertia, stable, mode, deformed-surface samples), states/ (the full
state of each row), displacement.bp (VTX, for ParaView: warp the parameter mesh by the
displacement), shape_final.png, curves.png, edge_profiles.png, summary.json (with the
configuration), checkpoint.npz and checkpoint.prev.npz (for --restart). What the folder
guarantees is in leafshell.leaf.run_folder and docs/reliability.md.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from leafshell.runtime import kill_points
from leafshell.analysis import SurfaceSample, classify, measure_all, self_intersection
from leafshell.errors import ComputationFailed, on_rank0
from leafshell.io import states
from leafshell.io.run_files import RunFiles
from leafshell.leaf import run_folder
from leafshell.leaf.config import LeafConfig
from leafshell.leaf.error_estimate import estimate_errors
from leafshell.leaf.error_estimate import warnings as error_warnings
from leafshell.leaf.options import continuation_options
from leafshell.leaf.resolution import mesh_resolution
from leafshell.leaf.scenario import build_leaf
from leafshell.shell.probe import evaluate
from leafshell.solve.continuation import Continuation
from leafshell.solve.factor_clock import FactorClock


class SurfaceSampler:
    """Deformed positions phi = phi0 + u on a structured (nx, ny) grid of parameter points
    (phi0 includes a geometric imperfection, if any)."""

    def __init__(self, leaf, nx, ny):
        from leafshell.runtime.compat import dolfinx, expression

        c = leaf.config
        lm = leaf.mesh
        self.x = np.linspace(-lm.L / 2, lm.L / 2, nx)
        self.y = np.linspace(-lm.W / 2, lm.W / 2, ny)
        X, Y = np.meshgrid(self.x, self.y, indexing="ij")
        self.points = np.column_stack([X.ravel(), Y.ravel()])
        self.leaf = leaf
        V = dolfinx.fem.functionspace(lm.mesh, ("Lagrange", 2, (3,)))
        self.u = dolfinx.fem.Function(V, name="displacement")
        self._expr = expression(leaf.problem.u, V)
        self.W, self.L, self.R = lm.W, lm.L, c.R
        self.z0 = 0.0
        if leaf.imperfection is not None:
            self.z0 = evaluate(leaf.imperfection, self.points, outside="nan")[:, 0].reshape(nx, ny)

    def update(self):
        """The displacement field ``u`` (what the field output writes) from the current state."""
        self.u.interpolate(self._expr)

    def sample(self) -> SurfaceSample:
        self.update()
        vals = evaluate(self.u, self.points, outside="nan")
        X = np.zeros((len(self.x), len(self.y), 3))
        X[..., 0] = self.points[:, 0].reshape(X.shape[:2]) + vals[:, 0].reshape(X.shape[:2])
        X[..., 1] = self.points[:, 1].reshape(X.shape[:2]) + vals[:, 1].reshape(X.shape[:2])
        X[..., 2] = vals[:, 2].reshape(X.shape[:2]) + self.z0
        return SurfaceSample(self.x, self.y, X, self.W, self.L, self.R)


def run_leaf(config: LeafConfig, out_dir, *, restart=False, overwrite=False, comm=None, progress=True) -> dict:
    """Run the leaf scenario; returns the summary (also written to OUT/summary.json).

    Everything is checked before anything is written (leafshell.leaf.run_folder.plan).
    Collective over ``comm``. Units are the config's: lengths in mm and moduli in MPa by
    convention (any consistent units work; only the printed labels say mm).

    Args:
        config: a checked LeafConfig (leafshell.leaf.config.load, from_dict or validate).
        out_dir: the output folder OUT.
        restart: resume from OUT's checkpoint (a finished run returns its summary and writes
            nothing).
        overwrite: replace a run in OUT.
        comm: MPI communicator (default COMM_WORLD).
        progress: print progress on rank 0 (notes go to stderr either way).

    Returns:
        The summary dict (eps0_c, critical, eps0_final, energy, kappa_x, w_max_over_W,
        fold_angle, mode, stable, converged, sizes, times, counts, config). The caller should
        check summary['stable']; summary['converged'] is the final state's re-check.

    Raises:
        UserError: on every rank, for a run that cannot start (mesh size, geometry, folder, or
            restart with overwrite).
        ContinuationError: when the path cannot go on.
        ComputationFailed: when the final state fails its re-check (no summary then; path.h5
            and the checkpoint stay).
    """
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    t0 = time.perf_counter()
    out = Path(out_dir)
    say = print if comm.rank == 0 and progress else (lambda *a, **k: None)
    tell = (lambda text: print(text, file=sys.stderr, flush=True)) if comm.rank == 0 else (lambda text: None)
    plan = run_folder.plan(config, out, restart=restart, overwrite=overwrite, comm=comm)
    for note in plan.notes:  # also with progress off
        tell(f"note: {note}")
    if plan.finished is not None:
        tell(f"note: {out}: the run is finished (eps0 = {plan.finished.get('eps0_final')}); nothing to resume")
        return plan.finished
    leaf = build_leaf(config, comm)
    prob = leaf.problem
    say(f"leaf: {leaf.mesh.describe()}")
    say(f"      model {config.model}, {prob.num_dofs} dofs (estimated {plan.estimate}); "
        f"B_v/B_l = {leaf.stiffness_formula} = {leaf.stiffness_ratio:.4g}")
    res = mesh_resolution(leaf)
    for w in res.warnings():
        say(f"      warning: {w}")
    files = RunFiles(out, comm)
    if plan.restart:
        files.cut_back(plan.rows)
    elif plan.replace:
        files.clear()
    files.write_config({"leaf": config.as_dict()})
    sampler = SurfaceSampler(leaf, config.sample_nx, config.sample_ny)
    files.open_vtx([sampler.u])
    if plan.restart:
        _replay(files, sampler, prob, plan)
    state = {"last": None, "output_seconds": 0.0, "warned_crossing": False}

    def on_state(problem, rec):
        t_out = time.perf_counter()
        sample = sampler.sample()
        m = measure_all(sample)
        m["self_intersecting"] = passes_through_itself(sample)
        if m["self_intersecting"] == 1.0 and not state["warned_crossing"]:
            tell(f"warning: from eps0 = {rec.parameter:.6g} the leaf passes through itself (no self-contact in the "
                 f"model: states past this are not physical)")
            state["warned_crossing"] = True
        mode = classify(m, sample)
        energies = problem.energies()
        record = {**rec.__dict__, "measures": m, "energies": energies, "mode": mode}
        keep = rec.step % max(1, config.surfaces_every) == 0
        files.append_state(record, sample if keep else None)
        kill_points.reached(f"row:{rec.step}")
        states.save_row(out, rec.step, problem)
        files.write_vtx(float(rec.parameter))
        state["last"] = (rec, m, mode)
        state["output_seconds"] += time.perf_counter() - t_out
        return {"mode": mode, "kappa_x": m["kappa_x"], "w_max_over_W": m["w_max_over_W"]}

    opts = continuation_options(config, checkpoint_dir=str(out), progress=progress)
    leaf.eps0.value = config.eps0_start
    cont = Continuation(prob, leaf.eps0, options=opts, on_state=on_state, name="eps0")
    factor_clock = FactorClock(comm)
    t_run = time.perf_counter()
    try:
        path = cont.run(config.eps0_max, restart=plan.restart)
    finally:
        files.close()
    solve_seconds = comm.allreduce(time.perf_counter() - t_run - state["output_seconds"], op=MPI.MAX)
    factor_seconds = factor_clock.seconds()
    if state["last"] is None:  # resumed at the end: the checkpoint's state is the last one
        sample = sampler.sample()
        m = measure_all(sample)
        state["last"] = (path.records[-1], m, classify(m, sample))
    rec, m, mode = state["last"]
    extra = {"switch_attempts": len(path.switches),
             "failed_switch_attempts": sum(not s.accepted for s in path.switches),
             "edge_wavelength_estimate": res.edge_wavelength, "edge_cell_size": res.edge_cell, **cont.counts(),
             "work_by_kind": path.work_by_kind()}  # the continuation's counts, before the re-check's solve
    check = final_check(cont)
    cont.destroy()
    if not check["converged"]:
        raise ComputationFailed(f"the final state at eps0 = {rec.parameter:.6g} fails its re-check: Newton from it "
                                f"{check['reason']} after {check['iterations']} iterations, changing it by "
                                f"{check['change']:.2e} of max |q| (residual {check['residual']:.3e}); "
                                f"no summary written")
    t_est = time.perf_counter()
    estimate = estimate_errors(prob, config, rec.parameter, {"energy": rec.energy, **m}, mode, comm)
    for w in error_warnings(estimate, config.accuracy):
        tell(f"warning: {w}")
    extra["error_estimate"] = estimate
    extra["self_intersecting_from"] = on_rank0(comm, first_crossing, out)
    extra["peak_memory_mb"] = comm.allreduce(peak_memory_mb(), op=MPI.MAX)
    times = {"seconds": time.perf_counter() - t0, "solve_seconds": solve_seconds,
             "factorisation_seconds": factor_seconds, "error_estimate_seconds": time.perf_counter() - t_est}
    summary = _summary(config, leaf, path, state["last"], check, plan.estimate, times, extra)
    files.write_summary(summary)
    written = on_rank0(comm, _pictures, out)
    say(f"results in {out}: " + ", ".join(written) + ", path.h5, summary.json, displacement.bp")
    say(f"eps0_c = {summary['eps0_c']}, final eps0 = {rec.parameter:.4g}: mode {mode}, "
        f"kappa_x = {m['kappa_x']:.4g} /mm, w_max/W = {m['w_max_over_W']:.4g}, stable = {rec.stable}")
    say(f"solve time {solve_seconds:.1f} s (measurements and output excluded), of it factorisations "
        f"{factor_seconds:.1f} s: ratio {solve_seconds / max(factor_seconds, 1e-300):.2f}")
    return summary


def passes_through_itself(sample) -> float:
    """1.0 when the sampled surface passes through itself, 0.0 when not, NaN when the test
    cannot tell (a surface too crumpled for its bounded cost): path.h5's measure
    ``self_intersecting``."""
    try:
        return float(self_intersection(sample).intersects)
    except ValueError:
        return float("nan")


def peak_memory_mb() -> float:
    """This process's peak resident memory so far (MB; Linux's ru_maxrss is in kB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def first_crossing(out) -> float | None:
    """The first eps0 in OUT/path.h5 at which the leaf passes through itself (None: never)."""
    from leafshell.io.run_files import read_path

    data = read_path(out)
    flags = data["measures"].get("self_intersecting")
    if flags is None:
        return None
    rows = np.flatnonzero(np.asarray(flags) == 1.0)
    return float(data["parameter"][rows[0]]) if len(rows) else None


def _summary(config, leaf, path, last, check, estimate, times, extra) -> dict:
    """summary.json's content: the end state ``last`` = (record, measures, mode), the
    critical points, the final re-check, sizes, ``times``, ``extra`` and the configuration."""
    rec, m, mode = last
    reactions, scale = leaf.problem.support_reactions()
    eps0_c = path.critical[0]["parameter"] if path.critical else None
    return {
        "eps0_c": eps0_c,
        "critical": path.critical,
        "eps0_final": rec.parameter,
        "energy": rec.energy,
        "kappa_x": m["kappa_x"],
        "w_max_over_W": m["w_max_over_W"],
        "fold_angle": m["fold_angle"],
        "mode": mode,
        "stable": bool(rec.stable),
        "negative_directions": rec.negative,
        "converged": check["converged"],
        "final_check_iterations": check["iterations"],
        "final_check_change": check["change"],
        "final_residual": check["residual"],
        "B_v_over_B_l": leaf.stiffness_ratio,
        "dofs": leaf.problem.num_dofs,
        "dofs_estimated": estimate,
        "steps": len(path.records),
        "support_reaction_max": reactions,
        "residual_scale": scale,
        **times,
        "critical_parameter": eps0_c,
        **extra,
        "config": config.as_dict(),
    }


def _pictures(out) -> list[str]:
    from leafshell.plot.run_plots import plot_run

    return [p.name for p in plot_run(out)]


def _replay(files, sampler, problem, plan):
    """Rebuild the field output of the rows a restart keeps from their saved states (the
    output is opened afresh); problem.q is restored."""
    q = problem.q.x.array.copy()
    rows = on_rank0(problem.comm, states.rows_present, plan.out)
    for row in range(min(rows, plan.rows)):
        problem.q.x.array[:] = states.load_row(plan.out, row, problem)
        sampler.update()
        files.write_vtx(float(plan.parameters[row]))
    problem.q.x.array[:] = q


CHECK_RTOL = 1e-6  # largest change of the final state, relative to max |q|, that its re-check allows


def final_check(cont) -> dict:
    """Newton from the final state (the state is restored afterwards): an equilibrium is
    where it converges without moving, so {"converged": it converged and changed the state by
    at most CHECK_RTOL max |q| (max norm), "iterations", "residual", "change": that relative
    change} (collective)."""
    from mpi4py import MPI

    prob = cont.problem
    q = prob.q.x.array.copy()
    try:
        res = cont.solver.solve(check=False)
        comm = prob.comm
        change = comm.allreduce(float(np.max(np.abs(prob.q.x.array - q), initial=0.0)), op=MPI.MAX)
        scale = comm.allreduce(float(np.max(np.abs(q), initial=0.0)), op=MPI.MAX)
    finally:
        prob.q.x.array[:] = q
        prob.q.x.scatter_forward()
    relative = change / scale if scale > 0 else change
    return {"converged": bool(res.converged and relative <= CHECK_RTOL), "iterations": res.iterations,
            "residual": res.residual, "change": relative, "reason": res.reason_name}
