"""Runs started together, each timed to its own end (shared by the side-by-side benchmarks)."""

from __future__ import annotations

import subprocess
import time

POLL_SECONDS = 0.2


def run_together(commands: list[list[str]]) -> list[tuple[int, float]]:
    """Start every command at once (stdout discarded) and wait for all.

    Args:
        commands: the argument lists.

    Returns:
        (exit code, wall seconds from the common start to that process's own end) per command,
        in the order given, whichever ends first.
    """
    t0 = time.perf_counter()
    procs = [subprocess.Popen(c, stdout=subprocess.DEVNULL) for c in commands]
    ends: list[float | None] = [None] * len(procs)
    while any(e is None for e in ends):
        for i, p in enumerate(procs):
            if ends[i] is None and p.poll() is not None:
                ends[i] = time.perf_counter() - t0
        time.sleep(POLL_SECONDS)
    return [(p.returncode, e) for p, e in zip(procs, ends)]
