"""Verification suite: patch tests, benchmarks with exact or reference answers, convergence.

Each case is a module with ``run(model, quick=True)`` returning :class:`CaseResult` rows;
``leafshell verify`` runs them (:func:`run_cases`). The classic problems' builders
(``semicylinder.problem``, ``cantilever.problem``, ...) serve benchmarks as well.
"""

from leafshell.runtime.lazy import lazy_exports

# the cases of ``leafshell verify``, in the order they run (leafshell.verify.runner.CASES)
CASE_NAMES = ("patch", "consistency", "cantilever", "semicylinder", "scordelis_lo", "stretched", "convergence",
              "compile")

_EXPORTS = {name: f"leafshell.verify.{name}" for name in CASE_NAMES if name != "compile"}
_EXPORTS.update({"compile_time": "leafshell.verify.compile_time", "check_at_rest": "leafshell.verify.at_rest:at_rest",
                 "run_cases": "leafshell.verify.runner", "CaseResult": "leafshell.verify.result"})
__all__ = ["CASE_NAMES", *_EXPORTS]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
