"""The quick verification suite (``leafshell verify --quick``), case by case."""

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


def test_semicylinder_naghdi():
    assert_all_passed(semicylinder.run("naghdi"))


@pytest.mark.parametrize("model", ["naghdi", "koiter"])
def test_mesh_convergence(model):
    assert_all_passed(convergence.run(model))
