"""One verification outcome, as printed by ``leafshell verify`` and stored in its JSON."""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass
class CaseResult:
    """One verification outcome: a value against its reference.

    Attributes:
        case: what is compared (a line of the table).
        model: the model name.
        value: the computed value.
        reference: the exact or reference value.
        rel_error: the error, relative to the reference or a stated scale.
        passed: rel_error <= tolerance (or the case's own test).
        seconds: wall time.
        tolerance: the tolerance on rel_error.
        note: a remark printed after the row (mesh, iterations, ...).
        known: where a failure is documented (a known failure, not a regression), or "".
    """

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
        """The fields as a dict.

        Returns:
            {field name: value}, for JSON.
        """
        return asdict(self)


def compare(case, model, value, reference, tolerance, seconds, *, scale=None, note="", known=""):
    """A CaseResult with rel_error = |value - reference| / (scale or |reference|).

    Args:
        case: what is compared.
        model: the model name.
        value: the computed value.
        reference: the exact or reference value.
        tolerance: passed when rel_error <= tolerance.
        seconds: wall time.
        scale: the denominator of rel_error (None: |reference|).
        note: a remark printed after the row.
        known: where a failure of this comparison is documented (it is still reported as failed).

    Returns:
        The CaseResult.
    """
    denom = abs(reference) if scale is None else scale
    err = abs(value - reference) / denom
    return CaseResult(case, model, float(value), float(reference), float(err), bool(err <= tolerance), float(seconds),
                      tolerance, note, known)
