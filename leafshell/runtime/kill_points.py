"""Test-only: SIGKILL this process at a named point of a run, to test that restarts lose nothing.

The environment variable LEAFSHELL_KILL_AT names the point; it is read here and nowhere
else, and only the tests set it. Points: ``checkpoint:N`` right after the first checkpoint
that holds record N (N = 0 is the start state) is written; ``row:N`` right after row N is
written to path.h5, before that record's checkpoint. Unset, :func:`reached` does nothing.
"""

from __future__ import annotations

import os
import signal

VARIABLE = "LEAFSHELL_KILL_AT"


def reached(point: str) -> None:
    """Called at ``point``; kills the process (SIGKILL, no clean-up) if LEAFSHELL_KILL_AT names it."""
    if os.environ.get(VARIABLE) == point:
        os.kill(os.getpid(), signal.SIGKILL)
