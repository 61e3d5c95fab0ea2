"""One line per continuation step on rank 0, and a progress bar on a terminal."""

from __future__ import annotations

import sys

from leafshell.solve.observer import ContinuationObserver


class Progress(ContinuationObserver):
    """Prints a line per reported state and the progress notes on rank 0 of ``comm`` (when
    ``enabled``); the bar (stderr, terminals only) shows parameter / stop."""

    def __init__(self, comm, *, stream=None, enabled=True):
        self.rank0 = comm.rank == 0 and enabled
        self.start = self.stop = 0.0
        self.name = "parameter"
        self.stream = stream or sys.stdout
        self.bar = self.rank0 and sys.stderr.isatty()
        self.header_done = False

    def on_run(self, problem, start, stop, name):
        """Keep the run's range (for the bar) and the parameter's name (for the header)."""
        self.start, self.stop, self.name = start, stop, name

    def on_state(self, problem, record):
        """Print the state's line (see line)."""
        self.line(record)

    def on_message(self, text):
        """Print the note (see message)."""
        self.message(text)

    def on_end(self, path):
        """Clear the bar (see close)."""
        self.close()

    def line(self, rec):
        """Print one line for a state on rank 0 (the column header before the first), then redraw the bar.

        Args:
            rec: the state's StepRecord (step, kind, parameter, newton_its, negative, energy,
                max_deflection, note).
        """
        if not self.rank0:
            return
        if not self.header_done:
            self._clear()
            print(f"{'step':>5} {'kind':<7} {self.name:>12} {'newton':>6} {'neg':>4} {'energy':>14} {'max |u_z|':>11}  note",
                  file=self.stream, flush=True)
            self.header_done = True
        self._clear()
        print(f"{rec.step:>5} {rec.kind:<7} {rec.parameter:>12.6g} {rec.newton_its:>6} {rec.negative:>4} "
              f"{rec.energy:>14.7g} {rec.max_deflection:>11.4g}  {rec.note}", file=self.stream, flush=True)
        self._draw(rec.parameter)

    def message(self, text):
        """Print a note on its own line on rank 0.

        Args:
            text: the note.
        """
        if self.rank0:
            self._clear()
            print(text, file=self.stream, flush=True)

    def _draw(self, value):
        if not self.bar:
            return
        frac = 0.0 if self.stop == self.start else min(1.0, max(0.0, (value - self.start) / (self.stop - self.start)))
        n = int(30 * frac)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}% {self.name}={value:.4g}")
        sys.stderr.flush()

    def _clear(self):
        if self.bar:
            sys.stderr.write("\r" + " " * 70 + "\r")
            sys.stderr.flush()

    def close(self):
        """Clear the bar from the terminal (nothing without one)."""
        self._clear()
