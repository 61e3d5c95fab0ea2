"""What this process has used of the machine."""

from __future__ import annotations

import resource


def peak_memory_mb() -> float:
    """This process's peak resident memory so far.

    Returns:
        Megabytes (Linux's ru_maxrss is in kB). Local to the calling rank: the caller reduces
        over ranks (the maximum per rank, or the sum for the whole run).
    """
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
