"""The critical-mode search widens until it holds the negative pairs the inertia counts, and
reaches below the spectrum when soft positive modes hide every negative one."""

from mpi4py import MPI
from petsc4py import PETSc

import leafshell  # noqa: F401
from leafshell.solve.stability import Hessian, Inertia


def fake_hessian(spectrum, size=1000):
    """A Hessian whose eigen-solve returns the nev entries of ``spectrum`` nearest its target
    and whose shifted factorisation counts the entries below -sigma."""
    h = object.__new__(Hessian)
    h.A = PETSc.Mat().createAIJ([size, size], nnz=1, comm=MPI.COMM_SELF)
    h.diag = 1.0
    h.calls, h.targets = [], []

    def nearest(nev, tol, target=0.0):
        h.calls.append(nev)
        h.targets.append(target)
        return sorted(((v, None) for v in sorted(spectrum, key=lambda v: abs(v - target))[:nev]), key=lambda m: m[0])

    def shifted_inertia(sigma, d):
        below = sum(v + sigma < 0 for v in spectrum)
        return Inertia(negative=below, zero=0, positive=len(spectrum) - below)

    h._nearest, h.shifted_inertia = nearest, shifted_inertia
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
    modes = h.lowest_modes(2, assemble=False, n_negative=2)
    assert h.calls[:3] == [4, 16, 64]  # stops once nev reaches half the matrix size
    assert not any(m[0] < 0 for m in modes)  # the shifted search below finds none either: none come back


def test_negative_modes_far_below_the_soft_ones_are_found():
    """A strongly unstable state of a thin leaf: two negative eigenvalues (-4, -0.5) far beyond
    hundreds of soft positive ones (1e-8 to 3e-4), measured on a fold-seeded h/W = 1e-3 leaf."""
    soft = [1e-8 * 1.03 ** k for k in range(350)]
    h = fake_hessian(soft + [-4.0, -0.5], size=100000)
    modes = h.lowest_modes(2, assemble=False, n_negative=2)
    assert h.calls == [4, 16, 64, 256, 2]  # widened to no avail, then one search below the spectrum
    assert h.targets[-1] < -4.0  # below every eigenvalue, nearer the negative ones than any positive
    assert [m[0] for m in modes if m[0] < 0] == [-4.0, -0.5]
    assert len(modes) == 2 + 256  # the soft ones found before are kept
