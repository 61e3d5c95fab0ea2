"""A sweep's table: one row per grid point from its run folder, sweep.csv."""

from __future__ import annotations

import json
from pathlib import Path

from leafshell.io import atomic
from leafshell.io.tables import csv_text

COLUMNS = ("eps0_c", "eps0_final", "energy", "kappa_x", "w_max_over_W", "fold_angle", "curl_angle", "mode", "stable",
           "B_v_over_B_l", "dofs", "steps", "failed_switch_attempts", "seconds", "energy_error", "kappa_x_error",
           "self_intersecting_from")


def row(point, run_dir: Path, status) -> dict:
    """One row of a sweep's table.

    Args:
        point: the grid point's {key: value}.
        run_dir: its run folder.
        status: 'ok', 'skipped', 'done' or 'failed'.

    Returns:
        The point's keys, run, status and the summary's COLUMNS (the error estimate's relative
        errors only where it relaxed to the same state); a point without a summary is 'failed',
        with its error.json's message.
    """
    out = dict(point, run=run_dir.name, status=status)
    summary = run_dir / "summary.json"
    if status != "failed" and summary.exists():
        s = json.loads(summary.read_text())
        est = s.get("error_estimate") or {}
        s.update({f"{k}_error": est.get(k) if est.get("same_state") else None for k in ("energy", "kappa_x")})
        out.update({k: s.get(k) for k in COLUMNS})
    else:
        out["status"] = "failed"
        err = run_dir / "error.json"
        out["error"] = json.loads(err.read_text())["error"] if err.exists() else "no summary"
    return out


def finished_rows(out) -> list[dict]:
    """Rows like sweep.csv's of every finished run folder under ``out``. Serial.

    For drawing the results of several sweeps in one table or picture.

    Args:
        out: a sweep's folder; each sub-folder holding a summary.json counts.

    Returns:
        One row per such folder (sorted by name): its configuration's keys, the summary's
        COLUMNS, run (the folder's name) and status 'done'.
    """
    return [row(json.loads(summary.read_text()).get("config", {}), summary.parent, "done")
            for summary in sorted(Path(out).glob("*/summary.json"))]


def write_table(rows, keys, path: Path):
    """Write sweep.csv: grid keys, run folder, status, the summary columns, error. Serial.

    Args:
        rows: the table's rows (dicts; missing or None values are left blank).
        keys: the grid keys, the first columns.
        path: the CSV file, replaced atomically (its folder is created).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = [*keys, "run", "status", *COLUMNS, "error"]
    atomic.write_text(path, csv_text(rows, fields, blank_none=True))
