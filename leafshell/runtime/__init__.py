"""Runtime plumbing: dolfinx versions, the form compiler's cache, MPI launch, resources, a stdlib work-around.

Nothing here knows about shells or leaves. Names are loaded on first use; those of
:mod:`leafshell.runtime.compat` import dolfinx.
"""

from leafshell.runtime.lazy import lazy_exports

_EXPORTS = {
    "dolfinx": "leafshell.runtime.compat", "DOLFINX_VERSION": "leafshell.runtime.compat",
    "assemble_matrix": "leafshell.runtime.compat", "petsc_matrix": "leafshell.runtime.compat",
    "petsc_vector": "leafshell.runtime.compat", "function_vector": "leafshell.runtime.compat",
    "jit_options": "leafshell.runtime.compat", "versions": "leafshell.runtime.compat",
    "peak_memory_mb": "leafshell.runtime.resources",
    "mpiexec_command": "leafshell.runtime.mpi_launch", "mpi_env": "leafshell.runtime.mpi_launch",
    "compat": "leafshell.runtime.compat",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
