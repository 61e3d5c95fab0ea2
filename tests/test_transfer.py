"""Carrying a state between meshes (mesh sequencing): exact for states the target can hold."""

import numpy as np
import pytest

from leafshell.shell.state_fields import interpolate_state
from leafshell.shell.transfer import transfer_state
from leafshell.verify import semicylinder


def _quadratic(x, k, n):
    """A state quadratic in the parameter coordinates (held exactly by P2 and P2 + bubble),
    zero where the semi-cylinder's conditions fix it (clamped at x1 = 0, u_z on the sides;
    naghdi's rotations zero, as the sides fix one of them)."""
    zero = np.zeros_like(x[0])
    u = [x[0] * x[1], x[1] ** 2, zero] if k == 0 else [zero] * n
    return 1e-3 * np.array(u[:n])


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_a_quadratic_state_arrives_unchanged(model):
    coarse, fine, direct = (semicylinder.problem(model, n) for n in (4, 8, 8))
    interpolate_state(coarse, _quadratic)
    interpolate_state(direct, _quadratic)
    transfer_state(coarse, fine)
    # the energy sees every part of the state, bubbles included, on any partition
    assert fine.energy() == pytest.approx(direct.energy(), rel=1e-10)
    assert fine.energy() > 0


def test_newton_from_a_transferred_state_finds_the_fine_solution():
    coarse, fine, reference = (semicylinder.problem("naghdi", n) for n in (4, 8, 8))
    from leafshell.solve.newton import NewtonSolver

    for p in (coarse, reference):
        p.load_factor.value = 0.05
        NewtonSolver(p).solve()
    fine.load_factor.value = 0.05
    transfer_state(coarse, fine)
    res = NewtonSolver(fine).solve()
    assert res.converged
    scale = np.abs(reference.q.x.array).max()
    assert np.abs(fine.q.x.array - reference.q.x.array).max() <= 1e-7 * scale  # both to Newton's tolerance


def test_models_must_match():
    with pytest.raises(ValueError, match="cannot carry"):
        transfer_state(semicylinder.problem("naghdi", 4), semicylinder.problem("koiter", 4))
