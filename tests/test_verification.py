"""The quick verification suite (``leafshell verify --quick``), case by case."""

import numpy as np
import pytest

from leafshell.verify import cantilever, consistency, convergence, patch, semicylinder


def assert_all_passed(results):
    assert results, "no results"
    for r in results:
        assert r.passed, f"{r.case} [{r.model}]: value {r.value:.6g}, reference {r.reference:.6g}, " \
                         f"rel_error {r.rel_error:.3e} > {r.tolerance:g} ({r.note})"


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["naghdi", "koiter", "fvk"])
def test_patch(model):
    assert_all_passed(patch.run(model))


@pytest.mark.mpi
@pytest.mark.parametrize("model", ["naghdi", "koiter", "fvk"])
def test_consistency(model):
    assert_all_passed(consistency.run(model))


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_cantilever_rolls_into_circle(model):
    results = cantilever.run(model)
    assert [r.case for r in results][-1].endswith("M/Mmax=1")
    assert_all_passed(results)


def test_cantilever_error_floor_is_the_shells_stretch():
    # the exact arc is an inextensible rod's; the shell's centre line shortens as it bends, so
    # M_max turns the end a little past 2 pi and the tip lands (t^2/6)(2 pi/L)^2 L from the
    # clamp (docs/performance.md); halving t at the same E t^3 cuts that by four. 10 %: the
    # leading-order term, the mesh's own error beside it (measured 4.51e-4 and 1.08e-4
    # against 4.57e-4 and 1.14e-4)
    for t in (cantilever.T, cantilever.T / 2):
        (err,), _ = cantilever.tip_errors("naghdi", 96, 2, (1.0,), thickness=t)
        assert err == pytest.approx(t**2 / 6 * (2 * np.pi / cantilever.L) ** 2, rel=0.1), t


def test_semicylinder_naghdi():
    assert_all_passed(semicylinder.run("naghdi"))


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_mesh_convergence(model):
    assert_all_passed(convergence.run(model))
