"""The kinds of failure a command reports, their exit codes, and agreeing on them across ranks.

Exit codes of ``leafshell run`` (and ``sweep``): 0 the end state is stable, 1 it is unstable,
2 bad input or usage (:class:`UserError`: one line naming the key, file or folder; nothing
written), 3 a computation (or the disk) that failed (:class:`ComputationFailed` and the solvers' own
errors, with the reason).
"""

from __future__ import annotations

EXIT_STABLE, EXIT_UNSTABLE, EXIT_USAGE, EXIT_FAILED = 0, 1, 2, 3

EXIT_CODES_HELP = """exit codes:
  0  the end state is stable
  1  the end state is unstable
  2  bad input or usage (one line naming the key, file or folder: a bad value, a damaged file,
     a folder another run holds or that cannot be written; nothing is written)
  3  a computation failed, or the disk (the reason on one line; the path so far and the
     checkpoint are kept)"""


class UserError(ValueError):
    """Bad input or usage: the message is one line that names what is wrong (exit code 2)."""


class ComputationFailed(RuntimeError):
    """A computation that could not be completed, e.g. a final state that fails its check (exit code 3)."""


def _outcome(check, args):
    """("ok", value), ("error", message) for a ValueError, ("crash", text) for another exception."""
    try:
        return "ok", check(*args)
    except ValueError as exc:  # UserError included
        return "error", str(exc)
    except Exception as exc:  # noqa: BLE001 (reported on every rank below)
        return "crash", f"{type(exc).__name__}: {exc}"


def _raise(kind, text):
    if kind == "error":
        raise UserError(text)
    if kind == "crash":
        raise RuntimeError(text)


def agree(comm, check, *args):
    """Run ``check(*args)`` on every rank of ``comm`` and agree on its outcome (collective).

    ``check`` must not communicate. If it raises ValueError (UserError included) on any
    rank, every rank raises UserError with the message of the lowest such rank; any other
    exception becomes a RuntimeError on every rank. So no rank is left waiting in a later
    collective call. Returns the value of ``check`` on this rank."""
    kind, value = _outcome(check, args)
    outcomes = [(kind, value)] if comm is None or comm.size == 1 else \
        comm.allgather((kind, value if kind != "ok" else None))
    for k, text in outcomes:
        _raise(k, text)
    return value


def on_rank0(comm, check, *args):
    """Run ``check(*args)`` on rank 0 only (e.g. a look at the file system) and broadcast its
    value, or its failure (as in :func:`agree`) to every rank (collective; ``check`` must not
    communicate)."""
    if comm is None or comm.size == 1:
        kind, value = _outcome(check, args)
    else:
        kind, value = comm.bcast(_outcome(check, args) if comm.rank == 0 else None, root=0)
    _raise(kind, value)
    return value
