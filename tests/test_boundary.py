"""The curl-to-fold bracket of a phase diagram's rows."""

import math

from leafshell.analysis.boundary import phase_boundary


def row(b, hw, mode, stable=True, status="done"):
    return {"B": b, "hw": hw, "mode": mode, "stable": stable, "status": status}


def test_bracket_per_line_ignores_unstable_and_failed_runs():
    rows = [row(1, 0.01, "C-curl"), row(10, 0.01, "S-curl"), row(30, 0.01, "C-curl", stable=False),
            row(100, 0.01, "folded"), row(300, 0.01, "folded-wavy"), row(1000, 0.01, "flat", status="failed"),
            row(100, 0.001, "C-curl"), row(300, 0.001, "C-curl")]
    b = phase_boundary(rows, "B", "hw")
    assert list(b) == [0.001, 0.01]
    assert (b[0.01].curl, b[0.01].fold, b[0.01].ordered) == (10.0, 100.0, True)
    assert math.isclose(b[0.01].estimate, math.sqrt(1000.0))
    assert (b[0.001].curl, b[0.001].fold, b[0.001].estimate) == (300.0, None, None)


def test_a_curl_above_a_fold_is_not_one_boundary():
    b = phase_boundary([row(10, 1, "folded"), row(100, 1, "C-curl"), row(3, 1, "C-curl")], "B", "hw")[1.0]
    assert (b.curl, b.fold, b.ordered) == (3.0, 10.0, False)
