"""MUMPS LDL^T factorisations whose failures are never used: the inertia of a factored
matrix, a workspace shortage redone with a larger margin, any other failure an error.

In parallel MUMPS's dynamic scheduling and delayed pivots can need more workspace than the
analysis estimated, and that varies from one launch to the next: such a factorisation is
redone with a new analysis and the margin ICNTL(14) doubled (up to WORKSPACE_RETRIES times).
Any other MUMPS error raises FactorisationFailed. leafshell.solve.stability's Hessian
factors through here.
"""

from __future__ import annotations

from dataclasses import dataclass

from petsc4py import PETSc


@dataclass
class Inertia:
    """Counts of negative, zero and positive pivots of the constrained Hessian (with
    multipliers: of the energy's Hessian, the multipliers' own pivots taken off).

    Attributes:
        negative: the number of negative pivots, the same on every rank.
        zero: the number of zero pivots, the same on every rank.
        positive: the number of positive pivots, the same on every rank.
    """

    negative: int
    zero: int
    positive: int

    @property
    def stable(self) -> bool:
        """True when there is no negative and no zero direction."""
        return self.negative == 0 and self.zero == 0



# MUMPS INFOG(1) errors that a larger workspace margin (ICNTL(14), in %) cures: in parallel,
# MUMPS's dynamic scheduling and delayed pivots can need more than the analysis estimated,
# and that varies from one launch to the next
WORKSPACE_ERRORS = (-8, -9, -11, -12, -14, -15, -17, -20)
WORKSPACE_RETRIES = 4  # the margin doubles each time


class FactorisationFailed(RuntimeError):
    """MUMPS could not factor the matrix (its INFOG(1) error code in the message)."""


def factor_inertia(ksp, A, multipliers: int = 0) -> Inertia:
    """Factor A with the KSP's MUMPS Cholesky (LDL^T) PC and return its inertia (collective).
    A second call with the same matrix object and nonzero pattern reuses the analysis. The
    factor matrix reads the MUMPS options under the KSP's prefix (e.g. PREFIX_mat_mumps_icntl_7).
    A factorisation that runs out of workspace is redone (analysis included: PETSc does not
    refactor after a failure) with the margin ICNTL(14) doubled, up to WORKSPACE_RETRIES
    times; any other MUMPS failure raises FactorisationFailed: never an inertia of a failed
    factorisation. multipliers: the number of Lagrange-multiplier dofs of a saddle point whose
    multiplier block is negative definite; they are taken off the negative count, which is then
    the inertia of the reduced energy's Hessian (Haynsworth); fewer negative pivots than that
    raise FactorisationFailed (the block cannot have been negative definite).

    Args:
        ksp: a MUMPS Cholesky KSP (leafshell.solve.direct.mumps_ksp).
        A: the symmetric PETSc matrix.
        multipliers: the saddle point's multiplier dofs (0: none).

    Returns:
        The Inertia.

    Raises:
        FactorisationFailed: MUMPS failed other than by a workspace shortage, or still
            failed after WORKSPACE_RETRIES, or fewer negative pivots than multipliers.
    """
    F = _succeeded(ksp, A, setup_factor(ksp, A))
    neg, zero, pos = (int(v) for v in F.getInertia())
    if neg < multipliers:
        raise FactorisationFailed(f"{neg} negative pivots, fewer than the {multipliers} multipliers")
    return Inertia(neg - multipliers, zero, pos)


def checked_factor(ksp):
    """A factorisation another solver set up (SLEPc's shift-invert): redone as in factor_inertia
    when MUMPS ran out of workspace; FactorisationFailed on any other failure (collective)."""
    _succeeded(ksp, ksp.getOperators()[0], ksp.getPC().getFactorMatrix())


def _succeeded(ksp, A, F):
    """F, the KSP's factor of A, or its redone factor after a workspace shortage (up to
    WORKSPACE_RETRIES times, the margin doubling); FactorisationFailed if MUMPS still fails."""
    for _ in range(WORKSPACE_RETRIES):
        if F.getMumpsInfog(1) not in WORKSPACE_ERRORS:
            break
        F = _factor_again(ksp, A, margin=max(2 * F.getMumpsIcntl(14), 40))
    info = F.getMumpsInfog(1)
    if info < 0:
        raise FactorisationFailed(
            f"MUMPS LDL^T factorisation failed: INFOG(1) = {info}, INFOG(2) = {F.getMumpsInfog(2)}"
            f" (ICNTL(14) = {F.getMumpsIcntl(14)} %; see the MUMPS users' guide, error codes)")
    return F


def setup_factor(ksp, A):
    """Set up (analyse and factor) the KSP's MUMPS factorisation of A, with exact inertia
    in parallel (ICNTL(13) = 1) and null-pivot detection (ICNTL(24) = 1); collective.

    Args:
        ksp: a MUMPS KSP (LU or Cholesky).
        A: the PETSc matrix.

    Returns:
        The factor matrix: the caller must check its INFOG(1) (factor_inertia does).
    """
    ksp.setOperators(A)
    pc = ksp.getPC()
    pc.setFactorSetUpSolverType()
    F = pc.getFactorMatrix()
    if ksp.getOptionsPrefix() and not F.getOptionsPrefix():
        F.setOptionsPrefix(ksp.getOptionsPrefix())  # read at the analysis (PETSc gives it none)
    F.setMumpsIcntl(13, 1)
    F.setMumpsIcntl(24, 1)
    pc.setUp()
    return F


def _factor_again(ksp, A, margin: int):
    """A new analysis and factorisation of A with workspace margin ``margin`` (%), the KSP's
    options otherwise unchanged (the margin goes through the options database, which the
    analysis reads last, and the entry is put back afterwards)."""
    db = PETSc.Options()
    key = (ksp.getOptionsPrefix() or "") + "mat_mumps_icntl_14"
    before = db.getString(key) if db.hasName(key) else None
    db[key] = margin
    try:
        ksp.reset()
        pc = ksp.getPC()
        pc.setType("cholesky")
        pc.setFactorSolverType("mumps")
        return setup_factor(ksp, A)
    finally:
        if before is None:
            db.delValue(key)
        else:
            db[key] = before
