"""Parameter sweeps of the leaf scenario: a grid of runs as an MPI task farm, one table, one picture.

SWEEP.toml::

    [sweep]
    out = "results/sweep"      # one sub-folder per run, plus sweep.csv and phase_diagram.png
    ranks_per_run = 1          # the world communicator is split into groups of this size
    [base]                     # LeafConfig keys shared by every run
    eps0_max = 0.05
    [grid]                     # LeafConfig keys and their values: every combination is run
    E_v = [300.0, 1000.0, 3000.0]
    h = [0.05, 0.075]

Run i of the grid goes to group i mod (number of groups). A run whose folder holds a
summary.json written for exactly its configuration (the summary stores it) is finished and
skipped; one whose folder holds a checkpoint of its configuration is resumed from it (on as
many ranks as wrote it: on another number the point fails naming it, and keeps it); any
other folder content (e.g. a run of a changed [base]) is replaced. So an interrupted sweep
resumes where it stopped; sweep.csv is rewritten as each point ends (status done, failed or
pending), so a long sweep's table grows as it goes. Distinct points get distinct folders (a
collision is refused when the sweep is loaded). A run that fails writes error.json (and is retried next time).
``out`` is checked when the sweep is loaded (as ``--out`` is, leafshell.leaf.run_folder.check_out), and a
sweep holds its lock for as long as it runs (each point's run holds its own folder's), so a
second sweep into the same ``out`` is refused at once. The caller must check the returned rows' ``status``.
"""

from __future__ import annotations

import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from leafshell.errors import UserError
from leafshell.io import atomic
from leafshell.leaf import config as leaf_config
from leafshell.leaf.sweep_table import COLUMNS, finished_rows, write_table  # noqa: F401 (COLUMNS, finished_rows: API)
from leafshell.leaf.sweep_table import row as _row



@dataclass
class Sweep:
    """A checked grid of leaf runs (every run's configuration is checked when it is made).

    Args:
        base: LeafConfig keys shared by every run.
        grid: {key: [values]} (order kept): every combination is run, unless ``points``.
        out: the sweep's folder (one sub-folder per run, sweep.csv, phase_diagram.png).
        ranks_per_run: the size of the groups the world communicator is split into.
        runs: leave empty: filled with (point, LeafConfig, run folder) per run.
        points: an explicit list of {key: value} runs instead of every combination of the
            grid (for grids that are not products, e.g. E_v chosen per thickness); grid then
            only names the keys (see :meth:`from_points`).

    Raises:
        ValueError: an empty grid or grid list, a bad ranks_per_run, a run's bad configuration
            (naming the key), or two points that share a folder.
    """

    base: dict
    grid: dict
    out: Path
    ranks_per_run: int = 1
    runs: list = field(default_factory=list)
    points: list | None = None

    @classmethod
    def from_points(cls, base: dict, points: list, out, ranks_per_run: int = 1) -> "Sweep":
        """A sweep over the given runs instead of a product grid.

        Args:
            base: LeafConfig keys shared by every run.
            points: the runs, each a dict of the same LeafConfig keys in the same order.
            out: the sweep's folder.
            ranks_per_run: the size of each group of ranks.

        Returns:
            The checked Sweep (its grid lists each key's sorted distinct values).

        Raises:
            ValueError: no points, points with different keys, or as :class:`Sweep`.
        """
        if not points:
            raise ValueError("sweep: no points")
        keys = list(points[0])
        if any(list(p) != keys for p in points):
            raise ValueError("sweep: every point needs the same keys in the same order")
        grid = {k: sorted({p[k] for p in points}) for k in keys}
        return cls(base, grid, Path(out), ranks_per_run, points=list(points))

    def __post_init__(self):
        if not self.grid:
            raise ValueError("sweep: [grid] needs at least one key with a list of values")
        for k, vals in self.grid.items():
            if not isinstance(vals, list) or not vals:
                raise ValueError(f"sweep: grid key {k!r} needs a non-empty list of values")
        if not (isinstance(self.ranks_per_run, int) and not isinstance(self.ranks_per_run, bool)
                and self.ranks_per_run >= 1):
            raise ValueError(f"sweep: ranks_per_run must be a positive integer, got {self.ranks_per_run!r}")
        keys = list(self.grid)
        points = self.points if self.points is not None else \
            [dict(zip(keys, combo)) for combo in itertools.product(*(self.grid[k] for k in keys))]
        names = {}
        for point in points:
            cfg = leaf_config.from_dict({**self.base, **point})  # every run is checked before any starts
            name = run_name(point)
            if name in names:
                raise ValueError(f"sweep: points {names[name]} and {point} share the folder {name!r}")
            names[name] = point
            self.runs.append((point, cfg, self.out / name))


def _text(v) -> str:
    """A value in a folder name: short ('1000', '0.075') where that reads back exactly, else repr."""
    if isinstance(v, float):
        short = f"{v:g}"
        return short if float(short) == v else repr(v)
    return str(v)


def run_name(point: dict) -> str:
    """Folder name of a grid point.

    Args:
        point: {key: value} of the run.

    Returns:
        e.g. 'E_v=1000_h=0.075'; a float is written short only where that reads back
        exactly (distinct values, distinct names).
    """
    return "_".join(f"{k}={_text(v)}" for k, v in point.items())


def load(path) -> Sweep:
    """A checked Sweep from SWEEP.toml (the format in the module docstring).

    Args:
        path: the SWEEP.toml file.

    Returns:
        The Sweep (out relative to the current folder unless absolute; default results/sweep).

    Raises:
        ValueError: a file it cannot read, invalid TOML, unknown tables or keys, or bad content.
    """
    try:
        with open(path, "rb") as f:
            d = tomllib.load(f)
    except OSError as exc:
        raise ValueError(f"sweep: {path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"sweep: {path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise ValueError(f"sweep: {path}: not UTF-8 text (byte {exc.start}), so not TOML") from None
    unknown = sorted(set(d) - {"sweep", "base", "grid"})
    if unknown:
        raise ValueError(f"sweep: unknown table(s) {unknown}; use [sweep], [base], [grid]")
    s = d.get("sweep", {})
    bad = sorted(set(s) - {"out", "ranks_per_run"})
    if bad:
        raise ValueError(f"sweep: unknown [sweep] key(s) {bad}; known: out, ranks_per_run")
    out = s.get("out", "results/sweep")
    if not isinstance(out, str):
        raise ValueError(f"sweep: [sweep] out must be a folder name, got {out!r}")
    from leafshell.leaf.run_folder import check_out

    check_out(out, what="sweep: [sweep] out")  # before any work, as --out
    for table in ("base", "grid"):
        if not isinstance(d.get(table, {}), dict):
            raise ValueError(f"sweep: {table} must be a table [{table}]")
    return Sweep(d.get("base", {}), d.get("grid", {}), Path(out), s.get("ranks_per_run", 1))


def finished(run_dir: Path, cfg) -> bool:
    """Whether a run folder holds a finished run of a configuration.

    Args:
        run_dir: the run folder.
        cfg: the LeafConfig.

    Returns:
        True if run_dir holds a readable summary.json written for a configuration that gives
        the same run as ``cfg`` (:func:`leafshell.leaf.config.same_result`).
    """
    try:
        saved = json.loads((run_dir / "summary.json").read_text())["config"]
        return leaf_config.same_result(leaf_config.from_dict(saved), cfg)
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _mode(run_dir: Path, cfg, ranks: int) -> str:
    """'skip' (finished), 'restart' (a checkpoint of this configuration) or 'overwrite'.

    UserError for a readable checkpoint of this configuration written by another number of
    ranks than ``ranks``: it resumes only on as many, and a fresh run would throw it away."""
    from leafshell.solve import checkpoint

    if finished(run_dir, cfg):
        return "skip"
    try:
        saved = leaf_config.from_dict(leaf_config.read_toml(run_dir / "config.toml"))
    except ValueError:
        return "overwrite"
    same = not leaf_config.differences(saved, cfg, resumable=True) and cfg.eps0_max >= saved.eps0_max
    if not (same and checkpoint.exists(run_dir)):
        return "overwrite"
    try:
        _, meta, _ = checkpoint.select(run_dir)
    except UserError:  # none readable: run_point's fresh run replaces it
        return "restart"
    if meta.get("ranks") != ranks:
        raise UserError(f"{run_dir}: its checkpoint was written by {meta.get('ranks')} rank(s) and resumes only on as "
                        f"many; this sweep gives the run {ranks} (set ranks_per_run = {meta.get('ranks')}, or remove "
                        f"the folder to start the run afresh)")
    return "restart"


def run_point(cfg, run_dir: Path, *, comm=None, progress=False, observers=()) -> tuple[str, dict]:
    """Make ``run_dir`` hold a finished run of ``cfg``. Collective on ``comm``.

    A finished run is read; a checkpoint of the same configuration is resumed (a failed
    resume, e.g. from a damaged checkpoint, runs afresh, with a note); anything else in the
    folder is replaced by a fresh run.

    Args:
        cfg: the LeafConfig (checked).
        run_dir: the run folder.
        comm: the run's communicator (None: COMM_WORLD).
        progress: print the run's progress.
        observers: ContinuationObservers of the run (see run_leaf).

    Returns:
        ('skipped', summary) if the run was finished before, else ('ok', summary).

    Raises:
        UserError: a checkpoint of ``cfg`` written by another number of ranks than ``comm``'s
            (kept: it resumes on as many), and what :func:`leafshell.leaf.run_leaf` raises.
        ComputationFailed: what :func:`leafshell.leaf.run_leaf` raises.
    """
    from mpi4py import MPI

    from leafshell.leaf.run import run_leaf
    from leafshell.leaf.run_folder import FolderInUse

    comm = comm or MPI.COMM_WORLD
    mode = _mode(run_dir, cfg, comm.size)
    if mode == "skip":
        return "skipped", json.loads((run_dir / "summary.json").read_text())
    try:
        summary = run_leaf(cfg, run_dir, comm=comm, progress=progress, restart=mode == "restart",
                           overwrite=mode == "overwrite", observers=observers)
    except FolderInUse:
        raise
    except UserError as exc:
        if mode != "restart":
            raise
        if comm.rank == 0:
            print(f"note: {run_dir}: cannot resume ({exc}); running it afresh", flush=True)
        summary = run_leaf(cfg, run_dir, comm=comm, progress=progress, overwrite=True,  # e.g. a damaged checkpoint
                           observers=observers)
    return "ok", summary


def run_sweep(sweep: Sweep, *, comm=None, progress=True, observers=()) -> list[dict]:
    """Run every grid point not finished yet, gather the table (sweep.csv) and the picture.

    Collective on ``comm``, which must span PETSc's world: it is split into groups of
    ``sweep.ranks_per_run`` ranks, run i going to group i mod (number of groups). A failing
    run writes its error.json and does not stop the others.

    Args:
        sweep: the Sweep.
        comm: the world communicator (None: COMM_WORLD).
        progress: print the sweep's first and last lines (rank 0); rank 0 of each group prints
            one line per run it ends either way.
        observers: ContinuationObservers given to every run (see run_leaf).

    Returns:
        One row per grid point on every rank, with 'status' ('ok', 'skipped', 'failed') and
        the summary's columns; the caller checks each row's status.

    Raises:
        ValueError: the communicator's size is not a multiple of ranks_per_run.
    """
    from mpi4py import MPI

    from leafshell.leaf.run_folder import lock

    world = comm or MPI.COMM_WORLD
    if world.size % sweep.ranks_per_run:
        raise ValueError(f"sweep: {world.size} ranks cannot be split into groups of {sweep.ranks_per_run}")
    with lock(sweep.out, world, what="sweep"):  # one sweep per folder
        return _run_sweep(sweep, world, progress, observers)


def _run_sweep(sweep: Sweep, world, progress, observers) -> list[dict]:
    from leafshell.leaf.run_folder import FolderInUse
    from leafshell.solve.factor_clock import start_logging

    size = sweep.ranks_per_run
    n_groups = world.size // size
    group = world.rank // size
    start_logging()  # collective on PETSc's world (comm must span it): a group's first run must not start it alone
    sub = world.Split(color=group, key=world.rank)
    say = print if progress and world.rank == 0 else (lambda *a, **k: None)
    say(f"sweep: {len(sweep.runs)} runs on {n_groups} group(s) of {size} rank(s); results in {sweep.out}")
    status = {}
    for i, (_, cfg, run_dir) in enumerate(sweep.runs):
        if i % n_groups != group:
            continue
        try:
            status[i], _ = run_point(cfg, run_dir, comm=sub, observers=observers)
            if sub.rank == 0:
                (run_dir / "error.json").unlink(missing_ok=True)
        except Exception as exc:  # one bad point must not end the others
            status[i] = "failed"
            if sub.rank == 0 and not isinstance(exc, FolderInUse):  # another process's folder: leave it alone
                run_dir.mkdir(parents=True, exist_ok=True)
                atomic.write_text(run_dir / "error.json", json.dumps({"error": f"{type(exc).__name__}: {exc}"}) + "\n")
        if sub.rank == 0:
            print(f"sweep: [{i + 1}/{len(sweep.runs)}] {run_dir.name}: {status[i]}", flush=True)
            write_table(_table_so_far(sweep), list(sweep.grid), sweep.out / "sweep.csv")
    sub.Free()
    merged = {}
    for part in world.allgather(status if world.rank % size == 0 else {}):
        merged.update(part)
    rows = [_row(point, run_dir, merged.get(i, "skipped")) for i, (point, _, run_dir) in enumerate(sweep.runs)]
    if world.rank == 0:
        write_table(rows, list(sweep.grid), sweep.out / "sweep.csv")
        from leafshell.plot.phase_diagram import plot_phase_diagram

        picture = plot_phase_diagram(rows, list(sweep.grid), sweep.out / "phase_diagram.png")
        say(f"sweep: wrote {sweep.out / 'sweep.csv'}" + (f", {picture}" if picture else ""))
    world.barrier()
    return rows


def _table_so_far(sweep: Sweep) -> list[dict]:
    """Rows of every grid point from what its folder holds now: 'done' (a summary of its
    configuration), 'failed' (error.json) or 'pending'. Lets sweep.csv grow as points
    finish; the table written at the end replaces it."""
    rows = []
    for point, cfg, run_dir in sweep.runs:
        status = "done" if finished(run_dir, cfg) else "failed" if (run_dir / "error.json").exists() else "pending"
        rows.append(_row(point, run_dir, status) if status != "pending" else dict(point, run=run_dir.name, status=status))
    return rows


def run_leaves(cases: dict, out: Path, *, comm=None, progress=True) -> dict:
    """Run each named LeafConfig into out/NAME one after the other on the whole communicator.

    Finished runs are skipped and interrupted ones resumed (:func:`run_point`). Collective.

    Args:
        cases: {name: LeafConfig}.
        out: the folder of the run folders.
        comm: the communicator of every run (None: COMM_WORLD).
        progress: print the runs' progress (rank 0).

    Returns:
        {name: summary}. Every reported state is converged (run_leaf raises otherwise); the
        caller checks summary['stable'] before reading a mode off it.

    Raises:
        UserError, ComputationFailed: what :func:`leafshell.leaf.run_leaf` raises (the first
            failing run ends the loop).
    """
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    say = print if comm.rank == 0 and progress else (lambda *a, **k: None)
    summaries = {}
    for i, (name, cfg) in enumerate(cases.items(), start=1):
        run_dir = Path(out) / name
        say(f"[{i}/{len(cases)}] {name}")
        status, summaries[name] = run_point(cfg, run_dir, comm=comm, progress=progress)
        if status == "skipped":
            say(f"      finished before, read from {run_dir}")
    return summaries
