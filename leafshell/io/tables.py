"""CSV tables: rows of dicts as CSV text, written atomically."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from leafshell.io import atomic


def csv_text(rows: list, fields: list | None = None, *, blank_none: bool = False) -> str:
    """rows (dicts) as CSV text with a header.

    Args:
        rows: dicts; keys outside ``fields`` are left out.
        fields: the columns (default: the first row's keys).
        blank_none: write None as an empty cell (else as "None").
    """
    fields = list(fields if fields is not None else rows[0])
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if blank_none and r.get(k) is None else r.get(k, "")) for k in fields})
    return buf.getvalue()


def write_csv(rows: list, path, fields: list | None = None) -> Path:
    """Write rows as a CSV table with a header, replacing the file atomically (folders made).

    Serial: call it on one rank.

    Args:
        rows: dicts with the same keys; keys outside ``fields`` are left out.
        path: the CSV file (str or Path).
        fields: the columns (default: the first row's keys).

    Returns:
        The path, as a Path.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(path, csv_text(rows, fields))
    return path
