"""What a continuation tells as it goes: one observer interface for progress, counters,
measurements and tests.

A :class:`ContinuationObserver` gets every event of a Continuation's run; each hook is a
no-op by default, so an observer overrides only what it needs. The driver calls its
observers in order: its work counter first, then the caller's (``Continuation(observers=...)``,
``run_leaf(observers=...)``), then its progress printer. Events, for a run:

- ``on_run(problem, start, stop, name)`` once, before the first state (also when resuming);
- ``on_state(problem, record)`` for every reported state, before it is checkpointed (a dict
  returned goes into record.extra);
- ``on_checkpoint(index, then)`` right after a checkpoint is written that holds the records
  up to ``index`` (-1: none yet) and ``then``, the move the driver makes next (a Decision, or
  None for a regular step);
- ``on_decision(decision)`` before the driver makes a move that is not a regular step
  (already checkpointed, see leafshell.solve.path.Decision);
- ``on_message(text)`` for a progress note (a failed step, a located critical point, ...);
- ``on_end(path)`` when the run ends, also by an exception.
"""

from __future__ import annotations


class ContinuationObserver:
    """Hooks of a continuation's run (see the module docstring); every one does nothing."""

    def on_run(self, problem, start: float, stop: float, name: str) -> None:
        """The run starts (or resumes).

        Args:
            problem: the problem followed.
            start: the parameter at the path's start (parameter units).
            stop: the parameter the run goes to.
            name: the parameter's name.
        """

    def on_state(self, problem, record) -> dict | None:
        """A state is reported; the problem holds it.

        Args:
            problem: the problem followed, at the reported state.
            record: its StepRecord (record.step is its index in the path).

        Returns:
            A dict to merge into record.extra (measurements), or None.
        """
        return None

    def on_checkpoint(self, index: int, then) -> None:
        """A checkpoint was written.

        Args:
            index: the last record it holds (-1: none yet).
            then: the Decision it holds (None: the next move is a regular step).
        """

    def on_decision(self, decision) -> None:
        """The driver makes a move that is not a regular step next.

        Args:
            decision: the Decision (already checkpointed).
        """

    def on_message(self, text: str) -> None:
        """A progress note.

        Args:
            text: the note (one line, indented).
        """

    def on_end(self, path) -> None:
        """The run ends (normally or by an exception).

        Args:
            path: the Path so far.
        """


class WorkCounter(ContinuationObserver):
    """Puts into each record's extra["work"] the work spent since the previous state:
    ``counts()`` (e.g. Continuation.counts) differenced, its "accepted_states" left out."""

    def __init__(self, counts):
        self.counts = counts
        self.mark = None  # counts() at the previous state

    def on_state(self, problem, record) -> dict:
        """The work spent since the previous state.

        Args:
            problem: the problem (unused).
            record: the reported StepRecord (unused).

        Returns:
            {"work": {counter: increase since the previous state}}.
        """
        work = {k: v for k, v in self.counts().items() if k != "accepted_states"}
        mark = self.mark or {k: 0 for k in work}
        self.mark = work
        return {"work": {k: work[k] - mark.get(k, 0) for k in work}}


class StateCallback(ContinuationObserver):
    """An observer whose on_state is ``function(problem, record)``."""

    def __init__(self, function):
        self.function = function

    def on_state(self, problem, record):
        """Call the function.

        Args:
            problem: the problem, at the reported state.
            record: its StepRecord.

        Returns:
            What ``function(problem, record)`` returns (a dict for record.extra, or None).
        """
        return self.function(problem, record)
