"""What a continuation reports: its states (StepRecord), the path (Path), the moves it
checkpoints before making them (Decision), and its errors."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np


class ContinuationError(RuntimeError):
    """The path could not go on (minimum step or max_steps reached).

    Args:
        message: what happened, where.
        path: the Path so far (as ``.path``): its records are converged states.
    """

    def __init__(self, message, path):
        super().__init__(message)
        self.path = path


class DiscretisationError(ContinuationError):
    """A state the discretisation cannot be trusted at: negative elastic energy, a stress-free
    start with negative Hessian directions (not coercive), or a non-finite energy."""


@dataclass
class StepRecord:
    """One reported state (a converged equilibrium).

    Attributes:
        step: its index in the path.
        kind: 'start', 'step', 'bisect' (the last stable state before an instability),
            'switch' (the first of a new branch) or 'release' (the state a held branch was
            let go to, options.release_at).
        parameter: the parameter's value.
        newton_its: the Newton (and descent) iterations that reached it.
        negative: the Hessian's negative directions (-1: not checked).
        zero: the Hessian's zero directions (-1: not checked).
        energy: the total energy (the problem's units).
        max_deflection: max |u_z| (length units).
        stable: True only when checked and without negative or zero direction: the caller
            must read it, a reported state need not be stable.
        seconds: wall time since the run's start.
        note: remarks (e.g. "UNSTABLE: ...").
        extra: measurements and the work spent since the previous state ("work").
    """

    step: int
    kind: str
    parameter: float
    newton_its: int
    negative: int
    zero: int
    energy: float
    max_deflection: float
    stable: bool
    seconds: float
    note: str = ""
    extra: dict = field(default_factory=dict)


@dataclass
class Decision:
    """A move the driver makes next that is not a regular step from the last accepted state:
    the stepper's method ``<action>(**args, **arrays)`` (arrays: full dof arrays it starts from), at
    ``parameter`` from ``state`` if given (e.g. the branch switch past a located critical
    point). It goes into the checkpoint before it is taken, so a restart makes the same move
    from the same states instead of stepping afresh."""

    action: str
    args: dict = field(default_factory=dict)
    arrays: dict = field(default_factory=dict)
    parameter: float | None = None
    state: np.ndarray | None = None


@dataclass
class Path:
    """The followed path.

    Attributes:
        records: the reported states (StepRecord), in order.
        critical: the critical points found: {"parameter", "bracket" [lo, hi], "kind"
            ('bifurcation', 'limit (maximum)', 'limit (minimum)'), ...}; a bifurcation's
            "bisected" says whether the bracket reached bisect_rtol.
        switches: every branch-switch attempt (leafshell.solve.branch_switch.SwitchAttempt).
    """

    records: list = field(default_factory=list)
    critical: list = field(default_factory=list)
    switches: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """The path as JSON-serialisable data.

        Returns:
            {"records", "critical", "switches"}, read back by from_dict.
        """
        return {"records": [asdict(r) for r in self.records], "critical": self.critical,
                "switches": [asdict(s) for s in self.switches]}

    def work_by_kind(self) -> dict:
        """The work spent reaching the records, by kind of record.

        Returns:
            {record kind: {"states", "assemblies", "factorisations", ...}} summed over the
            records, steps reached by an energy descent as kind "descent".
        """
        out = {}
        for r in self.records:
            kind = "descent" if r.kind == "step" and "energy descent" in r.note else r.kind
            row = out.setdefault(kind, {"states": 0})
            row["states"] += 1
            for k, v in r.extra.get("work", {}).items():
                row[k] = row.get(k, 0) + v
        return out

    @staticmethod
    def from_dict(d) -> Path:
        """The Path of ``d``, data from as_dict.

        Args:
            d: {"records", "critical", "switches"} as as_dict gives them.

        Returns:
            The Path.
        """
        from leafshell.solve.branch_switch import SwitchAttempt

        return Path([StepRecord(**r) for r in d["records"]], list(d["critical"]),
                    [SwitchAttempt(**s) for s in d["switches"]])


def max_deflection(problem) -> float:
    """max |u_z| over the displacement dofs (length units; collective)."""
    from mpi4py import MPI

    S = problem.model.displacement_subspace(problem.V, 2)
    _, dofs = S.collapse()
    vals = problem.q.x.array[np.asarray(dofs)]
    return problem.comm.allreduce(float(np.max(np.abs(vals))) if vals.size else 0.0, op=MPI.MAX)


def step_factor(iterations: int, target: int) -> float:
    """Step growth from the Newton iteration count: x2 when far below target, x1.25 up to it,
    /1.25 a little above, /2 far above."""
    if iterations <= target - 2:
        return 2.0
    if iterations <= target:
        return 1.25
    if iterations <= target + 2:
        return 0.8
    return 0.5
