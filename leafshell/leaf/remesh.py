"""A finished run's final state carried onto another run's mesh, relaxed there and checked.

Two meshes of one leaf can end their paths in different stable states (at the thin, soft
corner of the paper's grid a C-curl and an S-curl whose energies are within 0.5 %): which
state a path reaches is then not a property of the mesh. Carrying each mesh's end state onto
the other mesh tells the two apart: if the carried state relaxes to a stable state there, both
states exist on both meshes, and their energies, compared on one mesh, say which is lower.

The carried state is interpolated (leafshell.shell.transfer), moved by the rigid motion that
puts it back on the target's 3-2-1 pins (the two meshes' pin vertices differ; koiter's and
naghdi's energies do not change under a rigid motion), relaxed by energy descent from where it lands and
polished by Newton (leafshell.solve.branch_switch.descend_and_polish) at the source run's
final eps0. It is reported stable only if Newton converged, the Hessian has no negative or
zero direction, and the energy is finite with a non-negative elastic part. Koiter and naghdi
leaves on the flat reference only (no imperfection as geometry): the alignment is rigid for those.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from leafshell.errors import UserError
from leafshell.io import states
from leafshell.io.run_files import SUMMARY_FILE
from leafshell.leaf import config as leaf_config

RELAX_MAX_IT = 100  # Newton iterations of a relaxation's polish: the h/W = 1e-3, B_v/B_l = 0.3 leaf's took 26


@dataclass
class CarriedState:
    """The relaxed state on the target mesh.

    Attributes:
        source: the source run's directory.
        target: the name of the target mesh (a run directory, or ``carry_onto``'s ``target``).
        eps0: the shrinkage the state is relaxed at (the source run's final eps0).
        converged: the Newton polish converged (else nothing below is meaningful).
        stable: converged, no negative or zero Hessian direction, a finite energy with a
            non-negative elastic part.
        negative: the Hessian's negative directions (-1 when not converged).
        energy: total energy (N mm with the config's units).
        elastic_energy: its elastic part (N mm).
        mode: classify's name of the shape (None when not converged).
        kappa_x: midvein curvature (1/mm; None when not converged).
        w_max_over_W: cross-section w_max / W (None when not converged).
        newton_iterations: of the final polish.
        dofs: the target mesh's number of unknowns.
        fold_angle: the fold angle (rad; None when not converged).
    """

    source: str
    target: str
    eps0: float
    converged: bool
    stable: bool
    negative: int
    energy: float
    elastic_energy: float
    mode: str | None
    kappa_x: float | None
    w_max_over_W: float | None
    newton_iterations: int
    dofs: int
    fold_angle: float | None = None


def finished_run(run_dir) -> tuple:
    """(LeafConfig, summary dict) of the finished run in ``run_dir``, the configuration the one
    its summary was written for; UserError without one."""
    run_dir = Path(run_dir)
    path = run_dir / SUMMARY_FILE
    if not path.exists():
        raise UserError(f"{run_dir}: no {SUMMARY_FILE}: the run is not finished")
    try:
        summary = json.loads(path.read_text())
        return leaf_config.from_dict(summary["config"]), summary
    except (ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{path} cannot be read as a run's summary: {exc}") from None


def _leaf_at(config, eps0, comm):
    """The leaf of ``config`` with eps0 set."""
    from leafshell.leaf.scenario import build_leaf

    leaf = build_leaf(config, comm)
    leaf.eps0.value = eps0
    return leaf


def _final_leaf(run_dir, config, summary, comm, eps0=None):
    """The leaf of the finished run in ``run_dir`` (its config and summary) with its final state
    loaded at its final eps0, or the state of its row at ``eps0``."""
    row, at = -1, summary["eps0_final"]
    if comm.rank == 0:
        row = states.rows_present(run_dir) - 1
        if eps0 is not None:
            from leafshell.io.run_files import read_path

            params = np.asarray(read_path(run_dir)["parameter"], dtype=float)
            hits = np.flatnonzero(np.isclose(params, eps0, rtol=1e-9, atol=0.0))
            row = int(hits[-1]) if len(hits) and hits[-1] <= row else -2
            at = eps0
    row = comm.bcast(row, root=0)
    if row == -2:
        raise UserError(f"{run_dir}: no saved state at eps0 = {eps0} (a station of the run lands on it exactly)")
    if row < 0:
        raise UserError(f"{run_dir}: no saved states")
    leaf = _leaf_at(config, at, comm)
    leaf.problem.q.x.array[:] = states.load_row(run_dir, row, leaf.problem)
    leaf.problem.q.x.scatter_forward()
    return leaf


def finished_leaf(run_dir, comm=None, *, eps0=None) -> tuple:
    """The leaf of a finished run with its end state loaded, at its final eps0. Collective.

    Args:
        run_dir: a finished run folder (summary.json and states/).
        comm: MPI communicator (default COMM_WORLD).
        eps0: load the state of the run's row at this shrinkage instead (e.g. one of its
            eps0_stations, which the path lands on exactly).

    Returns:
        (leaf, config, summary): the built leaf (leafshell.leaf.scenario.Leaf) holding the
        state, with its eps0 set, the run's LeafConfig and its summary dict.

    Raises:
        UserError: the run is not finished, has no saved states, or none at ``eps0``.
    """
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    config, summary = finished_run(run_dir)
    return _final_leaf(Path(run_dir), config, summary, comm, eps0), config, summary


def _frame(e1, side):
    """Right-handed orthonormal columns (e1, e2, e3) with e2 along the part of ``side`` normal to e1."""
    w = side - (side @ e1) * e1
    e2 = w / np.linalg.norm(w)
    return np.column_stack([e1, e2, np.cross(e1, e2)])


def align_to_pins(problem) -> None:
    """Move problem.q (koiter, naghdi on the flat reference phi0 = (x, y, 0)) by the rigid motion
    after which it meets the problem's free-floating pins (leafshell.shell.conditions.FreeFloating):
    u = 0 at the origin vertex, u_y = u_z = 0 at the axis vertex, u_z = 0 at the side vertex.
    The displacement moves (phi -> o + R (phi - p_o), also its bubble part) and naghdi's director
    turns with it (d -> R d); koiter-hhj's moments are left for the caller's relaxation.
    Collective."""
    from leafshell.shell.transfer import collapsed

    comm = problem.comm
    pins = [np.array([p[0], p[1], 0.0]) for p in problem.support_points]
    S, _ = problem.model.state_layout(problem.V)[0]  # the displacement's sub-space
    C, dofs = collapsed(problem.q, S)
    X, one = _interpolated(C, lambda x: x), _interpolated(C, np.ones_like)  # a bubble's dofs: 0 in both
    u = problem.q.x.array[dofs].reshape(-1, 3)
    node = np.isclose(one[:, 0], 1.0)  # the P2 nodes (not a bubble's dof)
    tol = 1e-9 * problem._size()

    def deformed(p):  # phi = x + u at the pin vertex (a P2 node), from the rank that has it
        i = np.flatnonzero(node & (np.linalg.norm(X[:, :2] - p[:2], axis=1) < tol))
        found = [v for v in comm.allgather(X[i[0]] + u[i[0]] if len(i) else None) if v is not None]
        return found[0]

    o, a, s = pins
    po, pa, ps = (deformed(p) for p in pins)
    d = np.linalg.norm(pa - po)
    dy = a[1] - o[1]
    if d <= abs(dy):  # the axis pin's image cannot reach its line: no rigid motion meets the pins
        raise ValueError(f"align_to_pins: the pins are {d:.6g} apart in the state, less than their offset {abs(dy):.6g}")
    dx = math.copysign(math.sqrt(d * d - dy * dy), a[0] - o[0])
    f1 = np.array([dx, dy, 0.0]) / d  # the axis pin's image lies on its line y = a_y, z = 0
    F = _frame(f1, np.array([-f1[1], f1[0], 0.0]))  # e3 = z: the side pin's image at z = 0
    G = _frame((pa - po) / d, ps - po)
    if (s - o) @ F[:, 1] < 0:  # keep the side pin on its side
        G[:, 1:] *= -1
    R = F @ G.T
    problem.q.x.array[dofs] = (one * (o - po @ R.T) + (X + u) @ R.T - X).ravel()
    if problem.model.name == "naghdi":
        _turn_directors(problem, R)
    problem.q.x.scatter_forward()


def _interpolated(C, f):
    """The dof values of f (x -> values, x of shape (3, n)) interpolated into the space C."""
    import dolfinx

    g = dolfinx.fem.Function(C)
    g.interpolate(f)
    return g.x.array.reshape(-1, 3).copy()


def _turn_directors(problem, R):
    """Turn naghdi's director d(b) = (cos b1 sin b2, -sin b1, cos b1 cos b2) (the flat reference's
    frame) to R d at every node: b1 = -asin(d_y), b2 = atan2(d_x, d_z) on the branch nearest the
    old b2 (a leaf rolled past half a turn has |b2| > pi). Not collective (ghosts included)."""
    from leafshell.shell.transfer import collapsed

    _, dofs = collapsed(problem.q, problem.model.state_layout(problem.V)[1][0])
    b = problem.q.x.array[dofs].reshape(-1, 2)
    d = np.column_stack([np.cos(b[:, 0]) * np.sin(b[:, 1]), -np.sin(b[:, 0]), np.cos(b[:, 0]) * np.cos(b[:, 1])]) @ R.T
    b1 = -np.arcsin(np.clip(d[:, 1], -1.0, 1.0))
    b2 = np.arctan2(d[:, 0], d[:, 2])
    b2 += 2 * np.pi * np.round((b[:, 1] - b2) / (2 * np.pi))
    problem.q.x.array[dofs] = np.column_stack([b1, b2]).ravel()


def carry_onto(source_dir, config, comm=None, *, target: str = "config") -> CarriedState:
    """The final state of a finished run on another mesh, relaxed there at the run's final eps0.

    Collective on ``comm``; costs a descent of tens of factorisations on the target mesh.

    Args:
        source_dir: the finished run's directory (summary.json and saved states).
        config: a LeafConfig of the same leaf (W, L, shape, outline, taper_tip), koiter or naghdi, on
            the flat reference, e.g. with a finer mesh.
        comm: MPI communicator (None: COMM_WORLD).
        target: the name of the target mesh in the result.

    Returns:
        The CarriedState; the caller checks ``converged`` and ``stable``.

    Raises:
        UserError: an unfinished run or an unreadable summary, no saved states, a model other
            than koiter or naghdi, an imperfect reference as geometry, or another leaf.
        ValueError: no rigid motion puts the carried state on the target's pins.
    """
    return _carry(source_dir, *finished_run(source_dir), config, comm, target)


def check_carriable(config, name: str = "target") -> None:
    """UserError unless a state of ``config``'s leaf can be carried to or from another mesh.

    Args:
        config: a LeafConfig.
        name: what the message calls it ("source", "target").

    Raises:
        UserError: not a koiter (koiter-hhj is one) or naghdi leaf, or an imperfect reference
            (seed_as = geometry), on which the alignment to the pins is not rigid.
    """
    if config.model not in ("koiter", "koiter-hhj", "naghdi"):
        raise UserError(f"carry: the {name} is a {config.model} leaf; only koiter and naghdi leaves are supported "
                        f"(their energy is invariant under the rigid motion that puts a carried state on the pins)")
    if config.seed != "none" and config.seed_as == "geometry":
        raise UserError(f"carry: the {name} has an imperfect reference (seed_as = geometry), on which the "
                        f"alignment to the pins is not rigid")


def _carry(source_dir, s_cfg, s_sum, config, comm, target) -> CarriedState:
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    check_carriable(s_cfg, "source")
    outline = ("W", "L", "shape", "outline", "taper_tip")
    if any(getattr(config, k) != getattr(s_cfg, k) for k in outline):
        raise UserError("carry: the target is another leaf (" + ", ".join(
            f"{k} {getattr(config, k)!r} against {getattr(s_cfg, k)!r}" for k in outline
            if getattr(config, k) != getattr(s_cfg, k)) + ")")
    src = _final_leaf(source_dir, s_cfg, s_sum, comm)
    return relax_onto(src.problem, config, float(s_sum["eps0_final"]), comm, target=target,
                      source_name=str(source_dir))


def relax_onto(source, config, eps0: float, comm=None, *, target: str = "config", source_name: str = "state",
               newton_first: bool = False) -> CarriedState:
    """A state of one mesh interpolated onto the mesh of ``config``, put back on its pins and
    relaxed there at ``eps0``. Collective.

    Args:
        source: the ShellProblem holding the state (a koiter or naghdi leaf of the same outline).
        config: the LeafConfig whose mesh receives it (check_carriable must pass).
        eps0: the shrinkage at which the state is relaxed (-).
        comm: MPI communicator (default COMM_WORLD).
        target: the name of the receiving mesh in the result.
        source_name: the name of the source in the result.
        newton_first: try Newton from the carried state before the energy descent (cheaper
            when the carried state is already near an equilibrium of the new mesh).

    Returns:
        CarriedState on the receiving mesh. The caller checks ``converged`` and ``stable``.
    """
    from mpi4py import MPI

    from leafshell.analysis import classify, measure_all
    from leafshell.leaf.options import continuation_options
    from leafshell.leaf.run import SurfaceSampler
    from leafshell.shell.transfer import transfer_state
    from leafshell.solve.branch_switch import descend_and_polish
    from leafshell.solve.continuation import Continuation
    from leafshell.solve.newton import NotConverged

    comm = comm or MPI.COMM_WORLD
    check_carriable(config, "target")
    dst = _leaf_at(config, eps0, comm)
    transfer_state(source, dst.problem)
    align_to_pins(dst.problem)
    prob = dst.problem
    negative, stable, mode, kx, wr, converged = -1, False, None, None, None, False
    # a carried state converges linearly in a soft leaf's bending modes: the polish gets RELAX_MAX_IT iterations
    relaxing = dataclasses.replace(config, newton_max_it=max(config.newton_max_it, RELAX_MAX_IT))
    with Continuation(prob, dst.eps0, options=continuation_options(relaxing, progress=False)) as cont:
        q0 = prob.q.x.array.copy()
        if newton_first:
            try:
                res, converged = cont.solver.solve(), True
            except NotConverged:
                prob.q.x.array[:] = q0
                prob.q.x.scatter_forward()
        if not converged:
            res, converged = descend_and_polish(prob, cont.solver, cont.hessian, math.inf)
        energy, elastic = prob.energy(), prob.elastic_energy()
        if converged:
            inertia = cont.hessian.inertia()
            negative = inertia.negative
            stable = bool(inertia.stable and math.isfinite(energy) and elastic >= 0.0)
    if converged:
        sample = SurfaceSampler(dst, config.sample_nx, config.sample_ny).sample()
        m = measure_all(sample)
        mode, kx, wr = classify(m, sample), float(m["kappa_x"]), float(m["w_max_over_W"])
        fold = float(m["fold_angle"])
    else:
        fold = None
    return CarriedState(source_name, target, eps0, bool(converged), stable, int(negative), float(energy),
                        float(elastic), mode, kx, wr, int(res.iterations), prob.num_dofs, fold)


def carry(source_dir, target_dir, comm=None) -> CarriedState:
    """The final state of one finished run on the mesh of another, relaxed there. Collective.

    :func:`carry_onto` with the target run's configuration.

    Args:
        source_dir: the run whose final state is carried.
        target_dir: the run whose mesh (configuration) receives it; both finished at the same
            final eps0.
        comm: MPI communicator (None: COMM_WORLD).

    Returns:
        The CarriedState (target: ``target_dir``); the caller checks ``converged`` and ``stable``.

    Raises:
        UserError: as :func:`carry_onto`, or runs that end at different eps0.
    """
    t_cfg, t_sum = finished_run(target_dir)
    s_cfg, s_sum = finished_run(source_dir)
    if not math.isclose(s_sum["eps0_final"], t_sum["eps0_final"], rel_tol=1e-12):
        raise UserError(f"carry: the runs end at different eps0 ({s_sum['eps0_final']} and {t_sum['eps0_final']})")
    return _carry(source_dir, s_cfg, s_sum, t_cfg, comm, str(target_dir))
