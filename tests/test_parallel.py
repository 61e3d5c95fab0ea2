"""Serial and mpiexec -n 2 runs give the same numbers (relative 1e-8)."""

import json
from pathlib import Path

import numpy as np
import pytest

SCRIPT = str(Path(__file__).with_name("scripts") / "cantilever_numbers.py")


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_serial_equals_two_ranks(mpirun, model):
    serial = json.loads(mpirun(1, SCRIPT, model).strip().splitlines()[-1])
    parallel = json.loads(mpirun(2, SCRIPT, model).strip().splitlines()[-1])
    assert parallel["energy"] == pytest.approx(serial["energy"], rel=1e-8)
    assert parallel["bending"] == pytest.approx(serial["bending"], rel=1e-8)
    np.testing.assert_allclose(parallel["tip"], serial["tip"], rtol=1e-8, atol=1e-8 * 12.0)
