"""Differences between the supported dolfinx versions (0.9 to 0.11), in one place.

Everything else in leafshell imports dolfinx through here or after ``import leafshell``
and calls these helpers instead of branching on versions itself.
"""

from __future__ import annotations

import leafshell  # noqa: F401  (orders dolfinx_solver before dolfinx)

import dolfinx
import dolfinx.fem.petsc
import numpy as np

DOLFINX_VERSION = tuple(int(p) for p in dolfinx.__version__.split(".")[:2])
if DOLFINX_VERSION < (0, 9):
    raise ImportError(f"leafshell needs dolfinx >= 0.9, found {dolfinx.__version__}")


def import_dolfinx():
    """Return the dolfinx module (imported in the order the PyPI wheel requires)."""
    return dolfinx


def gmsh_model_to_mesh(model, comm, rank: int = 0, gdim: int = 2, partitioner=None):
    """Convert a gmsh model on ``rank`` to (mesh, cell_tags, facet_tags) on ``comm``.

    dolfinx 0.9 has ``dolfinx.io.gmshio.model_to_mesh`` returning a tuple;
    0.10+ has ``dolfinx.io.gmsh.model_to_mesh`` returning ``MeshData``.
    """
    kwargs = {"gdim": gdim}
    if partitioner is not None:
        kwargs["partitioner"] = partitioner
    if hasattr(dolfinx.io, "gmsh") and hasattr(dolfinx.io.gmsh, "model_to_mesh"):
        data = dolfinx.io.gmsh.model_to_mesh(model, comm, rank, **kwargs)
        return data.mesh, data.cell_tags, data.facet_tags
    from dolfinx.io import gmshio

    mesh, cell_tags, facet_tags = gmshio.model_to_mesh(model, comm, rank, **kwargs)[:3]
    return mesh, cell_tags, facet_tags


def shared_facet_partitioner():
    """A mesh partitioner with ghost mode shared_facet (needed for interior-facet integrals).

    dolfinx 0.10+ also asks for the maximum number of cells per facet (2 for a manifold)."""
    mode = dolfinx.mesh.GhostMode.shared_facet
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.mesh.create_cell_partitioner(mode, 2)
    return dolfinx.mesh.create_cell_partitioner(mode)


def petsc_vector(form):
    """A new PETSc vector compatible with a compiled linear form."""
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.fem.petsc.create_vector(form.function_spaces[0])
    return dolfinx.fem.petsc.create_vector(form)


def petsc_matrix(form):
    """A new PETSc matrix with the sparsity of a compiled bilinear form."""
    return dolfinx.fem.petsc.create_matrix(form)


def assemble_matrix(A, form, bcs=None, diag: float = 1.0):
    """Assemble a compiled bilinear form into the existing PETSc matrix ``A`` (not zeroed,
    not finalised), with Dirichlet rows and columns of ``bcs`` zeroed and ``diag`` on their
    diagonal. The keyword is ``diagonal`` in dolfinx 0.9 and ``diag`` from 0.10."""
    bcs = list(bcs) if bcs is not None else []
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.fem.petsc.assemble_matrix(A, form, bcs=bcs, diag=diag)
    return dolfinx.fem.petsc.assemble_matrix(A, form, bcs=bcs, diagonal=diag)


def function_vector(u):
    """The PETSc vector that shares memory with a dolfinx Function's dof array."""
    return u.x.petsc_vec


def scalar_type():
    return dolfinx.default_scalar_type


def versions() -> dict:
    """Versions of the stack, as strings (MUMPS as 'yes'/'no')."""
    from mpi4py import MPI
    from petsc4py import PETSc

    out = {
        "leafshell": leafshell.__version__,
        "dolfinx": dolfinx.__version__,
        "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
    }
    try:
        from slepc4py import SLEPc

        out["slepc"] = ".".join(map(str, SLEPc.Sys.getVersion()))
    except ImportError:
        out["slepc"] = "missing"
    try:
        import gmsh

        out["gmsh"] = gmsh.__version__
    except ImportError:
        out["gmsh"] = "missing"
    out["mpi"] = MPI.Get_library_version().strip().splitlines()[0]
    out["mumps"] = "yes" if has_mumps() else "no"
    out["scalar"] = str(np.dtype(dolfinx.default_scalar_type))
    return out


def has_mumps() -> bool:
    """True when PETSc can factor with MUMPS."""
    from petsc4py import PETSc

    try:
        return PETSc.Sys.hasExternalPackage("mumps")
    except AttributeError:  # very old petsc4py
        return True


def versions_line() -> str:
    v = versions()
    return ", ".join(f"{k} {v[k]}" for k in ("dolfinx", "petsc", "slepc", "gmsh", "mumps"))


def interpolation_points(V):
    """Reference interpolation points of V's element (a method in 0.9, a property later)."""
    pts = V.element.interpolation_points
    return pts() if callable(pts) else pts


def jit_options(comm=None, **overrides) -> dict:
    """Options for compiling forms: kernels optimised for this machine's CPU (-O3
    -march=native: koiter's Jacobian assembles 1.4 times as fast as with dolfinx's -O2, see
    docs/performance.md), cached per CPU model (a cache shared by machines of other CPUs, e.g.
    a cluster's home directory, never hands one their kernels); LEAFSHELL_PORTABLE_KERNELS=1
    keeps dolfinx's portable defaults. A long timeout: another process compiling the same form
    (a sweep's other group) holds its lock while it does (a process waiting for it says so,
    and takes over at once from one that died: leafshell.runtime.jit_cache.install); the locks
    a killed compile of a process without that protocol left behind are cleared first, by
    rank 0 of ``comm`` (the rank that compiles) or, without a comm, by every caller."""
    import hashlib
    import os
    import platform
    from pathlib import Path

    from leafshell.runtime.jit_cache import clear_stale_locks, install

    opts = {"timeout": 1800}
    if os.environ.get("LEAFSHELL_PORTABLE_KERNELS", "") in ("", "0"):
        try:
            with open("/proc/cpuinfo") as f:
                cpu = next((line for line in f if line.startswith(("flags", "Features"))), "")
        except OSError:
            cpu = ""
        tag = hashlib.sha1(f"{platform.machine()} {platform.processor()} {cpu}".encode()).hexdigest()[:12]
        base = Path(os.getenv("XDG_CACHE_HOME", Path.home() / ".cache")) / "fenics"
        opts.update(cffi_extra_compile_args=["-O3", "-g0", "-march=native"], cache_dir=str(base / f"native-{tag}"))
    opts = {**opts, **overrides}
    install()  # who compiles a form, and waiting for them out loud
    if comm is None or comm.rank == 0:
        clear_stale_locks(opts.get("cache_dir", dolfinx.jit.get_options()["cache_dir"]))
    return opts


def expression(expr, V):
    """A dolfinx Expression of ``expr`` at V's interpolation points."""
    return dolfinx.fem.Expression(expr, interpolation_points(V), jit_options=jit_options(comm=V.mesh.comm))


def apply_dirichlet(array, bcs):
    """Set the Dirichlet values of ``bcs`` into a dof array (owned and ghost entries)."""
    for bc in bcs:
        bc.set(array)


def has_adios2() -> bool:
    """True when dolfinx was built with ADIOS2, i.e. ``dolfinx.io.VTXWriter`` can be used."""
    for mod in (dolfinx.common, dolfinx.io, dolfinx):
        flag = getattr(mod, "has_adios2", None)
        if flag is not None:
            return bool(flag)
    return hasattr(dolfinx.io, "VTXWriter")


def vtx_writer(comm, filename, functions, engine: str = "BPFile"):
    """An open ``VTXWriter`` (collective) for Lagrange ``functions`` on one mesh.

    All functions must share the mesh and the element. The mesh is written once when the
    installed dolfinx supports ``VTXMeshPolicy.reuse`` (fixed parameter mesh), else every step.
    The caller must check :func:`has_adios2` first.
    """
    functions = list(functions)
    policy = getattr(getattr(dolfinx.io, "VTXMeshPolicy", None), "reuse", None)
    if policy is None:
        return dolfinx.io.VTXWriter(comm, str(filename), functions, engine=engine)
    return dolfinx.io.VTXWriter(comm, str(filename), functions, engine=engine, mesh_policy=policy)


def lagrange_vector_space(mesh, degree: int, dim: int):
    """Lagrange space of ``dim``-vectors of ``degree`` on ``mesh`` (any gdim)."""
    return dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (dim,)))


def geometry_degree(mesh) -> int:
    """Degree of the mesh's coordinate element (``geometry.cmaps[0]``, else ``geometry.cmap``)."""
    cmaps = getattr(mesh.geometry, "cmaps", None)
    return (cmaps[0] if cmaps else mesh.geometry.cmap).degree
