"""Wall time spent in sparse factorisations (MUMPS LU and LDL^T), read from PETSc's event log.

Use it to see how much of a solve the factorisations are: FactorClock() starts PETSc's
logging (if it is not on yet) and remembers the event times; seconds() is the time since
then in the symbolic and numeric factorisation events of PETSc (LU and Cholesky, whichever
solver package does them). Times are per rank; seconds() returns the largest over ``comm``
(collective). Events logged before the clock was made are not counted.

Starting PETSc's logging is collective on PETSc's world communicator (it duplicates it): a
task farm whose groups make clocks at different times must call start_logging() on every
rank first (leafshell.leaf.sweep does), or a group that makes one while another waits deadlocks.
"""

from __future__ import annotations

from petsc4py import PETSc

FACTOR_EVENTS = ("MatLUFactorSym", "MatLUFactorNum", "MatCholFctrSym", "MatCholFctrNum")
_started = False


def start_logging() -> None:
    """Turn PETSc's event log on (once; collective on PETSc's world communicator the first time)."""
    global _started
    if not _started:
        PETSc.Log.begin()
        _started = True


def _event_perf(key: str) -> dict:
    """{factorisation event: its PETSc performance entry ``key`` ("time", "count")} on this rank."""
    return {name: PETSc.Log.Event(name).getPerfInfo()[key] for name in FACTOR_EVENTS}


class FactorClock:
    """Seconds in factorisations since construction (see the module docstring).

    Args:
        comm: the communicator whose ranks' times are compared (collective construction:
            it starts PETSc's logging the first time).
    """

    def __init__(self, comm):
        start_logging()
        self.comm = comm
        self._start = _event_perf("time")
        self._start_counts = _event_perf("count")

    def _elapsed(self) -> dict:
        """{event: seconds since construction} on this rank."""
        now = _event_perf("time")
        return {k: now[k] - self._start[k] for k in FACTOR_EVENTS}

    def seconds(self) -> float:
        """Factorisation wall time since construction (collective).

        Returns:
            The seconds, the maximum over ranks.
        """
        from mpi4py import MPI

        return float(self.comm.allreduce(sum(self._elapsed().values()), op=MPI.MAX))

    def by_event(self) -> dict:
        """Factorisation wall time since construction by PETSc event (collective).

        Returns:
            {PETSc event name: seconds}, each the maximum over ranks.
        """
        from mpi4py import MPI

        return {k: float(self.comm.allreduce(v, op=MPI.MAX)) for k, v in self._elapsed().items()}

    def counts(self) -> dict:
        """How many times each factorisation event ran since construction (this rank).

        Returns:
            {PETSc event name: count}.
        """
        now = _event_perf("count")
        return {k: int(now[k] - self._start_counts[k]) for k in FACTOR_EVENTS}
