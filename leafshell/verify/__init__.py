"""Verification suite: patch tests, benchmarks with exact or reference answers, convergence."""
