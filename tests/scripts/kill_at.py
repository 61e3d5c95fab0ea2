"""Run leafshell's command line and SIGKILL this process at a named point of the run, to test
that a restart loses nothing.

Usage: kill_at.py POINT -- COMMAND ARGS... (COMMAND run or sweep, as for ``leafshell``).
POINT is ``checkpoint:N``, right after the first checkpoint that holds record N (N = 0 is the
start state) is written, or ``row:N``, right after record N is written to the run folder
(its row in path.h5 and its state in states/), before that record's checkpoint. Every rank
kills itself at the point (SIGKILL: no clean-up); a point the run never reaches changes
nothing, and the exit code is leafshell's.
"""

import os
import signal
import sys

from leafshell.cli import main
from leafshell.solve import ContinuationObserver


class KillAt(ContinuationObserver):
    """SIGKILL this process at ``point`` (see the module docstring)."""

    def __init__(self, point: str):
        where, _, n = point.partition(":")
        if where not in ("checkpoint", "row") or not n.isdigit():
            raise SystemExit(f"kill_at.py: unknown point {point!r} (checkpoint:N or row:N)")
        self.where, self.n = where, int(n)

    def on_state(self, problem, record):
        if self.where == "row" and record.step == self.n:  # the run's output of it is written
            os.kill(os.getpid(), signal.SIGKILL)

    def on_checkpoint(self, index, then):
        if self.where == "checkpoint" and index == self.n:
            os.kill(os.getpid(), signal.SIGKILL)


if __name__ == "__main__":
    if len(sys.argv) < 4 or sys.argv[2] != "--":
        raise SystemExit(__doc__)
    sys.exit(main(sys.argv[3:], observers=[KillAt(sys.argv[1])]))
