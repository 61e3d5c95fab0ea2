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
    """The dolfinx module, imported in the order the PyPI wheel requires.

    Returns:
        The dolfinx module.
    """
    return dolfinx


def gmsh_model_to_mesh(model, comm, rank: int = 0, gdim: int = 2, partitioner=None):
    """Convert a gmsh model on ``rank`` to a dolfinx mesh on ``comm``. Collective.

    dolfinx 0.9 has ``dolfinx.io.gmshio.model_to_mesh`` returning a tuple;
    0.10+ has ``dolfinx.io.gmsh.model_to_mesh`` returning ``MeshData``.

    Args:
        model: the gmsh model (``gmsh.model``), meshed on ``rank``; other ranks pass theirs too.
        comm: MPI communicator of the mesh.
        rank: the rank that holds the meshed model.
        gdim: geometric dimension of the mesh.
        partitioner: a dolfinx cell partitioner (None: dolfinx's default, ghost mode none;
            see :func:`shared_facet_partitioner`).

    Returns:
        (mesh, cell_tags, facet_tags) from the model's physical groups.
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

    dolfinx 0.10+ also asks for the maximum number of cells per facet (2 for a manifold).

    Returns:
        The partitioner, for ``partitioner=`` of :func:`gmsh_model_to_mesh`.
    """
    mode = dolfinx.mesh.GhostMode.shared_facet
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.mesh.create_cell_partitioner(mode, 2)
    return dolfinx.mesh.create_cell_partitioner(mode)


def petsc_vector(form):
    """A new PETSc vector compatible with a compiled linear form. Collective.

    Args:
        form: a compiled (dolfinx.fem.form) linear form.

    Returns:
        The PETSc Vec (ghosted); the caller destroys it.
    """
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.fem.petsc.create_vector(form.function_spaces[0])
    return dolfinx.fem.petsc.create_vector(form)


def petsc_matrix(form):
    """A new PETSc matrix with the sparsity of a compiled bilinear form. Collective.

    Args:
        form: a compiled (dolfinx.fem.form) bilinear form.

    Returns:
        The PETSc Mat, not assembled; the caller destroys it.
    """
    return dolfinx.fem.petsc.create_matrix(form)


def assemble_matrix(A, form, bcs=None, diag: float = 1.0):
    """Assemble a compiled bilinear form into an existing PETSc matrix. Collective.

    The keyword is ``diagonal`` in dolfinx 0.9 and ``diag`` from 0.10.

    Args:
        A: the PETSc Mat (e.g. from :func:`petsc_matrix`); it is added to, not zeroed: the
            caller zeroes it before and calls ``A.assemble()`` after.
        form: the compiled bilinear form.
        bcs: Dirichlet conditions whose rows and columns are zeroed (None: none).
        diag: the value put on the diagonal of those rows.

    Returns:
        What dolfinx's ``assemble_matrix`` returns (the matrix ``A``).
    """
    bcs = list(bcs) if bcs is not None else []
    if DOLFINX_VERSION >= (0, 10):
        return dolfinx.fem.petsc.assemble_matrix(A, form, bcs=bcs, diag=diag)
    return dolfinx.fem.petsc.assemble_matrix(A, form, bcs=bcs, diagonal=diag)


def function_vector(u):
    """The PETSc vector that shares memory with a dolfinx Function's dof array.

    Args:
        u: a dolfinx Function.

    Returns:
        The PETSc Vec on the Function's array (ghosted), owned by the Function: do not destroy it.
    """
    return u.x.petsc_vec


def scalar_type():
    """dolfinx's scalar type (numpy float64 for a real PETSc build).

    Returns:
        ``dolfinx.default_scalar_type``.
    """
    return dolfinx.default_scalar_type


def versions() -> dict:
    """Versions of the stack. Local (no communication).

    Returns:
        {name: version string} for leafshell, dolfinx, petsc, slepc and gmsh ('missing' if
        not installed), mpi (the library's first line), mumps ('yes'/'no') and scalar (the
        dtype name).
    """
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
    """Whether PETSc can factor with MUMPS.

    Returns:
        True when PETSc was built with MUMPS (also with a petsc4py too old to tell).
    """
    from petsc4py import PETSc

    try:
        return PETSc.Sys.hasExternalPackage("mumps")
    except AttributeError:  # very old petsc4py
        return True


def versions_line() -> str:
    """The versions that decide a run's numbers, on one line.

    Returns:
        'dolfinx X, petsc X, slepc X, gmsh X, mumps yes|no'.
    """
    v = versions()
    return ", ".join(f"{k} {v[k]}" for k in ("dolfinx", "petsc", "slepc", "gmsh", "mumps"))


def interpolation_points(V):
    """Reference interpolation points of V's element (a method in 0.9, a property later).

    Args:
        V: a dolfinx FunctionSpace.

    Returns:
        (points, tdim) array of the points on the reference cell.
    """
    pts = V.element.interpolation_points
    return pts() if callable(pts) else pts


def jit_options(comm=None, **overrides) -> dict:
    """Options for compiling forms (``jit_options=`` of dolfinx.fem.form).

    Kernels optimised for this machine's CPU (-O3 -march=native: koiter's Jacobian assembles
    1.4 times as fast as with dolfinx's -O2, see docs/performance.md), cached per CPU model (a
    cache shared by machines of other CPUs, e.g. a cluster's home directory, never hands one
    their kernels); LEAFSHELL_PORTABLE_KERNELS=1 keeps dolfinx's portable defaults. A long
    timeout: another process compiling the same form (a sweep's other group) holds its lock
    while it does (a process waiting for it says so, and takes over at once from one that
    died: leafshell.runtime.jit_cache.install); the locks a killed compile of a process
    without that protocol left behind are cleared first (leafshell.runtime.jit_cache).

    Args:
        comm: the communicator of the forms: only its rank 0 (the rank that compiles) clears
            stale locks (None: every caller does).
        **overrides: options that replace the defaults (e.g. ``timeout``, ``cache_dir``).

    Returns:
        The options dict.
    """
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
    """A dolfinx Expression of ``expr`` at V's interpolation points (compiles it; collective).

    Args:
        expr: a UFL expression of the value shape of V.
        V: the dolfinx FunctionSpace to interpolate into.

    Returns:
        The dolfinx.fem.Expression, for ``Function.interpolate``.
    """
    return dolfinx.fem.Expression(expr, interpolation_points(V), jit_options=jit_options(comm=V.mesh.comm))


def apply_dirichlet(array, bcs):
    """Set the Dirichlet values of ``bcs`` into a dof array (owned and ghost entries).

    Args:
        array: a dof array (e.g. ``u.x.array``), changed in place.
        bcs: dolfinx DirichletBCs on that array's space.
    """
    for bc in bcs:
        bc.set(array)


def has_adios2() -> bool:
    """Whether dolfinx was built with ADIOS2.

    Returns:
        True when ``dolfinx.io.VTXWriter`` can be used.
    """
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

    Args:
        comm: the functions' communicator.
        filename: the .bp folder to write.
        functions: the dolfinx Functions written at each ``write(t)``.
        engine: the ADIOS2 engine.

    Returns:
        The VTXWriter; the caller closes it.
    """
    functions = list(functions)
    policy = getattr(getattr(dolfinx.io, "VTXMeshPolicy", None), "reuse", None)
    if policy is None:
        return dolfinx.io.VTXWriter(comm, str(filename), functions, engine=engine)
    return dolfinx.io.VTXWriter(comm, str(filename), functions, engine=engine, mesh_policy=policy)


def lagrange_vector_space(mesh, degree: int, dim: int):
    """Lagrange space of ``dim``-vectors of ``degree`` on ``mesh`` (any gdim). Collective.

    Args:
        mesh: the dolfinx mesh.
        degree: the Lagrange degree.
        dim: the number of components.

    Returns:
        The dolfinx FunctionSpace.
    """
    return dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (dim,)))


def geometry_degree(mesh) -> int:
    """Degree of the mesh's coordinate element (``geometry.cmaps[0]``, else ``geometry.cmap``).

    Args:
        mesh: the dolfinx mesh.

    Returns:
        The degree (1 for straight cells).
    """
    cmaps = getattr(mesh.geometry, "cmaps", None)
    return (cmaps[0] if cmaps else mesh.geometry.cmap).degree
