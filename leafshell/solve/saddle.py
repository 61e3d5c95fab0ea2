"""A state with Lagrange multipliers (koiter bending='hhj'): the Hessian is a saddle point.

The state is q = (u, tau) and the Hessian K = [[A, B^T], [B, -M]] with M positive definite
and independent of the state (tau enters the Lagrangian quadratically, through psi*, and
linearly elsewhere). The energy of u is the Lagrangian at the optimal tau(u); its Hessian is
the Schur complement S = A + B^T M^-1 B. What the solvers need of S, they get from K:

- inertia: In(K) = In(-M) + In(S), so S has (negative pivots of K) - (multipliers)
  negative directions (leafshell.solve.stability.factor_inertia);
- a shifted S + s D: K + s diag(d mask), mask zero on the multipliers (the same argument);
- eigenpairs S x = lambda x: the pencil (K, diag(mask)), whose finite eigenpairs are S's;
- the energy of u off equilibrium (line searches, amplitudes): set tau to tau(u) first, by
  one exact Newton step on tau with M (``MultiplierRelaxation``).
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.runtime.compat import dolfinx, function_vector, petsc_vector


def multiplier_dofs(problem) -> np.ndarray:
    """This rank's owned local dof indices of the multipliers (problem.V.sub(1))."""
    _, parent = problem.V.sub(1).collapse()
    parent = np.asarray(parent, dtype=np.int32).ravel()
    owned = problem.V.dofmap.index_map.size_local * problem.V.dofmap.index_map_bs
    return np.sort(parent[parent < owned])


def mask(problem, A) -> PETSc.Vec:
    """A vector like A's columns: 1 on the displacement dofs, 0 on the multipliers."""
    m = A.createVecRight()
    m.set(1.0)
    arr = m.getArray()
    arr[multiplier_dofs(problem)] = 0.0
    m.setArray(arr)
    return m


def mask_matrix(A, m) -> PETSc.Mat:
    """diag(m) as an AIJ matrix with A's layout (the B of the pencil (A, B))."""
    B = PETSc.Mat().createAIJ(A.getSizes(), nnz=1, comm=A.getComm())
    B.setUp()
    B.setDiagonal(m)
    B.assemble()
    return B


class MultiplierRelaxation:
    """Sets the multipliers of problem.q to their optimum for its displacement (collective).

    Solves K_tt delta = -r_t on the free multipliers (those without a Dirichlet condition),
    exact because the residual r_t is linear in tau. K_tt does not depend on the state but on
    the forms' Constants (the target metric through psi*): it is taken from ``hessian``'s
    matrix and factored again whenever they changed."""

    def __init__(self, problem, hessian):
        from leafshell.solve.direct import FACTOR_DEFAULTS, mumps_ksp

        self.problem, self.hessian = problem, hessian
        A = hessian.assemble()
        lo, _ = A.getOwnershipRange()
        fixed = [bc.dof_indices()[0] for bc in problem.bcs]
        free = np.setdiff1d(multiplier_dofs(problem), np.concatenate(fixed) if fixed else [])
        self.rows = PETSc.IS().createGeneral((lo + free).astype(PETSc.IntType), comm=problem.comm)
        self.K = None
        self.key = None
        self.ksp = mumps_ksp(problem.comm, "cholesky", "leafshell_multipliers_", defaults=FACTOR_DEFAULTS)
        self.b = petsc_vector(problem.residual_form)
        self.rhs = self.delta = None

    def _factor(self):
        key = self.problem.constants_key()

        if self.problem.comm.allreduce(key == self.key, op=MPI.LAND):
            return
        A = self.hessian.assemble()
        if self.K is None:
            self.K = A.createSubMatrix(self.rows, self.rows)
            self.rhs, self.delta = self.K.createVecs()
        else:
            A.createSubMatrix(self.rows, self.rows, submat=self.K)
        self.ksp.setOperators(self.K)
        self.ksp.setUp()
        self.key = key

    def __call__(self):
        """Relax problem.q's free multipliers (collective; refactors K_tt if the Constants changed)."""
        self._factor()
        p = self.problem
        x = function_vector(p.q)
        p.assemble_residual(self.b)
        dolfinx.fem.petsc.set_bc(self.b, p.bcs, x, -1.0)  # zero on Dirichlet rows
        sub = self.b.getSubVector(self.rows)
        sub.copy(self.rhs)
        self.b.restoreSubVector(self.rows, sub)
        self.rhs.scale(-1.0)
        self.ksp.solve(self.rhs, self.delta)
        sub = x.getSubVector(self.rows)
        sub.axpy(1.0, self.delta)
        x.restoreSubVector(self.rows, sub)
        p.q.x.scatter_forward()

    def destroy(self):
        """Free the PETSc objects (collective)."""
        for obj in (self.rows, self.K, self.ksp, self.b, self.rhs, self.delta):
            if obj is not None:
                obj.destroy()
