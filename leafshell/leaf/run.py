"""One leaf run: continuation in eps0 with stability, measurements and outputs in one folder.

Outputs (OUT/): config.toml, path.h5 (every accepted state: eps0, energies by kind and
region, measurements, inertia, stable, mode, deformed-surface samples), displacement.bp
(VTX, for ParaView: warp the parameter mesh by the displacement), shape_final.png,
curves.png, edge_profiles.png, summary.json, checkpoint.* (for --restart).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from leafshell.analysis import SurfaceSample, classify, measure_all
from leafshell.io.run_files import RunFiles
from leafshell.leaf.config import LeafConfig
from leafshell.leaf.resolution import mesh_resolution
from leafshell.leaf.scenario import build_leaf
from leafshell.shell.probe import evaluate
from leafshell.leaf.options import continuation_options
from leafshell.solve.continuation import Continuation
from leafshell.solve.factor_clock import FactorClock


class SurfaceSampler:
    """Deformed positions phi = phi0 + u on a structured (nx, ny) grid of parameter points
    (phi0 includes a geometric imperfection, if any)."""

    def __init__(self, leaf, nx, ny):
        from leafshell.compat import dolfinx, expression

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

    def sample(self) -> SurfaceSample:
        self.u.interpolate(self._expr)
        vals = evaluate(self.u, self.points, outside="nan")
        X = np.zeros((len(self.x), len(self.y), 3))
        X[..., 0] = self.points[:, 0].reshape(X.shape[:2]) + vals[:, 0].reshape(X.shape[:2])
        X[..., 1] = self.points[:, 1].reshape(X.shape[:2]) + vals[:, 1].reshape(X.shape[:2])
        X[..., 2] = vals[:, 2].reshape(X.shape[:2]) + self.z0
        return SurfaceSample(self.x, self.y, X, self.W, self.L, self.R)


def run_leaf(config: LeafConfig, out_dir, *, restart=False, comm=None, progress=True) -> dict:
    """Run the leaf scenario; returns the summary (also written to OUT/summary.json).

    The caller should check summary['stable'] and summary['converged']."""
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    t0 = time.perf_counter()
    out = Path(out_dir)
    leaf = build_leaf(config, comm)
    prob = leaf.problem
    say = print if comm.rank == 0 and progress else (lambda *a, **k: None)
    say(f"leaf: {leaf.mesh.describe()}")
    say(f"      model {config.model}, {prob.num_dofs} dofs; B_v/B_l = {leaf.stiffness_formula} = "
        f"{leaf.stiffness_ratio:.4g}")
    res = mesh_resolution(leaf)
    for w in res.warnings():
        say(f"      warning: {w}")
    files = RunFiles(out, comm)
    if not restart:
        files.truncate(0)
    files.write_config({"leaf": config.as_dict()})
    sampler = SurfaceSampler(leaf, config.sample_nx, config.sample_ny)
    files.open_vtx([sampler.u])
    state = {"last": None, "output_seconds": 0.0}

    def on_state(problem, rec):
        t_out = time.perf_counter()
        sample = sampler.sample()
        m = measure_all(sample)
        mode = classify(m, sample)
        energies = problem.energies()
        record = {**rec.__dict__, "measures": m, "energies": energies, "mode": mode}
        keep = rec.step % max(1, config.surfaces_every) == 0
        files.append_state(record, sample if keep else None)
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
        path = cont.run(config.eps0_max, restart=restart)
    finally:
        files.close()
    solve_seconds = comm.allreduce(time.perf_counter() - t_run - state["output_seconds"], op=MPI.MAX)
    factor_seconds = factor_clock.seconds()
    rec, m, mode = state["last"]
    reactions, scale = prob.support_reactions()
    summary = {
        "eps0_c": path.critical[0]["parameter"] if path.critical else None,
        "critical": path.critical,
        "eps0_final": rec.parameter,
        "energy": rec.energy,
        "kappa_x": m["kappa_x"],
        "w_max_over_W": m["w_max_over_W"],
        "fold_angle": m["fold_angle"],
        "mode": mode,
        "stable": bool(rec.stable),
        "negative_directions": rec.negative,
        "converged": True,  # every reported state is a converged Newton solve (else an error is raised)
        "B_v_over_B_l": leaf.stiffness_ratio,
        "dofs": prob.num_dofs,
        "steps": len(path.records),
        "support_reaction_max": reactions,
        "residual_scale": scale,
        "seconds": time.perf_counter() - t0,
        "solve_seconds": solve_seconds,
        "factorisation_seconds": factor_seconds,
        "critical_parameter": path.critical[0]["parameter"] if path.critical else None,
        "switch_attempts": len(path.switches),
        "failed_switch_attempts": sum(not s.accepted for s in path.switches),
        "edge_wavelength_estimate": res.edge_wavelength,
        "edge_cell_size": res.edge_cell,
        **cont.counts(),
        "work_by_kind": path.work_by_kind(),
    }
    files.write_summary(summary)
    if comm.rank == 0:
        from leafshell.plot.run_plots import plot_run

        written = plot_run(out)
        say(f"results in {out}: " + ", ".join(p.name for p in written) + ", path.h5, summary.json, displacement.bp")
        say(f"eps0_c = {summary['eps0_c']}, final eps0 = {rec.parameter:.4g}: mode {mode}, "
            f"kappa_x = {m['kappa_x']:.4g} /mm, w_max/W = {m['w_max_over_W']:.4g}, stable = {rec.stable}")
        say(f"solve time {solve_seconds:.1f} s (measurements and output excluded), of it factorisations "
            f"{factor_seconds:.1f} s: ratio {solve_seconds / max(factor_seconds, 1e-300):.2f}")
    comm.barrier()
    return summary
