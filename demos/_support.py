"""What the figure demos (demos/fig*.py) share: their options, their checks, their exit.

Every demo has a coarse mode (``--coarse``: small meshes and short paths, run by the tests,
asserting the figure's qualitative result) and a full mode (the figure's parameters). Leaves
run one after the other on the whole communicator (so ``mpiexec -n N python demos/...``
works); a leaf whose folder already holds a summary written with the same configuration is
not run again, so an interrupted demo resumes (leafshell.leaf.sweep.run_leaves).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field

from leafshell.analysis import CURLS, contradicts  # noqa: F401  (CURLS: the curling modes, for the demos)


def parser(doc: str, name: str, coarse: str = "small meshes and short paths") -> argparse.ArgumentParser:
    """Options of every demo: --coarse (``coarse`` says what it runs), --out (default results/NAME), --quiet."""
    p = argparse.ArgumentParser(description=doc.strip().split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=doc)
    p.add_argument("--coarse", action="store_true",
                   help=f"{coarse} (what the tests run); asserts the qualitative result")
    p.add_argument("--out", default=f"results/{name}", help=f"output folder (default results/{name})")
    p.add_argument("--quiet", action="store_true", help="no progress lines from the leaf runs")
    return p


@dataclass
class Checks:
    """Qualitative results a demo asserts (coarse mode): each printed; failed() says if any failed."""

    results: list = field(default_factory=list)

    def expect(self, ok: bool, what: str) -> bool:
        self.results.append((bool(ok), what))
        return bool(ok)

    def report(self, say=print) -> None:
        for ok, what in self.results:
            say(f"  check {'ok    ' if ok else 'FAILED'} {what}")

    def failed(self) -> list[str]:
        return [what for ok, what in self.results if not ok]


def against_paper(paper: str, summary: dict, where: str) -> str | None:
    """The one line a demo prints where the paper's mode and leafshell's differ; not a check.

    Args:
        paper: what the paper reports there: 'curls' or 'folds'.
        summary: leafshell's run (its mode, fold_angle and curl_angle).
        where: the point, e.g. 'B_v/B_l 12.3, h/W 0.001'.

    Returns:
        'WHERE -- paper: folds; leafshell: C-curl (fold angle X, curl angle Y rad)', or None
        when leafshell's mode is what the paper reports.
    """
    mode = summary.get("mode")
    if mode is not None and not contradicts(paper, mode):
        return None
    return (f"  {where} -- paper: {paper}; leafshell: {mode} (fold angle {number(summary.get('fold_angle')):.3g}, "
            f"curl angle {number(summary.get('curl_angle')):.3g} rad)")


def number(value) -> float:
    """A summary's or row's number, NaN where it has none (a failed run, an older summary)."""
    return float("nan") if value is None else float(value)


def finish(checks: Checks, coarse: bool, comm=None) -> int:
    """Print the checks; in coarse mode return 1 (the exit status) if any failed."""
    from mpi4py import MPI

    comm = comm or MPI.COMM_WORLD
    if comm.rank == 0 and checks.results:
        checks.report()
    bad = checks.failed()
    return 1 if (coarse and bad) else 0


def main_exit(main) -> None:
    """sys.exit(main()) for a demo's ``if __name__ == '__main__'``."""
    sys.exit(main())
