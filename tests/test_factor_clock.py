"""The factorisation clock counts MUMPS LU and LDL^T time, and nothing else."""

import time

from mpi4py import MPI
from petsc4py import PETSc

import leafshell  # noqa: F401
from leafshell.solve.direct import mumps_ksp
from leafshell.solve.factor_clock import FactorClock


def laplacian(n=20000):
    A = PETSc.Mat().createAIJ([n, n], nnz=3, comm=MPI.COMM_SELF)
    for i in range(n):
        A[i, i] = 2.0
        if i > 0:
            A[i, i - 1] = A[i - 1, i] = -1.0
    A.assemble()
    return A


def test_counts_factorisations_only():
    A = laplacian()
    b = A.createVecLeft()
    b.set(1.0)
    x = b.duplicate()
    clock = FactorClock(MPI.COMM_SELF)
    b.norm()  # vector work is not factorisation
    assert clock.seconds() == 0.0
    seen = 0.0
    for factor in ("lu", "cholesky"):
        ksp = mumps_ksp(MPI.COMM_SELF, factor)
        ksp.setOperators(A)
        t0 = time.perf_counter()
        ksp.setUp()
        wall = time.perf_counter() - t0
        now = clock.seconds()
        assert 0.0 < now - seen <= wall * 1.01 + 1e-6, factor  # this factorisation, within its wall time
        seen = now
        ksp.solve(b, x)  # triangular solves are not factorisation
        assert clock.seconds() == seen
        ksp.destroy()
    numeric = {k: v for k, v in clock.counts().items() if k.endswith("Num")}
    assert numeric == {"MatLUFactorNum": 1, "MatCholFctrNum": 1}
    assert FactorClock(MPI.COMM_SELF).seconds() == 0.0  # a new clock starts from zero
