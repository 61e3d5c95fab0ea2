"""Locating a critical parameter: regula falsi on the eigenvalue, inside the inertia's bracket."""

import math

import pytest

from leafshell.solve.locate import CriticalBracket


def locate(mu, lo, hi, rtol=1e-3, eigen=True, max_evaluations=100):
    """Run the bracket on a model eigenvalue mu(p) (stable where mu > 0)."""
    b = CriticalBracket(lo, hi, rtol, mu(lo) if eigen else None, mu(hi) if eigen else None)
    while not b.done():
        p = b.next_point()
        assert b.lo < p < b.hi
        m = mu(p)
        b.update(p, m > 0, m if eigen else None)
        assert b.evaluations <= max_evaluations
    return b


def test_a_linear_eigenvalue_is_located_in_two_states():
    root = 0.0046
    b = locate(lambda p: 3.0 * (root - p), 0.0, 0.006)
    assert b.lo <= root <= b.hi and b.hi - b.lo <= 1e-3 * b.hi
    assert b.evaluations == 2  # bisection: ceil(log2(0.006 / 4.6e-6)) = 11


def test_the_lowest_of_many_modes_is_located_from_far_past_it():
    # the thin leaf's flat branch: many modes cross soon after the first one
    roots = [6.2e-5 * (1 + 0.3 * k) for k in range(20)]

    def mu(p):  # nearest zero: the first mode's on the stable side, the last crossed one's past it
        return roots[0] - p if p < roots[0] else max(r - p for r in roots if r < p)

    b = locate(mu, 0.0, 0.002)
    assert b.lo <= roots[0] <= b.hi and b.hi - b.lo <= 1e-3 * b.hi
    assert b.evaluations <= 6


def test_without_eigenvalues_it_bisects():
    root = 0.0117
    b = locate(lambda p: root - p, 0.006, 0.016, eigen=False)
    assert b.lo <= root <= b.hi
    assert b.evaluations == math.ceil(math.log2((0.016 - 0.006) / (1e-3 * 0.0117)))


@pytest.mark.parametrize("bias", [0.5, 2.0])
def test_a_wrong_eigenvalue_cannot_misplace_the_bracket(bias):
    # eigenvalues off by a factor on one side: the secant is wrong, the inertia is not
    root = 0.01
    mu = lambda p: (root - p) * (bias if p < root else 1.0)  # noqa: E731
    b = locate(mu, 0.0, 0.03)
    assert b.lo <= root <= b.hi and b.hi - b.lo <= 1e-3 * b.hi
    assert b.evaluations <= 16


def test_a_bracket_needs_lo_below_hi():
    with pytest.raises(ValueError):
        CriticalBracket(0.01, 0.01, 1e-3)
