"""The critical-mode search widens until it holds the negative pairs the inertia counts."""

from mpi4py import MPI
from petsc4py import PETSc

import leafshell  # noqa: F401
from leafshell.solve.stability import Hessian


def fake_hessian(spectrum, size=1000):
    """A Hessian whose eigen-solve returns the nev entries of ``spectrum`` nearest zero."""
    h = object.__new__(Hessian)
    h.A = PETSc.Mat().createAIJ([size, size], nnz=1, comm=MPI.COMM_SELF)
    h.calls = []

    def nearest_zero(nev, tol):
        h.calls.append(nev)
        return sorted(((v, None) for v in sorted(spectrum, key=abs)[:nev]), key=lambda m: m[0])

    h._nearest_zero = nearest_zero
    return h


def test_soft_positive_modes_do_not_hide_the_negative_ones():
    soft = [2e-6, 8e-6, 1e-5, 1.1e-5, 1.3e-5, 3e-5]
    h = fake_hessian(soft + [-4.0e-5, -3.8e-5] + [1e-3 * k for k in range(1, 30)])
    modes = h.lowest_modes(2, assemble=False, n_negative=2)
    assert h.calls == [4, 16]  # 4 nearest zero are all soft positive ones: widened once
    assert [m[0] for m in modes if m[0] < 0] == [-4.0e-5, -3.8e-5]


def test_no_widening_when_the_negative_ones_are_nearest():
    h = fake_hessian([-1e-6, 5e-6, 1e-5, 2e-5, 3e-5])
    h.lowest_modes(2, assemble=False, n_negative=1)
    assert h.calls == [3]


def test_widening_stops():
    h = fake_hessian([1e-6 * k for k in range(1, 400)], size=100)  # the inertia's negatives never show
    h.lowest_modes(2, assemble=False, n_negative=2)
    assert h.calls == [4, 16, 64]  # stops once nev reaches half the matrix size
