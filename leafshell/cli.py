"""Command line: ``leafshell info | verify | run | sweep | plot | estimate`` (``leafshell COMMAND --help`` for options).

PETSc options (e.g. ``-leafshell_snes_monitor``) may follow the leafshell arguments; they are
passed to PETSc unchanged.
"""

from __future__ import annotations

import argparse
import sys


def _parser():
    from leafshell.errors import EXIT_CODES_HELP
    from leafshell.leaf.option_table import help_text
    from leafshell.shell.models import MODEL_NAMES
    from leafshell.verify import CASE_NAMES

    raw = argparse.RawDescriptionHelpFormatter
    p = argparse.ArgumentParser(prog="leafshell", description="Incompatible thin shells and drying leaves (FEniCSx).",
                                epilog=EXIT_CODES_HELP, formatter_class=raw)
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="versions of leafshell, dolfinx, PETSc, SLEPc, gmsh, MPI; MUMPS present?")
    v = sub.add_parser("verify", help="run the verification suite (patch tests, benchmarks, convergence)")
    speed = v.add_mutually_exclusive_group()
    speed.add_argument("--quick", action="store_true", default=True, help="coarse meshes (default)")
    speed.add_argument("--full", dest="quick", action="store_false", help="finer meshes")
    v.add_argument("--json", action="store_true", help="print one JSON list instead of a table")
    v.add_argument("--model", action="append", choices=MODEL_NAMES,
                   help="restrict to a model (koiter-hhj: koiter with HHJ bending and the blended Regge membrane)")
    v.add_argument("--case", action="append", choices=CASE_NAMES, metavar="CASE",
                   help="restrict to a case (repeatable): " + ", ".join(CASE_NAMES))
    r = sub.add_parser("run", help="run the drying-leaf scenario (default: the paper's Fig. 3 leaf)",
                       description="Run the drying-leaf scenario (default: the paper's Fig. 3 leaf) into one folder.",
                       epilog="options (KEY = default unit  meaning; allowed values), as in docs/options.md:\n"
                              + help_text() + "\n\n" + EXIT_CODES_HELP
                              + "\n\nWhat a run folder guarantees: docs/reliability.md.", formatter_class=raw)
    r.add_argument("config", nargs="?", help="TOML file of options (at top level or under [leaf])")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="set an option (listed below), e.g. --set E_v=3000; repeatable, applied after the file")
    r.add_argument("--out", default="results/leaf", help="output folder (default results/leaf)")
    again = r.add_mutually_exclusive_group()
    again.add_argument("--restart", action="store_true",
                       help="resume the run in --out from its checkpoint (same options; eps0_max may be raised)")
    again.add_argument("--overwrite", action="store_true", help="replace the run that --out holds")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    sw = sub.add_parser("sweep", help="a grid of leaf runs as an MPI task farm (resumable), one table and picture",
                        epilog="exit codes: 0 every point ran, 2 bad sweep file, 3 a point failed (see its error.json)",
                        formatter_class=raw)
    sw.add_argument("sweep_file", help="SWEEP.toml with [sweep] out, ranks_per_run; [base]; [grid]")
    sw.add_argument("--quiet", action="store_true", help="no progress lines")
    pl = sub.add_parser("plot", help="(re)draw the pictures of a run folder")
    pl.add_argument("run_dir")
    es = sub.add_parser("estimate", help="estimate a finished run's discretisation error again (summary.json's "
                        "error_estimate: its end state relaxed on the mesh refined once)")
    es.add_argument("run_dirs", nargs="+", metavar="RUN")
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


def main(argv=None, *, observers=()) -> int:
    """The command line on ``argv`` (default sys.argv[1:]); returns the exit code. ``observers``:
    ContinuationObservers (leafshell.solve.observer) given to every run of ``run`` and ``sweep``."""
    from leafshell.runtime.jit_cache import ensure_home

    ensure_home()  # before anything starts ADIOS2, which crashes without HOME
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

        return runner.main(quick=args.quick, as_json=args.json, models=args.model, cases=args.case)
    if args.command == "run":
        return _guarded("leafshell run", lambda a: _run(a, observers), args)
    if args.command == "sweep":
        return _guarded("leafshell sweep", lambda a: _sweep(a, observers), args)
    if args.command == "plot":
        return _guarded("leafshell plot", _plot, args)
    if args.command == "estimate":
        return _guarded("leafshell estimate", _estimate, args)
    return 2


def _run(args, observers=()) -> int:
    from mpi4py import MPI

    from leafshell.errors import EXIT_STABLE, EXIT_UNSTABLE, agree
    from leafshell.leaf import config as leaf_config
    from leafshell.leaf.run import run_leaf

    cfg = agree(MPI.COMM_WORLD, leaf_config.load, args.config, args.set)
    agree(MPI.COMM_WORLD, _check_form_cache)
    summary = run_leaf(cfg, args.out, restart=args.restart, overwrite=args.overwrite, progress=not args.quiet,
                       observers=observers)
    return EXIT_STABLE if summary["stable"] else EXIT_UNSTABLE


def _sweep(args, observers=()) -> int:
    from mpi4py import MPI

    from leafshell.leaf import sweep
    from leafshell.errors import EXIT_FAILED, agree

    sw = agree(MPI.COMM_WORLD, sweep.load, args.sweep_file)
    agree(MPI.COMM_WORLD, _check_form_cache)
    rows = sweep.run_sweep(sw, progress=not args.quiet, observers=observers)
    return 0 if all(r["status"] != "failed" for r in rows) else EXIT_FAILED


def _estimate(args) -> int:
    from mpi4py import MPI

    from leafshell.leaf.estimate_again import estimate_again

    say = print if MPI.COMM_WORLD.rank == 0 else (lambda *a: None)
    for run_dir in args.run_dirs:
        estimate_again(run_dir, MPI.COMM_WORLD, say=say)
    return 0


def _check_form_cache():
    """UserError if the form compiler's cache folder cannot be written (before any work)."""
    from leafshell.errors import UserError
    from leafshell.runtime.compat import dolfinx, jit_options
    from leafshell.runtime.jit_cache import check_cache_dir

    problem = check_cache_dir(jit_options().get("cache_dir", dolfinx.jit.get_options()["cache_dir"]))
    if problem:
        raise UserError(f"{problem}: set XDG_CACHE_HOME to a folder you can write")


def _plot(args) -> int:
    from pathlib import Path

    from leafshell.errors import UserError
    from leafshell.io.run_files import PATH_FILE, check_path
    from leafshell.leaf.run_folder import lock
    from leafshell.plot.run_plots import plot_run

    if not (Path(args.run_dir) / PATH_FILE).is_file():
        raise UserError(f"{args.run_dir} is not a run folder (no {PATH_FILE})")
    try:
        check_path(args.run_dir)  # a damaged path.h5: named, nothing drawn
    except ValueError as exc:
        raise UserError(str(exc)) from None
    with lock(args.run_dir, what="plot", check=False):  # not while a run writes there; a read-only folder: one line
        for p in plot_run(args.run_dir):
            print(p)
    return 0


def _guarded(name: str, command, args) -> int:
    """Run ``command(args)`` and turn its failures into exit codes (leafshell.errors): a
    UserError is one line and exit 2, a failed computation its reason and exit 3, printed by
    rank 0; an OSError (e.g. a full disk) one line and exit 3. Anything else is a bug: its
    traceback, then exit 3. Under MPI a failure that may be on one rank only stops every rank
    (MPI_Abort), so none is left waiting."""
    import traceback

    from mpi4py import MPI

    from leafshell.errors import EXIT_FAILED, EXIT_USAGE, ComputationFailed, UserError
    from leafshell.solve.continuation import ContinuationError
    from leafshell.solve.newton import NotConverged

    comm = MPI.COMM_WORLD
    tell = (lambda text: print(text, file=sys.stderr, flush=True)) if comm.rank == 0 else (lambda text: None)
    word = name.split()[-1] + ": "

    def text(exc):  # 'leafshell sweep: sweep: ...' reads 'leafshell sweep: ...'
        msg = str(exc)
        return msg[len(word):] if msg.startswith(word) else msg

    try:
        return command(args)
    except UserError as exc:
        tell(f"{name}: {text(exc)}")
        return EXIT_USAGE
    except (ComputationFailed, ContinuationError, NotConverged) as exc:
        tell(f"{name}: computation failed: {text(exc)}")
        return EXIT_FAILED
    except OSError as exc:  # e.g. a full disk: files are replaced atomically, the checkpoint stays
        print(f"{name}: cannot go on: {_one_line(exc)}", file=sys.stderr, flush=True)
        if comm.size > 1:
            comm.Abort(EXIT_FAILED)  # it may have happened on one rank only
        return EXIT_FAILED
    except Exception:  # noqa: BLE001 (a bug: show it, and never leave a rank waiting)
        traceback.print_exc()
        sys.stderr.flush()
        if comm.size > 1:
            comm.Abort(EXIT_FAILED)
        return EXIT_FAILED


def _one_line(exc) -> str:
    """An OSError as 'file: reason' ('[Errno 28] No space left on device: path'), any message on one line."""
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
