"""Serial and mpiexec -n 2 runs give the same numbers (relative 1e-8)."""

import json
from pathlib import Path

import numpy as np
import pytest

SCRIPT = str(Path(__file__).with_name("scripts") / "cantilever_numbers.py")


@pytest.mark.parametrize("model", ["naghdi", "koiter", "koiter-regge", "koiter-hhj"])
def test_serial_equals_two_ranks(mpirun, model):
    serial = json.loads(mpirun(1, SCRIPT, model).strip().splitlines()[-1])
    parallel = json.loads(mpirun(2, SCRIPT, model).strip().splitlines()[-1])
    assert parallel["energy"] == pytest.approx(serial["energy"], rel=1e-8)
    assert parallel["bending"] == pytest.approx(serial["bending"], rel=1e-8)
    np.testing.assert_allclose(parallel["tip"], serial["tip"], rtol=1e-8, atol=1e-8 * 12.0)


ROOF = str(Path(__file__).with_name("scripts") / "roof_arclength_numbers.py")


def test_arclength_path_serial_equals_two_ranks(mpirun):
    """The step sizes adapt to Newton counts, which may differ by one at a borderline convergence
    test; what must agree: the end state, the stability verdicts in order, the located limit
    loads to solver tolerance (estimated ones to their 1e-3 accuracy)."""
    serial = json.loads(mpirun(1, ROOF).strip().splitlines()[-1])
    parallel = json.loads(mpirun(2, ROOF).strip().splitlines()[-1])

    def verdicts(negative):
        return [n for i, n in enumerate(negative) if i == 0 or n != negative[i - 1]]

    assert verdicts(parallel["negative"]) == verdicts(serial["negative"]) == [0, 1, 2, 1, 0]
    assert parallel["load"][-1] == serial["load"][-1] == 3.0
    assert parallel["end"] == pytest.approx(serial["end"], rel=1e-9)
    assert parallel["w"][-1] == pytest.approx(serial["w"][-1], rel=1e-9)
    lim = lambda d, kind: [(v, ok) for v, k, ok in zip(d["limits"], d["kinds"], d["located"]) if k == kind]  # noqa: E731
    for kind in ("limit (maximum)", "limit (minimum)"):
        (vs, oks), (vp, okp) = lim(serial, kind)[0], lim(parallel, kind)[0]
        assert vp == pytest.approx(vs, rel=1e-8 if (oks and okp) else 1e-3)
    assert lim(serial, "limit (maximum)")[0][1]  # the load maximum is located, not estimated


def test_leaf_serial_equals_two_ranks(tmp_path, mpirun):
    """A coarse leaf through its bifurcation to a folded state: the same states, the same
    critical strain to the bisection tolerance, and the same end state to solver tolerance on
    one and two ranks (the README's claim for `make demo`, on a leaf the tests can afford), and
    the same error estimate (measured: 1e-11 apart)."""
    args = ["-m", "leafshell", "run", "--set", "R=0.5", "--set", "h_lamina=2.0", "--set", "eps0_max=0.02",
            "--overwrite"]
    runs = {}
    for n in (1, 2):
        mpirun(n, *args, "--out", str(tmp_path / str(n)))
        runs[n] = json.loads((tmp_path / str(n) / "summary.json").read_text())
    s, p = runs[1], runs[2]
    assert p["steps"] == s["steps"] and p["mode"] == s["mode"] and p["stable"] and s["stable"]
    assert p["eps0_c"] == pytest.approx(s["eps0_c"], rel=s["config"]["bisect_rtol"])
    assert p["energy"] == pytest.approx(s["energy"], rel=1e-8)
    assert p["kappa_x"] == pytest.approx(s["kappa_x"], rel=1e-6, abs=1e-9)
    assert p["error_estimate"]["same_state"] and s["error_estimate"]["same_state"]
    for key in ("energy", "kappa_x"):
        assert p["error_estimate"][key] == pytest.approx(s["error_estimate"][key], rel=1e-6)
