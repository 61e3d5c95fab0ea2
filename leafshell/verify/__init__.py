"""Verification suite: patch tests, benchmarks with exact or reference answers, convergence."""

# the cases of ``leafshell verify``, in the order they run (leafshell.verify.runner.CASES)
CASE_NAMES = ("patch", "consistency", "cantilever", "semicylinder", "scordelis_lo", "stretched", "convergence",
              "compile")
