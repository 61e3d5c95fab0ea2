"""The LDL^T factorisation behind every inertia: MUMPS options under the Hessian's prefix reach
MUMPS, a workspace shortage is redone with a larger margin, any other failure is an error."""

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.solve import factorisation
from leafshell.solve.direct import mumps_ksp
from leafshell.solve.factorisation import FactorisationFailed, factor_inertia
from leafshell.solve.stability import Hessian
from leafshell.verify import cantilever


@pytest.fixture
def problem():
    return cantilever.problem("naghdi", 4, 1)


def _factor_matrix(hessian):
    return hessian.ksp.getPC().getFactorMatrix()


def test_mumps_options_under_the_prefix_reach_the_factorisation(problem):
    db = PETSc.Options()
    db["ftest_mat_mumps_icntl_14"] = 55
    db["ftest_mat_mumps_icntl_7"] = 2
    try:
        h = Hessian(problem, prefix="ftest_")
        h.factor()
        F = _factor_matrix(h)
        assert (F.getMumpsIcntl(14), F.getMumpsIcntl(7), F.getMumpsInfog(7)) == (55, 2, 2)
    finally:
        db.delValue("ftest_mat_mumps_icntl_14")
        db.delValue("ftest_mat_mumps_icntl_7")
    h = Hessian(problem)
    h.factor()
    assert _factor_matrix(h).getMumpsIcntl(14) == 80  # the default margin


def test_a_workspace_failure_is_redone_with_a_doubled_margin(problem, monkeypatch):
    # every outcome counted as a shortage: the analysis and factorisation are redone each
    # time, the margin doubles, the user's options-database entry is put back, and the last
    # factorisation gives the same inertia and solves as the first
    h = Hessian(problem)
    first = h.factor()
    b = h.A.createVecLeft()
    b.set(1.0)
    x0, x = b.duplicate(), b.duplicate()
    h.solve(b, x0)
    monkeypatch.setattr(factorisation, "WORKSPACE_ERRORS", (0,))
    h.A.stateIncrease()
    again = factor_inertia(h.ksp, h.A)
    F = _factor_matrix(h)
    assert F.getMumpsIcntl(14) == 80 * 2 ** factorisation.WORKSPACE_RETRIES
    assert PETSc.Options().getString("leafshell_hessian_mat_mumps_icntl_14") == "80"
    assert again == first
    h.solve(b, x)
    x.axpy(-1.0, x0)
    assert x.norm() <= 1e-10 * x0.norm()


def test_a_failed_factorisation_is_an_error_not_an_inertia():
    # a singular matrix without null-pivot detection: MUMPS stops with INFOG(1) = -10
    n = 4
    A = PETSc.Mat().createAIJ([n, n], nnz=1, comm=MPI.COMM_SELF)
    for i, v in enumerate((1.0, 0.0, 2.0, 3.0)):
        A[i, i] = v
    A.assemble()
    db = PETSc.Options()
    db["fsing_mat_mumps_icntl_24"] = 0
    try:
        ksp = mumps_ksp(MPI.COMM_SELF, "cholesky", "fsing_")
        with pytest.raises(FactorisationFailed, match=r"INFOG\(1\) = -10"):
            factor_inertia(ksp, A)
    finally:
        db.delValue("fsing_mat_mumps_icntl_24")
    assert np.isfinite(A.norm())


def test_the_mode_search_redoes_a_short_shift_invert_factorisation(problem, monkeypatch):
    # SLEPc factors H - target I itself; a shortage there is redone like the Hessian's: the
    # same eigenvalues with every outcome counted as a shortage
    h = Hessian(problem)
    h.assemble()
    plain = [v for v, _ in h._nearest(3, 1e-10, target=-1.0)]
    monkeypatch.setattr(factorisation, "WORKSPACE_ERRORS", (0,))
    margins = []
    factor_again = factorisation._factor_again

    def counted(ksp, A, margin):
        margins.append(margin)
        return factor_again(ksp, A, margin)

    monkeypatch.setattr(factorisation, "_factor_again", counted)
    redone = [v for v, _ in h._nearest(3, 1e-10, target=-1.0)]
    assert len(margins) == factorisation.WORKSPACE_RETRIES  # (SLEPc's factor starts at MUMPS's 20 %)
    assert margins == [margins[0] * 2 ** k for k in range(factorisation.WORKSPACE_RETRIES)]
    assert len(plain) >= 3
    assert np.allclose(redone, plain, rtol=1e-8, atol=0.0)
