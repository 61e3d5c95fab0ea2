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


def parser(doc: str, name: str) -> argparse.ArgumentParser:
    """Options of every demo: --coarse, --out (default results/NAME), --quiet."""
    p = argparse.ArgumentParser(description=doc.strip().split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=doc)
    p.add_argument("--coarse", action="store_true",
                   help="small meshes and short paths (what the tests run); asserts the qualitative result")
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
