"""The Hessian of a state: one symmetric matrix, one LDL^T factorisation, its inertia and modes.

The Hessian is the Jacobian of the residual with Dirichlet rows and columns replaced by a
diagonal of the matrix's own scale (the largest free diagonal entry, so the constrained
directions are positive and far from zero whatever the units). One ``Hessian`` per problem
holds the matrix, a MUMPS LDL^T factorisation (ICNTL(13) = 1 so the root front is not
distributed and the count is exact in parallel, ICNTL(24) = 1 null-pivot detection) and the
state each belongs to. Newton (leafshell.solve.newton) solves with that factor, so the
converged state's inertia costs one assembly and one factorisation; SLEPc's shift-invert mode
search at 0 and the energy descent's shifted factorisations reuse it or its analysis.
``inertia()`` always refactors when the state moved: an inertia is never of another state,
nor of a failed factorisation (a workspace shortage is redone with a larger margin, any
other MUMPS error raises FactorisationFailed).
A state is stable when it has no negative and no zero direction.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.runtime.compat import assemble_matrix, dolfinx, petsc_matrix
from leafshell.solve.direct import FACTOR_DEFAULTS, mumps_ksp
from leafshell.solve.factorisation import FactorisationFailed, Inertia, checked_factor, factor_inertia, setup_factor

__all__ = ["Hessian", "Inertia", "FactorisationFailed", "factor_inertia", "setup_factor"]


class Hessian:
    """The Hessian of a problem and its LDL^T factor, each tied to the state it is of.

    Args:
        problem: the ShellProblem.
        prefix: PETSc options prefix of the factorisation (e.g.
            ``-leafshell_hessian_mat_mumps_icntl_7 7``).
        reuse_for_modes: the mode search at shift 0 solves with this factor instead of its own.

    Counters: ``assemblies`` (matrix assemblies), ``factorisations`` (numeric LDL^T of the
    Hessian), ``shifted_factorisations`` (of H + sigma D, energy descent)."""

    def __init__(self, problem, prefix="leafshell_hessian_", reuse_for_modes=True):
        self.problem = problem
        self.comm = problem.comm
        self.A = petsc_matrix(problem.jacobian_form)
        self.ksp = mumps_ksp(problem.comm, "cholesky", prefix, defaults=FACTOR_DEFAULTS)
        self.reuse_for_modes = reuse_for_modes
        self.diag = None  # the Dirichlet diagonal, from the first assembly
        self.assemblies = self.factorisations = self.shifted_factorisations = 0
        self._assembled = self._factored = None  # state keys of A's values and of the factor
        self._inertia = None
        self.factored_state = None  # the state (full local dof array) the factor is of
        self._shifted = self._shift_ksp = None
        self.dirichlet_rows = _dirichlet_rows(problem)
        self.multipliers = int(getattr(problem, "multipliers", 0))  # a saddle point's own negative pivots
        self._mask = self._mask_matrix = self._relax = None  # (multipliers) leafshell.solve.saddle

    # ------------------------------------------------------------------ state bookkeeping
    def _is_current(self, key) -> bool:
        """True on every rank when ``key`` is the problem's current state key (collective)."""
        same = key is not None and key == self.problem.state_key()
        return bool(self.comm.allreduce(same, op=MPI.LAND))

    @property
    def has_factor(self) -> bool:
        """Whether a factorisation (of some state) exists to solve with (this rank)."""
        return self._factored is not None

    @property
    def factor_is_current(self) -> bool:
        """Whether the factor is of the problem's current state (collective)."""
        return self._is_current(self._factored)

    @property
    def factor_key(self):
        """Which state the factor is of (this rank's state key; None before any
        factorisation): keep it to ask factor_is_of later."""
        return self._factored

    def factor_is_of(self, factor_key, state_key) -> bool:
        """Whether the factor and the state are unchanged since they were read (collective).

        Args:
            factor_key: factor_key as read then.
            state_key: problem.state_key() as read then.

        Returns:
            True on every rank when both are unchanged.
        """
        same = factor_key is not None and self._factored == factor_key and state_key == self.problem.state_key()
        return bool(self.comm.allreduce(same, op=MPI.LAND))

    def invalidate(self):
        """Forget which state the matrix and the factor are of: the next assemble() and factor()
        redo their work (e.g. to time them)."""
        self._assembled = self._factored = self._inertia = None

    # ------------------------------------------------------------------ matrix and factor
    def assemble(self):
        """The Hessian at the current state, assembled unless it already is (collective).

        Returns:
            The PETSc matrix (symmetric; Dirichlet rows and columns on the diagonal ``diag``).
        """
        if self._is_current(self._assembled):
            return self.A
        if self.diag is None:
            self._assemble(1.0)
            self.diag = _free_diagonal_scale(self.A, self.dirichlet_rows, self.comm)
        self._assemble(self.diag)
        self._assembled = self.problem.state_key()
        return self.A

    def _assemble(self, diag):
        A = self.A
        A.zeroEntries()
        assemble_matrix(A, self.problem.jacobian_form, bcs=self.problem.bcs, diag=diag)
        A.assemble()
        A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self.assemblies += 1

    def factor(self) -> Inertia:
        """Factor the Hessian at the current state, unless the factor already is of it (collective).

        Returns:
            Its Inertia, the same numbers on every rank.

        Raises:
            FactorisationFailed: MUMPS failed (never an inertia of a failed factorisation).
        """
        if self._is_current(self._factored):
            return self._inertia
        self.assemble()
        self._inertia = factor_inertia(self.ksp, self.A, self.multipliers)
        self._factored = self._assembled
        self.factored_state = self.problem.q.x.array.copy()  # (a checkpoint can refactor there)
        self.factorisations += 1
        return self._inertia

    def inertia(self) -> Inertia:
        """The inertia of the Hessian at the current state, factored if needed (collective).

        Returns:
            The Inertia; its ``stable`` is the verdict.
        """
        return self.factor()

    def solve(self, b, x):
        """x = H^-1 b with the current factor, whatever state it is of: the caller decides
        whether that is good enough (factor_is_current).

        Args:
            b: right-hand side (PETSc Vec of the Hessian's layout).
            x: the solution (PETSc Vec, overwritten).

        Raises:
            RuntimeError: before any factorisation.
        """
        if self._factored is None:
            raise RuntimeError("Hessian.solve before any factorisation")
        self.ksp.solve(b, x)

    def shifted_inertia(self, sigma: float, d) -> Inertia:
        """Factor H + sigma diag(d) (H at the current state) in a second factorisation that keeps
        its symbolic analysis across calls; solve with it by solve_shifted. With multipliers the
        shift is zero on them (d masked): the inertia and the solve are then those of the
        energy's Hessian S + sigma diag(d) (leafshell.solve.saddle).

        Args:
            sigma: the shift (dimensionless, relative to d).
            d: the shift's diagonal (PETSc Vec, e.g. |diag H|).

        Returns:
            The shifted matrix's Inertia.
        """
        A = self.assemble()
        if self.multipliers:
            d = d.copy()
            d.pointwiseMult(d, self.multiplier_mask())
        if self._shifted is None:
            self._shifted = A.copy()
            self._shift_ksp = mumps_ksp(self.comm, "cholesky", defaults=FACTOR_DEFAULTS)
        else:
            A.copy(self._shifted, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
        diag = A.getDiagonal()
        diag.axpy(sigma, d)
        self._shifted.setDiagonal(diag, addv=PETSc.InsertMode.INSERT_VALUES)
        diag.destroy()
        if self.multipliers:
            d.destroy()
        self.shifted_factorisations += 1
        return factor_inertia(self._shift_ksp, self._shifted, self.multipliers)

    def multiplier_mask(self):
        """The multiplier mask (with multipliers only; built once, then cached).

        Returns:
            A PETSc Vec, 1 on the displacement dofs and 0 on the multipliers.
        """
        from leafshell.solve import saddle

        if self._mask is None:
            self._mask = saddle.mask(self.problem, self.A)
        return self._mask

    def relax_multipliers(self):
        """Set the state's multipliers to their optimum for its displacement, so that
        problem.energy() is the energy of the displacement (no-op without multipliers).
        Call before comparing energies of states that are not equilibria. Collective."""
        if not self.multipliers:
            return
        from leafshell.solve.saddle import MultiplierRelaxation

        if self._relax is None:
            self._relax = MultiplierRelaxation(self.problem, self)
        self._relax()

    def solve_shifted(self, b, x):
        """x = (H + sigma D)^-1 b with the last shifted_inertia factor.

        Args:
            b: right-hand side (PETSc Vec of the Hessian's layout).
            x: the solution (PETSc Vec, overwritten).
        """
        self._shift_ksp.solve(b, x)

    # ------------------------------------------------------------------ modes
    def lowest_modes(self, n=2, assemble=True, tol=1e-10, n_negative=None):
        """Eigenpairs (value, vector) of the Hessian at the current state nearest to zero
        (SLEPc, shift-invert at 0, with this Hessian's factor unless reuse_for_modes is off):
        the ``n`` closest plus, when given, enough to include the ``n_negative`` negative ones
        (the search widens, up to 4 times by 4, while soft positive modes crowd them out; if
        still none of them is found, a search shifted below the spectrum adds the n_negative
        most negative ones); sorted ascending. Vectors are dof arrays (owned + ghost entries) normalised to
        max |v| = 1 with a positive largest entry, zero on Dirichlet dofs. The caller must
        check how many negative pairs came back. With multipliers the pairs are the energy's (the
        pencil (H, diag(mask)), leafshell.solve.saddle): eigenvalues of the Schur complement,
        vectors that carry the multipliers' response. Collective.

        Args:
            n: eigenpairs nearest zero wanted.
            assemble: False when the caller has just factored this state.
            tol: SLEPc's relative tolerance.
            n_negative: the state's negative directions, to be included if given.

        Returns:
            [(eigenvalue, full dof array)] sorted ascending (eigenvalues in the Hessian's units).
        """
        if assemble:
            self.factor()
        want = n_negative or 0
        nev = max(n, want + 2)
        for _ in range(4):
            modes = self._nearest(nev, tol)
            if sum(m[0] < 0 for m in modes) >= want or nev >= self.A.getSize()[0] // 2:
                break
            nev *= 4
        if want and not any(m[0] < 0 for m in modes):  # soft positive modes hid every negative one
            modes = sorted(self._most_negative(want, tol, max((abs(m[0]) for m in modes), default=0.0)) + modes,
                           key=lambda m: m[0])
        return modes

    def _most_negative(self, want, tol, s):
        """The ``want`` most negative eigenpairs, all of which lie below -s < 0: s doubles until
        H + s I has no negative direction (every eigenvalue >= -s, by inertia); shift-invert at
        -2 s then meets the negative eigenvalues (distance < 2 s) before any positive one
        (distance > 2 s). Returns only negative pairs ([] if none is found)."""
        ones = self.A.createVecRight()
        ones.set(1.0)
        s = s if s > 0 else 1e-12 * float(self.diag or 1.0)
        try:
            for _ in range(80):
                if self.shifted_inertia(s, ones).negative == 0:
                    break
                s *= 2.0
            else:
                return []
        finally:
            ones.destroy()
        return [m for m in self._nearest(want, tol, target=-2.0 * s) if m[0] < 0]

    def _nearest(self, nev, tol, target=0.0):
        from slepc4py import SLEPc

        eps = SLEPc.EPS().create(self.comm)
        if self.multipliers:  # S x = lambda x as the pencil (H, diag(mask))
            if self._mask_matrix is None:
                from leafshell.solve.saddle import mask_matrix

                self._mask_matrix = mask_matrix(self.A, self.multiplier_mask())
            eps.setOperators(self.A, self._mask_matrix)
            eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
        else:
            eps.setOperators(self.A)
            eps.setProblemType(SLEPc.EPS.ProblemType.HEP)
        eps.setDimensions(nev, max(2 * nev + 1, nev + 8))
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
        eps.setTarget(target)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)
        ksp = st.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("cholesky")
        ksp.getPC().setFactorSolverType("mumps")
        eps.setTolerances(tol, 200)
        eps.setOptionsPrefix("leafshell_eps_")
        eps.setFromOptions()
        shared = self.reuse_for_modes and eps.getTarget() == 0.0
        if shared:
            st.setKSP(self.ksp)  # shift 0: the operator is H itself, already factored
        modes = []
        vr = self.A.createVecRight()
        try:
            eps.setUp()  # factors H - target I
            if not shared:
                checked_factor(st.getKSP())
            eps.solve()
            for i in range(eps.getConverged()):  # (a pencil's vectors are purified with the ST's solver)
                val = eps.getEigenpair(i, vr)
                modes.append((float(np.real(val)), _to_dof_array(self.problem, vr)))
        finally:
            if shared:  # give the EPS a KSP of its own again, or destroying it resets ours
                own = PETSc.KSP().create(self.comm)
                st.setKSP(own)
                own.destroy()
            vr.destroy()
        eps.destroy()
        modes.sort(key=lambda m: m[0])
        return modes

    def destroy(self):
        """Free the matrices, factorisations and vectors (collective)."""
        for obj in (self.ksp, self.A, self._shifted, self._shift_ksp, self._mask, self._mask_matrix, self._relax):
            if obj is not None:
                obj.destroy()


def _dirichlet_rows(problem) -> np.ndarray:
    """Owned local row indices of the Dirichlet dofs (unrolled)."""
    rows = []
    for bc in problem.bcs:
        dofs, first_ghost = bc.dof_indices()
        rows.append(dofs[:first_ghost])
    return np.unique(np.concatenate(rows)).astype(np.int32) if rows else np.zeros(0, dtype=np.int32)


def _free_diagonal_scale(A, dirichlet_rows, comm) -> float:
    """The largest |diagonal entry| over the rows that are not Dirichlet rows (1.0 if none is
    positive and finite). Collective."""
    d = A.getDiagonal()
    arr = np.abs(d.getArray(readonly=True)).copy()
    d.destroy()
    arr[dirichlet_rows] = 0.0
    arr = arr[np.isfinite(arr)]
    scale = comm.allreduce(float(arr.max()) if arr.size else 0.0, op=MPI.MAX)
    return scale if scale > 0 and np.isfinite(scale) else 1.0


def _to_dof_array(problem, vec):
    """Copy a PETSc vector into a full (owned + ghost) dof array, normalised to max |v| = 1 over
    the displacement dofs (a state's multipliers, if any, are left out of the max and the sign)."""
    f = dolfinx.fem.Function(problem.V)
    f.x.array[: len(vec.array)] = vec.array
    f.x.scatter_forward()
    for bc in problem.bcs:
        bc.set(f.x.array)
    n_owned = len(vec.array)
    a = f.x.array[:n_owned].copy()
    if getattr(problem, "multipliers", 0):
        from leafshell.solve.saddle import multiplier_dofs

        a[multiplier_dofs(problem)] = 0.0
    i = int(np.argmax(np.abs(a))) if n_owned else 0
    local = (float(abs(a[i])) if n_owned else 0.0, problem.comm.rank)
    m, owner = problem.comm.allreduce(local, op=MPI.MAXLOC)
    sign = problem.comm.bcast(float(np.sign(a[i])) if problem.comm.rank == owner else None, root=owner)
    return f.x.array * (sign / m) if m > 0 else f.x.array.copy()
