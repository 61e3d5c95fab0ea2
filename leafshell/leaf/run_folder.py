"""A run folder as a transaction: every check before anything is written, on every rank.

:func:`plan` (collective) checks the mesh-size estimate and the leaf's geometry on every
rank, then the output folder on rank 0, and either returns the same :class:`Plan` on every
rank or raises the same UserError on every rank (nothing written). The rules:

- a fresh run goes into a folder that does not exist, or holds no run (no config.toml,
  path.h5, summary.json or checkpoint); ``overwrite`` replaces a run that is there;
- ``restart`` resumes from the folder's checkpoint (the previous one if the newest cannot be
  read), only with the configuration it was written with (eps0_max may be raised, max_dofs
  may change); path.h5 must hold at least the checkpoint's rows (it is cut back to them);
- ``restart`` on a finished run (summary.json, same configuration) has nothing to do.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import h5py

from leafshell.errors import UserError, agree, on_rank0
from leafshell.io import run_files, states
from leafshell.leaf import config as leaf_config
from leafshell.leaf.mesh_estimate import check_size
from leafshell.solve import checkpoint


@dataclass
class Plan:
    """What a run does to its folder. replace: remove the run there first (--overwrite);
    restart: resume from the checkpoint with ``rows`` records at ``parameters`` (eps0 of
    each); finished: the summary of a run with nothing left to do; estimate: the estimated
    number of unknowns; notes: lines to tell the user."""

    out: Path
    replace: bool = False
    restart: bool = False
    rows: int = 0
    parameters: list = field(default_factory=list)
    finished: dict | None = None
    estimate: int = 0
    notes: list = field(default_factory=list)


def _writable_folder(out: Path):
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a folder")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        raise UserError(f"--out {out}: cannot write in {existing}")


def _saved_config(out: Path):
    path = out / run_files.CONFIG_FILE
    if not path.exists():
        raise UserError(f"{out}: no {run_files.CONFIG_FILE} beside the checkpoint, so its configuration is unknown; "
                        f"start a new run (--overwrite)")
    try:
        return leaf_config.from_dict(leaf_config.read_toml(path))
    except ValueError as exc:
        raise UserError(f"{path}: {exc}") from None


def _path_rows(out: Path) -> int:
    path = out / run_files.PATH_FILE
    if not path.exists():
        return 0
    try:
        with h5py.File(path, "r") as f:
            return int(f.attrs.get("n_rows", 0))
    except OSError as exc:
        raise UserError(f"{path} cannot be read ({exc}); start a new run (--overwrite)") from None


def check_folder(out, config, *, restart: bool, overwrite: bool, ranks: int) -> Plan:
    """The checks of the output folder (rank 0's job, no communication); see the module docstring."""
    out = Path(out)
    _writable_folder(out)
    held = [n for n in run_files.RUN_MARKERS if (out / n).exists()]
    if not restart:
        if held and not overwrite:
            raise UserError(f"{out} holds a run ({', '.join(held)}): --restart resumes it, --overwrite replaces it")
        return Plan(out, replace=bool(held))
    name, meta, note = checkpoint.select(out)
    if meta["ranks"] != ranks:
        raise UserError(f"{out / name} was written by {meta['ranks']} rank(s); resume it with as many "
                        f"(this run has {ranks})")
    saved = _saved_config(out)
    if config.eps0_max < saved.eps0_max:
        raise UserError(f"{out}: eps0_max = {config.eps0_max} is below the run's {saved.eps0_max}; --restart can "
                        f"only raise eps0_max")
    diffs = leaf_config.differences(saved, config, resumable=True)
    if diffs:
        raise UserError(f"{out} was run with another configuration ({'; '.join(diffs)}); only eps0_max may be "
                        f"raised on --restart")
    records = meta["path"]["records"]
    rows = _path_rows(out)
    if rows < len(records):
        raise UserError(f"{out / run_files.PATH_FILE} has {rows} of the checkpoint's {len(records)} rows; "
                        f"cannot resume (start a new run with --overwrite)")
    plan = Plan(out, restart=True, rows=len(records), parameters=[r["parameter"] for r in records],
                notes=[note] if note else [])
    if states.rows_present(out) < len(records):
        plan.notes.append(f"{out / states.STATES_DIR} lacks states of this run: {run_files.VTX_FILE} keeps only "
                          f"the states from here on")
    summary = out / run_files.SUMMARY_FILE
    if summary.exists() and config.eps0_max == saved.eps0_max and "then" not in meta:
        try:
            plan.finished = json.loads(summary.read_text())
        except ValueError:
            plan.finished = None  # a damaged summary: resume, which writes it again
    return plan


def plan(config, out, *, restart=False, overwrite=False, comm) -> Plan:
    """Check everything a run needs before it writes anything (collective): the mesh-size
    estimate and geometry on every rank, the folder on rank 0. Returns the Plan on every
    rank or raises the same UserError on every rank."""
    if restart and overwrite:
        raise UserError("--restart and --overwrite exclude each other")
    estimate = agree(comm, check_size, config)
    p = on_rank0(comm, lambda: check_folder(out, config, restart=restart, overwrite=overwrite, ranks=comm.size))
    p.estimate = estimate
    return p
