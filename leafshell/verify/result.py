"""One verification outcome, as printed by ``leafshell verify`` and stored in its JSON."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class CaseResult:
    """value against reference; passed when rel_error <= tolerance. seconds: wall time."""

    case: str
    model: str
    value: float
    reference: float
    rel_error: float
    passed: bool
    seconds: float
    tolerance: float = 0.0
    note: str = ""
    known: str = ""  # a failure that is documented (where), not a regression: it does not fail the run

    @property
    def regressed(self) -> bool:
        """Failed, and not a documented known failure."""
        return not self.passed and not self.known

    def as_dict(self) -> dict:
        return asdict(self)


def compare(case, model, value, reference, tolerance, seconds, *, scale=None, note="", known=""):
    """CaseResult with rel_error = |value - reference| / (scale or |reference|); known: where a
    failure of this comparison is documented (it is still reported as failed)."""
    denom = abs(reference) if scale is None else scale
    err = abs(value - reference) / denom
    return CaseResult(case, model, float(value), float(reference), float(err), bool(err <= tolerance), float(seconds),
                      tolerance, note, known)
