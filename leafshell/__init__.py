"""leafshell: incompatible thin shells in FEniCSx, and the drying leaf built on them.

The public API is ``leafshell.__all__`` (and each subpackage's ``__all__``): meshes
(:mod:`leafshell.meshing`), the shell problem with its models, conditions and loads
(:mod:`leafshell.shell`), Newton, continuation and stability (:mod:`leafshell.solve`), shape
measures (:mod:`leafshell.analysis`), the drying leaf (:mod:`leafshell.leaf`), run files
(:mod:`leafshell.io`) and pictures (:mod:`leafshell.plot`). Names are loaded on first use.

Importing leafshell orders MPI ahead of the FEniCSx bindings (the PyPI wheel
``dolfinx-solver-real`` requires ``import dolfinx_solver`` before ``dolfinx``);
version differences between dolfinx 0.9 and 0.11 live in :mod:`leafshell.runtime.compat`. It
also turns off a leaking cache of Python 3.13.0/3.13.1 that UFL triggers
(:mod:`leafshell.runtime.stdlib_fix`).
"""

from leafshell.runtime.stdlib_fix import disable_singledispatchmethod_cache

disable_singledispatchmethod_cache()

try:  # PyPI stack: must come before any dolfinx import
    import dolfinx_solver  # noqa: F401
except ImportError:  # Debian / conda / source installs
    pass

from leafshell.runtime.lazy import lazy_exports  # noqa: E402

__version__ = "0.1.0"

_EXPORTS = {
    # meshes of parameter domains
    "rectangle": "leafshell.meshing", "disc": "leafshell.meshing", "mesh_from_gmsh": "leafshell.meshing",
    # the shell problem
    "ShellProblem": "leafshell.shell", "Material": "leafshell.shell", "ReferenceSurface": "leafshell.shell",
    "MODEL_NAMES": "leafshell.shell",
    "Clamped": "leafshell.shell", "SimplySupported": "leafshell.shell", "Symmetry": "leafshell.shell",
    "FixedComponents": "leafshell.shell", "FreeFloating": "leafshell.shell",
    "EdgeForce": "leafshell.shell", "EdgeMoment": "leafshell.shell", "PointForce": "leafshell.shell",
    "Pressure": "leafshell.shell", "SurfaceForce": "leafshell.shell",
    "evaluate": "leafshell.shell", "transfer_state": "leafshell.shell",
    # solving
    "NewtonSolver": "leafshell.solve", "NotConverged": "leafshell.solve", "Continuation": "leafshell.solve",
    "ContinuationOptions": "leafshell.solve", "ContinuationError": "leafshell.solve", "Path": "leafshell.solve",
    "Hessian": "leafshell.solve", "load_loop": "leafshell.solve",
    # shapes
    "SurfaceSample": "leafshell.analysis", "measure_all": "leafshell.analysis", "classify": "leafshell.analysis",
    # the drying leaf
    "LeafConfig": "leafshell.leaf", "load_config": "leafshell.leaf", "run_leaf": "leafshell.leaf",
    "build_leaf": "leafshell.leaf",
    # run files and errors
    "read_path": "leafshell.io", "UserError": "leafshell.errors", "ComputationFailed": "leafshell.errors",
}
__all__ = ["__version__", *_EXPORTS]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
