"""`leafshell info`: versions of the stack."""

from __future__ import annotations


def main() -> int:
    """Print the versions of the stack and the BLAS/LAPACK in use, one per line.

    Returns:
        The exit code 0.
    """
    from leafshell.runtime.blas import blas_line
    from leafshell.runtime.compat import versions

    v = versions()
    v["blas"] = blas_line()  # after versions(): PETSc has loaded MUMPS's BLAS/LAPACK
    width = max(map(len, v))
    for k, val in v.items():
        print(f"{k:<{width}}  {val}")
    return 0
