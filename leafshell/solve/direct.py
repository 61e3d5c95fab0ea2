"""MUMPS direct solvers as PETSc KSPs (preonly + LU or Cholesky/LDL^T), and option defaults.

Defaults are placed in PETSc's options database under a prefix where the user has not set
the option (command-line options under the same prefix win); ``place_defaults`` remembers
which entries it placed, so a later solver's defaults replace an earlier solver's but never
the user's.
"""

from __future__ import annotations

from petsc4py import PETSc

# the factorisation's MUMPS settings (options under the solver's prefix override them)
# (the ordering is MUMPS's automatic choice, AMF here: METIS factors the Fig. 3 leaf's
# Hessian within 10 % of it either way, one and two ranks)
FACTOR_DEFAULTS = {
    "mat_mumps_icntl_14": 80,  # workspace margin (%): MUMPS's 20 ran out on two ranks
    "mat_mumps_icntl_24": 1,  # null-pivot detection (also needed for the inertia)
}

_PLACED = {}  # options-database entries put there by place_defaults: {key: value as placed}


def place_defaults(prefix: str, options: dict) -> list:
    """Put ``options`` (names without the prefix) into the options database where the user
    has not set them; an entry an earlier call placed (and nobody changed since) is not the
    user's and is replaced. Returns the names placed."""
    db = PETSc.Options()
    placed = []
    for k, v in options.items():
        key = prefix + k
        if db.hasName(key) and _PLACED.get(key) != db.getString(key):
            continue  # the user's
        db[key] = v
        _PLACED[key] = db.getString(key)
        placed.append(k)
    return placed


def remove_placed(prefix: str, names) -> None:
    """Take entries placed by place_defaults out of the database again (once a solver has read
    them, so they do not leak into the next solver with the same prefix)."""
    db = PETSc.Options()
    for k in names:
        db.delValue(prefix + k)
        _PLACED.pop(prefix + k, None)


def mumps_ksp(comm, factor: str, prefix: str | None = None, defaults: dict | None = None):
    """A KSP that factors with MUMPS: factor 'lu' or 'cholesky'. With a prefix, options under
    it (e.g. -PREFIX_pc_factor_mat_solver_type) are read, after ``defaults`` are placed there;
    without a prefix, ``defaults`` are placed under a private one."""
    ksp = PETSc.KSP().create(comm)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType(factor)
    pc.setFactorSolverType("mumps")
    if prefix is None and defaults:
        prefix = "leafshell_private_factor_"
    if prefix is not None:
        if defaults:
            place_defaults(prefix, defaults)
        ksp.setOptionsPrefix(prefix)
        ksp.setFromOptions()
    return ksp
