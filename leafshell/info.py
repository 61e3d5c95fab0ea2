"""`leafshell info`: versions of the stack."""

from __future__ import annotations


def main() -> int:
    from leafshell.blas import blas_line
    from leafshell.compat import versions

    v = versions()
    v["blas"] = blas_line()  # after versions(): PETSc has loaded MUMPS's BLAS/LAPACK
    width = max(map(len, v))
    for k, val in v.items():
        print(f"{k:<{width}}  {val}")
    return 0
