"""Run the verification cases and print them as a table or JSON."""

from __future__ import annotations

import json
import sys
import time

from leafshell.verify import (cantilever, compile_time, consistency, convergence, patch, scordelis_lo, semicylinder,
                              stretched)

# case name -> (module, models it applies to)
CASES = {
    "patch": (patch, ("naghdi", "koiter", "fvk")),
    "consistency": (consistency, ("naghdi", "koiter", "fvk", "koiter-hhj")),
    "cantilever": (cantilever, ("naghdi", "koiter", "koiter-hhj")),
    "semicylinder": (semicylinder, ("naghdi", "koiter", "koiter-hhj")),
    "scordelis_lo": (scordelis_lo, ("naghdi", "koiter", "koiter-hhj")),
    "stretched": (stretched, ("naghdi", "koiter", "koiter-hhj")),
    "convergence": (convergence, ("naghdi", "koiter")),
    "compile": (compile_time, ("naghdi", "koiter", "fvk")),
}
FULL_ONLY = {"compile"}  # run with --full or when asked for by --case


def run_cases(*, quick=True, models=None, cases=None, progress=None):
    """Run the selected verification cases. Collective on COMM_WORLD (every rank runs every case).

    Args:
        quick: the coarse meshes (False: the finer ones); also leaves out the full-only cases
            (compile) unless ``cases`` names them.
        models: the model names to run (None: every model a case applies to).
        cases: the case names to run (None: all of them, see CASE_NAMES).
        progress: a callable taking one line of text after each case and model (None: quiet).

    Returns:
        The CaseResult rows in case order; the caller checks ``regressed``.
    """
    out = []
    for name, (module, applies) in CASES.items():
        if cases and name not in cases:
            continue
        if not cases and quick and name in FULL_ONLY:
            continue
        for model in applies:
            if models and model not in models:
                continue
            t0 = time.perf_counter()
            results = module.run(model, quick=quick)
            out.extend(results)
            if progress:
                progress(f"{name} [{model}]: {sum(r.passed for r in results)}/{len(results)} passed "
                         f"in {time.perf_counter() - t0:.1f} s")
    return out


def format_table(results) -> str:
    """The results as the table ``leafshell verify`` prints.

    Args:
        results: CaseResult rows.

    Returns:
        One line per row (known failures marked NO*), then a count of passed and failed.
    """
    head = f"{'case':<52} {'model':<10} {'value':>12} {'reference':>11} {'rel_error':>10} {'pass':>5} {'s':>6}"
    lines = [head, "-" * len(head)]
    for r in results:
        verdict = "yes" if r.passed else ("NO*" if r.known else "NO")
        lines.append(f"{r.case:<52} {r.model:<10} {r.value:>12.6g} {r.reference:>11.6g} {r.rel_error:>10.2e} "
                     f"{verdict:>5} {r.seconds:>6.1f}" + (f"  {r.note}" if r.note else ""))
    n_pass = sum(r.passed for r in results)
    known = [r for r in results if r.known and not r.passed]
    where = ", ".join(sorted({r.known for r in known}))
    lines.append(f"{n_pass} passed, {len(results) - n_pass} failed"
                 + (f" ({len(known)} of them known, marked NO*: {where})" if known else ""))
    return "\n".join(lines)


def main(quick=True, as_json=False, models=None, cases=None, comm=None):
    """``leafshell verify``: run the cases and print the table or JSON on rank 0. Collective.

    Args:
        quick: as :func:`run_cases`.
        as_json: print JSON rows instead of the table.
        models: as :func:`run_cases`.
        cases: as :func:`run_cases`.
        comm: the communicator whose rank 0 prints (None: COMM_WORLD).

    Returns:
        The exit code: 0 unless a row regressed (failed without being a known failure), else 1.
    """
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    say = (lambda m: print(m, file=sys.stderr, flush=True)) if comm.rank == 0 and not as_json else None
    results = run_cases(quick=quick, models=models, cases=cases, progress=say)
    if comm.rank == 0:
        if as_json:
            keys = ("case", "model", "value", "reference", "rel_error", "passed", "known", "seconds")
            print(json.dumps([{k: r.as_dict()[k] for k in keys} | {"note": r.note} for r in results], indent=1))
        else:
            print(format_table(results))
    return 0 if not any(r.regressed for r in results) else 1
