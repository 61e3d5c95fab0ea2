"""Timing of the pieces of one Newton iteration (shared by the benchmark scripts)."""

from __future__ import annotations

import statistics
import time


def timed(fn, repeat, comm):
    """Median wall seconds of fn() over ``repeat`` calls (ranks synchronised)."""
    out = []
    for _ in range(repeat):
        comm.barrier()
        t0 = time.perf_counter()
        fn()
        comm.barrier()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def newton_pieces(problem, repeat=3, hessian=None) -> dict:
    """Seconds of the pieces of one exact Newton iteration at the problem's current state, as
    the solver does them: residual assembly, Hessian (Jacobian) assembly, MUMPS LDL^T
    refactorisation (numeric, the symbolic analysis kept, as every refactorisation of a run)
    and the triangular solves; 'iteration' is their sum."""
    from leafshell.runtime import function_vector
    from leafshell.solve import Hessian, setup_factor

    comm = problem.comm
    h = hessian or Hessian(problem)
    h.factor()
    b = problem.assemble_residual(None)
    x = function_vector(problem.q).duplicate()

    def assemble():
        h.invalidate()
        h.assemble()

    diag = h.A.getDiagonal()

    def refactor():
        h.A.setDiagonal(diag)  # the same values, a new state for PETSc: a numeric refactorisation
        setup_factor(h.ksp, h.A)

    out = {"residual assembly": timed(lambda: problem.assemble_residual(b), repeat, comm),
           "jacobian assembly": timed(assemble, repeat, comm)}
    h.factor()  # (the assemblies forgot the factor's state)
    out["LDL^T factorisation (MUMPS)"] = timed(refactor, repeat, comm)
    out["triangular solves"] = timed(lambda: h.solve(b, x), repeat, comm)
    out["iteration"] = sum(out.values())
    for v in (b, x, diag):
        v.destroy()
    if hessian is None:
        h.destroy()
    return out


def jacobian_split(problem, repeat=3) -> dict:
    """Seconds of assembling the Jacobian's integrals of each kind alone (cells, exterior
    facets, interior facets, vertices) into the Hessian's matrix, at the current state."""
    import ufl

    from leafshell.runtime import assemble_matrix, dolfinx, jit_options, petsc_matrix

    comm = problem.comm
    J = problem._jacobian_ufl
    A = petsc_matrix(problem.jacobian_form)
    out = {}
    for kind in ("cell", "exterior_facet", "interior_facet", "vertex"):
        integrals = J.integrals_by_type(kind)
        if not integrals:
            continue
        form = dolfinx.fem.form(ufl.Form(integrals), jit_options=jit_options(comm=comm))

        def one():
            A.zeroEntries()
            assemble_matrix(A, form)
            A.assemble()

        out[kind.replace("_", " ") + "s"] = timed(one, repeat, comm)
    A.destroy()
    return out
