"""One leaf run: continuation in eps0 with stability, measurements and outputs in one folder.

Outputs (OUT/): config.toml, path.h5 (every accepted state: eps0, energies, measurements,
inertia, stable, mode, surface samples), states/ (each row's full state), displacement.bp
(VTX, for ParaView), the pictures, summary.json (with the configuration), checkpoint.npz and
checkpoint.prev.npz (for --restart); what the folder guarantees: leafshell.leaf.run_folder.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from leafshell.analysis import SurfaceSample, classify, measure_all, self_intersection
from leafshell.errors import ComputationFailed, on_rank0
from leafshell.io import states
from leafshell.io.run_files import RunFiles
from leafshell.leaf import run_folder
from leafshell.leaf.config import LeafConfig, discretisation
from leafshell.leaf.error_estimate import estimate_errors
from leafshell.leaf.mesh_estimate import size_report
from leafshell.leaf.error_estimate import warnings as error_warnings
from leafshell.leaf.options import continuation_options
from leafshell.leaf.resolution import mesh_resolution
from leafshell.leaf.scenario import build_leaf
from leafshell.runtime.resources import peak_memory_mb
from leafshell.shell.probe import evaluate
from leafshell.solve.continuation import Continuation
from leafshell.solve.factor_clock import FactorClock
from leafshell.solve.observer import ContinuationObserver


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
        """Sample the deformed surface at the current state (collective: every rank evaluates).

        Returns:
            The SurfaceSample of the grid, X NaN at the grid points outside the leaf.
        """
        self.update()
        vals = evaluate(self.u, self.points, outside="nan")
        X = np.zeros((len(self.x), len(self.y), 3))
        X[..., 0] = self.points[:, 0].reshape(X.shape[:2]) + vals[:, 0].reshape(X.shape[:2])
        X[..., 1] = self.points[:, 1].reshape(X.shape[:2]) + vals[:, 1].reshape(X.shape[:2])
        X[..., 2] = vals[:, 2].reshape(X.shape[:2]) + self.z0
        return SurfaceSample(self.x, self.y, X, self.W, self.L, self.R)


class RunOutput(ContinuationObserver):
    """The output of every reported state of a run into OUT: its row in path.h5 (the record,
    measurements, energies, mode; the surface sample every ``surfaces_every`` rows), its state
    in states/, a step of the field output. Keeps ``last`` = (record, measures, mode) and
    ``seconds``, the time it took. The first state that passes through itself is told once
    on stderr (rank 0)."""

    def __init__(self, files: RunFiles, sampler: SurfaceSampler, out: Path, surfaces_every: int):
        self.files, self.sampler, self.out, self.every = files, sampler, out, max(1, surfaces_every)
        self.last = None
        self.seconds = 0.0
        self.warned_crossing = False

    def on_state(self, problem, rec):
        """Write the state's row, state file and field-output step (collective).

        Args:
            problem: the problem, at the reported state.
            rec: its StepRecord (rec.step is its row).

        Returns:
            {"mode", "kappa_x", "w_max_over_W"} of the state, for the record's extra.
        """
        t_out = time.perf_counter()
        sample = self.sampler.sample()
        m = measure_all(sample)
        m["self_intersecting"] = passes_through_itself(sample)
        if m["self_intersecting"] == 1.0 and not self.warned_crossing:
            self.warned_crossing = True
            if problem.comm.rank == 0:
                print(f"warning: from eps0 = {rec.parameter:.6g} the leaf passes through itself (no self-contact in "
                      f"the model: states past it are not physical)", file=sys.stderr, flush=True)
        mode = classify(m, sample)
        record = {**rec.__dict__, "measures": m, "energies": problem.energies(), "mode": mode}
        self.files.append_state(record, sample if rec.step % self.every == 0 else None)
        states.save_row(self.out, rec.step, problem)
        self.files.write_vtx(float(rec.parameter))
        self.last = (rec, m, mode)
        self.seconds += time.perf_counter() - t_out
        return {"mode": mode, "kappa_x": m["kappa_x"], "w_max_over_W": m["w_max_over_W"]}


@run_folder.one_writer  # the folder's lock, taken before anything else and held to the end
def run_leaf(config: LeafConfig, out_dir, *, restart=False, overwrite=False, comm=None, progress=True,
             observers=()) -> dict:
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
        observers: ContinuationObservers (leafshell.solve.observer) of the continuation, told
            of each state after the run's own output of it (its row is in path.h5 and
            states/) and before its checkpoint.

    Returns:
        The summary dict (eps0_c, critical, eps0_final, energy, kappa_x, w_max_over_W,
        fold_angle, curl_angle (rad; leafshell.analysis.fold_angle and curl_angle), mode,
        stable, converged, sizes, times, counts, config). The caller should check
        summary['stable']; summary['converged'] is the final state's re-check.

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
    plan = _plan(config, out, restart, overwrite, comm)
    if plan.finished is not None:
        return plan.finished
    for line in size_report(config, plan.estimate):
        say(line)
    leaf = build_leaf(config, comm)
    res = _describe(leaf, config, plan, say)
    output = _open_output(leaf, config, plan, out, comm)
    opts = continuation_options(config, checkpoint_dir=str(out), progress=progress)
    leaf.eps0.value = config.eps0_start
    cont = Continuation(leaf.problem, leaf.eps0, options=opts, observers=[output, *observers], name="eps0")
    path, times = _follow(cont, config.eps0_max, plan.restart, output)
    last = output.last or _measured(path.records[-1], output.sampler)  # None: resumed at the end
    extra = _extra(cont, path, res, config)  # the continuation's counts, before the re-check's solve
    check = final_check(cont)
    cont.destroy()
    _refuse_unchecked(check, last[0])
    extra.update(_accuracy(leaf.problem, config, last, out, times))
    times = {"seconds": time.perf_counter() - t0, **times}
    summary = _summary(config, leaf, path, last, check, plan.estimate, times, extra)
    written = on_rank0(comm, _pictures, out, summary)  # before the summary, which means finished
    output.files.write_summary(summary)
    say(f"results in {out}: " + ", ".join(written) + ", path.h5, summary.json, displacement.bp")
    _report(say, summary, last, times)
    return summary


def _accuracy(problem, config, last, out, times) -> dict:
    """The summary's entries on how far the end state is from the mesh limit and from
    physics: ``error_estimate`` (warned above config.accuracy), ``self_intersecting_from``,
    ``peak_memory_mb``; adds ``error_estimate_seconds`` to ``times``. Collective."""
    from mpi4py import MPI

    comm = problem.comm
    rec, m, mode = last
    t0 = time.perf_counter()
    estimate = estimate_errors(problem, config, rec.parameter, {"energy": rec.energy, **m}, mode, comm)
    if comm.rank == 0:
        for w in error_warnings(estimate, config.accuracy):
            print(f"warning: {w}", file=sys.stderr, flush=True)
    times["error_estimate_seconds"] = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    return {"error_estimate": estimate, "self_intersecting_from": on_rank0(comm, first_crossing, out),
            "peak_memory_mb": comm.allreduce(peak_memory_mb(), op=MPI.MAX)}


def passes_through_itself(sample) -> float:
    """1.0 when the sampled surface passes through itself, 0.0 when not, NaN when the test
    cannot tell (a surface too crumpled for its bounded cost): path.h5's measure
    ``self_intersecting``."""
    try:
        return float(self_intersection(sample).intersects)
    except ValueError:
        return float("nan")


def first_crossing(out) -> float | None:
    """The first eps0 in OUT/path.h5 at which the leaf passes through itself (None: never)."""
    from leafshell.io.run_files import read_path

    data = read_path(out)
    flags = data["measures"].get("self_intersecting")
    if flags is None:
        return None
    rows = np.flatnonzero(np.asarray(flags) == 1.0)
    return float(data["parameter"][rows[0]]) if len(rows) else None


def _measured(rec, sampler):
    """(rec, measures, mode) of the current state, the one of ``rec``."""
    sample = sampler.sample()
    m = measure_all(sample)
    return rec, m, classify(m, sample)


def _extra(cont, path, res, config) -> dict:
    """The summary's entries on the work done: the discretisation (``auto`` resolved), switch
    attempts, the edge resolution, the continuation's counts and the work by record kind."""
    bending, membrane = discretisation(config)
    return {"discretisation": {"model": config.model, "bending": bending, "membrane": membrane},
            "switch_attempts": len(path.switches),
            "failed_switch_attempts": sum(not s.accepted for s in path.switches),
            "edge_wavelength_estimate": res.edge_wavelength, "edge_cell_size": res.edge_cell, **cont.counts(),
            "work_by_kind": path.work_by_kind()}


def _refuse_unchecked(check, rec):
    """ComputationFailed unless the final state ``rec`` passed its re-check ``check`` (final_check)."""
    if not check["converged"]:
        raise ComputationFailed(f"the final state at eps0 = {rec.parameter:.6g} fails its re-check: Newton from it "
                                f"{check['reason']} after {check['iterations']} iterations, changing it by "
                                f"{check['change']:.2e} of max |q| (residual {check['residual']:.3e}); "
                                f"no summary written")


def _report(say, summary, last, times):
    """The closing lines: the result and the solve time."""
    rec, m, mode = last
    say(f"eps0_c = {summary['eps0_c']}, final eps0 = {rec.parameter:.4g}: mode {mode}, "
        f"kappa_x = {m['kappa_x']:.4g} /mm, w_max/W = {m['w_max_over_W']:.4g}, stable = {rec.stable}")
    solve, factor = times["solve_seconds"], times["factorisation_seconds"]
    say(f"solve time {solve:.1f} s (measurements and output excluded), of it factorisations "
        f"{factor:.1f} s: ratio {solve / max(factor, 1e-300):.2f}")


def _plan(config, out, restart, overwrite, comm):
    """run_folder.plan, its notes told on stderr (rank 0, also with progress off)."""
    tell = (lambda text: print(text, file=sys.stderr, flush=True)) if comm.rank == 0 else (lambda text: None)
    plan = run_folder.plan(config, out, restart=restart, overwrite=overwrite, comm=comm)
    for note in plan.notes:
        tell(f"note: {note}")
    if plan.finished is not None:
        tell(f"note: {out}: the run is finished (eps0 = {plan.finished.get('eps0_final')}); nothing to resume")
    return plan


def _describe(leaf, config, plan, say):
    """Print what is run (mesh, model, sizes, resolution warnings); returns the mesh resolution."""
    prob = leaf.problem
    say(f"leaf: {leaf.mesh.describe()}")
    bending, membrane = discretisation(config)
    kind = f" (bending {bending}, membrane {membrane})" if config.model == "koiter" else ""
    say(f"      model {config.model}{kind}, {prob.num_dofs} dofs (estimated {plan.estimate}); "
        f"B_v/B_l = {leaf.stiffness_formula} = {leaf.stiffness_ratio:.4g}")
    res = mesh_resolution(leaf)
    for w in res.warnings():
        say(f"      warning: {w}")
    return res


def _open_output(leaf, config, plan, out, comm) -> RunOutput:
    """OUT's files made ready for the run (cut back to the checkpoint's rows on a restart,
    cleared on a replacement), the configuration written, the field output opened (its
    kept rows replayed on a restart); the run's output observer."""
    files = RunFiles(out, comm)
    if plan.restart:
        files.cut_back(plan.rows)
    elif plan.replace:
        files.clear()
    files.write_config({"leaf": config.as_dict()})
    sampler = SurfaceSampler(leaf, config.sample_nx, config.sample_ny)
    files.open_vtx([sampler.u])
    if plan.restart:
        _replay(files, sampler, leaf.problem, plan)
    return RunOutput(files, sampler, out, config.surfaces_every)


def _follow(cont, eps0_max, restart, output: RunOutput):
    """Run the continuation to eps0_max (the output closed afterwards); returns (path,
    {"solve_seconds": without the output's, "factorisation_seconds"}), the maxima over ranks."""
    from mpi4py import MPI

    comm = cont.problem.comm
    factor_clock = FactorClock(comm)
    t_run = time.perf_counter()
    try:
        path = cont.run(eps0_max, restart=restart)
    finally:
        output.files.close()
    solve_seconds = comm.allreduce(time.perf_counter() - t_run - output.seconds, op=MPI.MAX)
    return path, {"solve_seconds": solve_seconds, "factorisation_seconds": factor_clock.seconds()}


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
        "curl_angle": m["curl_angle"],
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
        **extra,
        "config": config.as_dict(),
    }


def _pictures(out, summary) -> list[str]:
    from leafshell.plot.run_plots import plot_run

    estimate = summary.get("error_estimate") or {}
    errors = estimate if estimate.get("same_state") else None
    return [p.name for p in plot_run(out, critical=summary["eps0_c"], errors=errors)]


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
