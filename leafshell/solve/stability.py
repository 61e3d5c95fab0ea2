"""Stability of a converged state: inertia of the Hessian and its lowest modes.

The Hessian is the Jacobian of the residual with Dirichlet rows and columns replaced by a
diagonal ``dirichlet_diag`` (positive, of the size of the matrix diagonal, so it adds only
positive directions far from zero). Its inertia comes from a MUMPS LDL^T factorisation
(ICNTL(13) = 1 so the root front is not distributed and the count is exact in parallel,
ICNTL(24) = 1 null-pivot detection). A state is stable when it has no negative direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from petsc4py import PETSc

from leafshell.compat import assemble_matrix, dolfinx, petsc_matrix
from leafshell.solve.direct import mumps_ksp


@dataclass
class Inertia:
    """Counts of negative, zero and positive pivots of the constrained Hessian."""

    negative: int
    zero: int
    positive: int

    @property
    def stable(self) -> bool:
        return self.negative == 0 and self.zero == 0


class Hessian:
    """Assembles and factors the Hessian of ``problem`` at its current state."""

    def __init__(self, problem, prefix="leafshell_stability_"):
        self.problem = problem
        self.A = petsc_matrix(problem.jacobian_form)
        self.diag = 1.0
        self.ksp = mumps_ksp(problem.comm, "cholesky", prefix)

    def assemble(self):
        """Assemble at the current state; returns the PETSc matrix (symmetric)."""
        A = self.A
        A.zeroEntries()
        assemble_matrix(A, self.problem.jacobian_form, bcs=self.problem.bcs, diag=self.diag)
        A.assemble()
        if self.diag == 1.0:  # first call: choose the Dirichlet diagonal from the matrix scale
            d = A.getDiagonal()
            scale = d.norm(PETSc.NormType.INFINITY)
            d.destroy()
            if scale > 0:
                self.diag = float(scale)
                return self.assemble()
        A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        return A

    def inertia(self, assemble=True) -> Inertia:
        """Inertia at the current state (collective; the same numbers on every rank)."""
        if assemble:
            self.assemble()
        return factor_inertia(self.ksp, self.A)

    def lowest_modes(self, n=2, assemble=True, tol=1e-10, n_negative=None):
        """Eigenpairs (value, vector) of the Hessian at the current state nearest to zero
        (SLEPc, shift-invert at 0): the ``n`` closest plus, when given, enough to include the
        ``n_negative`` negative ones (the search widens, up to 4 times by 4, while soft positive
        modes crowd them out); sorted ascending. Vectors are dof arrays (owned + ghost
        entries) normalised to max |v| = 1 with a positive largest entry, zero on Dirichlet dofs.
        The caller must check how many negative pairs came back."""
        if assemble:
            self.assemble()
        want = n_negative or 0
        nev = max(n, want + 2)
        for _ in range(4):
            modes = self._nearest_zero(nev, tol)
            if sum(m[0] < 0 for m in modes) >= want or nev >= self.A.getSize()[0] // 2:
                break
            nev *= 4
        return modes

    def _nearest_zero(self, nev, tol):
        from slepc4py import SLEPc

        eps = SLEPc.EPS().create(self.problem.comm)
        eps.setOperators(self.A)
        eps.setProblemType(SLEPc.EPS.ProblemType.HEP)
        eps.setDimensions(nev, max(2 * nev + 1, nev + 8))
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
        eps.setTarget(0.0)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)
        ksp = st.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("cholesky")
        ksp.getPC().setFactorSolverType("mumps")
        eps.setTolerances(tol, 200)
        eps.setOptionsPrefix("leafshell_eps_")
        eps.setFromOptions()
        eps.solve()
        modes = []
        vr = self.A.createVecRight()
        for i in range(eps.getConverged()):
            val = eps.getEigenpair(i, vr)
            arr = _to_dof_array(self.problem, vr)
            modes.append((float(np.real(val)), arr))
        vr.destroy()
        eps.destroy()
        modes.sort(key=lambda m: m[0])
        return modes

    def destroy(self):
        self.ksp.destroy()
        self.A.destroy()


def factor_inertia(ksp, A) -> Inertia:
    """Factor A with the KSP's MUMPS Cholesky (LDL^T) PC and return its inertia (collective)."""
    ksp.setOperators(A)
    pc = ksp.getPC()
    pc.setFactorSetUpSolverType()
    F = pc.getFactorMatrix()
    F.setMumpsIcntl(13, 1)
    F.setMumpsIcntl(24, 1)
    pc.setUp()
    neg, zero, pos = F.getInertia()
    return Inertia(int(neg), int(zero), int(pos))


def _to_dof_array(problem, vec):
    """Copy a PETSc vector into a full (owned + ghost) dof array, normalised to max |v| = 1."""
    f = dolfinx.fem.Function(problem.V)
    f.x.array[: len(vec.array)] = vec.array
    f.x.scatter_forward()
    for bc in problem.bcs:
        bc.set(f.x.array)
    n_owned = len(vec.array)
    a = f.x.array[:n_owned]
    i = int(np.argmax(np.abs(a))) if n_owned else 0
    local = (float(abs(a[i])) if n_owned else 0.0, problem.comm.rank)
    m, owner = problem.comm.allreduce(local, op=_maxloc())
    sign = problem.comm.bcast(float(np.sign(a[i])) if problem.comm.rank == owner else None, root=owner)
    return f.x.array * (sign / m) if m > 0 else f.x.array.copy()


def _maxloc():
    from mpi4py import MPI

    return MPI.MAXLOC
