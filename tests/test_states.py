"""States on disk: read back exactly, on any partition of the same mesh, and refused for another."""

import json
from pathlib import Path

import numpy as np
import pytest

from leafshell.errors import UserError
from leafshell.io import states
from leafshell.shell.state_fields import coordinate_noise, interpolate_state
from leafshell.verify import semicylinder

SCRIPT = str(Path(__file__).with_name("scripts") / "states_roundtrip.py")


def _noisy(problem, seed):
    interpolate_state(problem, lambda x, k, n: 1e-3 * coordinate_noise(x, n, seed + k))
    return problem.q.x.array.copy()


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_a_state_and_its_extras_read_back_exactly(tmp_path, model):
    prob = semicylinder.problem(model, 4)
    a, b = _noisy(prob, 1), _noisy(prob, 2)
    states.save(tmp_path / "s.npz", prob, {"state": a, "previous": b}, header=b'{"k": 1}')
    prob.q.x.array[:] = 0.0
    back = states.load(tmp_path / "s.npz", prob)
    assert np.array_equal(back["state"], a) and np.array_equal(back["previous"], b)
    assert np.abs(prob.q.x.array).max() == 0.0  # load leaves problem.q alone
    assert json.loads(states.read_header(tmp_path / "s.npz")) == {"k": 1}


def test_another_mesh_or_discretisation_is_refused(tmp_path):
    prob = semicylinder.problem("koiter", 4)
    states.save(tmp_path / "s.npz", prob, {"state": _noisy(prob, 1)})
    with pytest.raises(UserError, match="cells"):
        states.load(tmp_path / "s.npz", semicylinder.problem("koiter", 6))
    moved = semicylinder.problem("koiter", 4)
    moved.mesh.geometry.x[:, 0] += 1e-6  # the same cells, somewhere else
    with pytest.raises(UserError, match="another mesh"):
        states.load(tmp_path / "s.npz", moved)
    with pytest.raises(UserError, match="dofs per cell"):
        states.load(tmp_path / "s.npz", semicylinder.problem("naghdi", 4))


def test_a_file_of_the_per_rank_layout_is_still_read(tmp_path):
    prob = semicylinder.problem("naghdi", 4)
    a = _noisy(prob, 3)
    np.savez(tmp_path / "old.npz", state_rank0=a[: states.owned_size(prob)])
    assert np.array_equal(states.load(tmp_path / "old.npz", prob)["state"], a)


@pytest.mark.parametrize("model", ["naghdi", "koiter", "koiter-hhj"])
def test_a_state_written_on_one_partition_is_read_on_another(mpirun, tmp_path, model):
    """Saved serially and read on two ranks (and the reverse), the state has the energy it
    was saved with: the file does not depend on the partition (only on the mesh)."""
    energy = lambda out: json.loads(out.strip().splitlines()[-1])["energy"]  # noqa: E731
    for write, read in ((1, 2), (2, 1)):
        path = str(tmp_path / f"from{write}.npz")
        saved = energy(mpirun(write, SCRIPT, "save", path, model))
        assert saved < 0  # the loaded state: its potential lies below the rest state's 0
        assert energy(mpirun(read, SCRIPT, "load", path, model)) == pytest.approx(saved, rel=1e-12)
