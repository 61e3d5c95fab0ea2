"""Command line: ``leafshell info | verify`` (``leafshell COMMAND --help`` for options).

PETSc options (e.g. ``-leafshell_snes_monitor``) may follow the leafshell arguments; they are
passed to PETSc unchanged.
"""

from __future__ import annotations

import argparse
import sys


def _parser():
    p = argparse.ArgumentParser(prog="leafshell", description="Incompatible thin shells and drying leaves (FEniCSx).")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="versions of leafshell, dolfinx, PETSc, SLEPc, gmsh, MPI; MUMPS present?")
    v = sub.add_parser("verify", help="run the verification suite (patch tests, benchmarks, convergence)")
    speed = v.add_mutually_exclusive_group()
    speed.add_argument("--quick", action="store_true", default=True, help="coarse meshes (default)")
    speed.add_argument("--full", dest="quick", action="store_false", help="finer meshes")
    v.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    v.add_argument("--model", action="append", choices=("naghdi", "koiter", "fvk"), help="restrict to a model")
    v.add_argument("--case", action="append", help="restrict to a case (patch, consistency, cantilever, semicylinder, convergence)")
    return p


def split_petsc_args(argv):
    """(leafshell args, PETSc args): PETSc options are single-dash words and their values."""
    ours, petsc = [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("-") and not a.startswith("--") and len(a) > 2:
            petsc.append(a)
            if i + 1 < len(argv) and not argv[i + 1].startswith("-"):
                petsc.append(argv[i + 1])
                i += 1
        else:
            ours.append(a)
        i += 1
    return ours, petsc


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ours, petsc = split_petsc_args(argv)
    args = _parser().parse_args(ours)
    if petsc:
        import leafshell  # noqa: F401
        import petsc4py

        petsc4py.init([sys.argv[0], *petsc])
    if args.command == "info":
        from leafshell import info

        return info.main()
    if args.command == "verify":
        from leafshell.verify import runner

        if args.case:
            unknown = set(args.case) - set(runner.CASES)
            if unknown:
                _parser().error(f"unknown case(s) {sorted(unknown)}; choose from {', '.join(runner.CASES)}")
        return runner.main(quick=args.quick, as_json=args.json, models=args.model, cases=args.case)
    return 2


if __name__ == "__main__":
    sys.exit(main())
