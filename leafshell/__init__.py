"""leafshell: incompatible thin shells in FEniCSx, and the drying leaf built on them.

Importing leafshell orders MPI ahead of the FEniCSx bindings (the PyPI wheel
``dolfinx-solver-real`` requires ``import dolfinx_solver`` before ``dolfinx``);
version differences between dolfinx 0.9 and 0.11 live in :mod:`leafshell.compat`. It also
turns off a leaking cache of Python 3.13.0/3.13.1 that UFL triggers (:mod:`leafshell.stdlib_fix`).
"""

from leafshell.stdlib_fix import disable_singledispatchmethod_cache

disable_singledispatchmethod_cache()

try:  # PyPI stack: must come before any dolfinx import
    import dolfinx_solver  # noqa: F401
except ImportError:  # Debian / conda / source installs
    pass

__version__ = "0.1.0"
