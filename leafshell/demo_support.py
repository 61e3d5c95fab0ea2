"""What the figure demos (demos/fig*.py) share: options, running a set of leaves, checks.

Every demo has a coarse mode (``--coarse``: small meshes and short paths, run by the tests,
asserting the figure's qualitative result) and a full mode (the figure's parameters). Leaves
run one after the other on the whole communicator (so ``mpiexec -n N python demos/...``
works); a leaf whose folder already holds a summary written with the same configuration is
not run again, so an interrupted demo resumes.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

from leafshell.leaf.config import LeafConfig, validate

# the paper's Fig. 3 leaf moduli: E_v / E_l = 1000 / 30
E_L = 30.0


def parser(doc: str, name: str) -> argparse.ArgumentParser:
    """Options of every demo: --coarse, --out (default results/NAME), --quiet."""
    p = argparse.ArgumentParser(description=doc.strip().split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=doc)
    p.add_argument("--coarse", action="store_true",
                   help="small meshes and short paths (what the tests run); asserts the qualitative result")
    p.add_argument("--out", default=f"results/{name}", help=f"output folder (default results/{name})")
    p.add_argument("--quiet", action="store_true", help="no progress lines from the leaf runs")
    return p


def stiffness_ratio(c: LeafConfig) -> float:
    """B_v/B_l = (E_v pi R^4 / 4) / (E_l h^3 W / 12) of c's cylinder midvein (c.midvein must
    be 'cylinder')."""
    from leafshell.leaf.physics import stiffness_ratio as ratio

    return ratio(R=c.R, E_v=c.E_v, E_l=c.E_l, h=c.h, W=c.W)


def with_ratio(c: LeafConfig, ratio: float) -> LeafConfig:
    """c with E_v (MPa) chosen so that B_v/B_l = ratio (R, h, W, E_l kept)."""
    return validate(replace(c, E_v=c.E_v * ratio / stiffness_ratio(c)))


def cylinder_ratios(R_over_h: float, h_over_W: float, E_ratio: float = 1000.0 / E_L) -> tuple[float, float]:
    """(B_v/B_l, S_v/S_l) of a cylinder midvein (radius R, modulus E_v = E_ratio E_l) in a
    lamina h x W: bending (E_v pi R^4/4)/(E_l h^3 W/12), stretching (E_v pi R^2)/(E_l h W)."""
    import math

    B = E_ratio * 3 * math.pi * R_over_h ** 4 * h_over_W
    S = E_ratio * math.pi * R_over_h ** 2 * h_over_W
    return B, S


def matched_strip(c: LeafConfig, B_ratio: float, S_ratio: float) -> LeafConfig:
    """c with an explicit midvein strip (width 2R of c) whose bending and stretching
    stiffness relative to the lamina are B_ratio and S_ratio: E t^3 2R/12 = B_ratio B_l and
    E t 2R = S_ratio S_l (B_l = E_l h^3 W/12, S_l = E_l h W). Lets a coarse mesh (a wide
    strip) carry the stiffness of a thin cylinder; the non-shrinking band is then 2R wide."""
    import math

    B_v = B_ratio * c.E_l * c.h ** 3 * c.W / 12
    S_v = S_ratio * c.E_l * c.h * c.W
    t = math.sqrt(12 * B_v / S_v)
    return validate(replace(c, midvein="strip", strip_thickness=t, strip_modulus=S_v / (t * 2 * c.R)))


def paper_midvein(c: LeafConfig, B_ratio: float, E_ratio: float = 1000.0 / E_L) -> LeafConfig:
    """c with a strip (c's width 2R) carrying the bending and stretching stiffness of the
    paper's cylinder midvein of the same B_v/B_l in this lamina: the paper varies B_v/B_l
    through R at E_v = E_ratio E_l, so R_cyl/h = (B_ratio / (3 pi E_ratio h/W))^(1/4)."""
    import math

    hw = c.h / c.W
    r_over_h = (B_ratio / (3 * math.pi * E_ratio * hw)) ** 0.25
    return matched_strip(c, *cylinder_ratios(r_over_h, hw, E_ratio))


def coarse_leaf(**changes) -> LeafConfig:
    """A leaf cheap enough for the tests: L/W = 2, h/W = 0.01, R/W = 0.1 (a wide midvein
    band: 4 cells across the strip, isotropic cells, mesh grading 1), ~7e3 dofs; ``changes``
    override any key."""
    base = dict(W=10.0, L=20.0, h=0.1, R=1.0, E_l=E_L, E_v=1000.0, h_lamina=2.0, mesh_grading=1.0,
                vein_cell_aspect=1.0,
                step=0.004, max_step=0.01, bisect_rtol=0.02, sample_nx=41, sample_ny=21)
    return validate(LeafConfig(**{**base, **changes}))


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


def run_cases(cases: dict, out: Path, *, comm=None, progress=True) -> dict:
    """Run each named LeafConfig into out/NAME (skipping finished ones, resuming interrupted
    ones; leafshell.sweep.run_point); {name: summary}.

    Every reported state is converged (run_leaf raises otherwise); the caller checks
    summary['stable'] before reading a mode off it."""
    from mpi4py import MPI

    from leafshell.sweep import run_point

    comm = comm or MPI.COMM_WORLD
    say = print if comm.rank == 0 and progress else (lambda *a, **k: None)
    summaries = {}
    for i, (name, cfg) in enumerate(cases.items(), start=1):
        run_dir = Path(out) / name
        say(f"[{i}/{len(cases)}] {name}")
        status, summaries[name] = run_point(cfg, run_dir, comm=comm, progress=progress)
        if status == "skipped":
            say(f"      finished before, read from {run_dir}")
    return summaries


def write_csv(rows: list, path) -> Path:
    """rows (dicts with the same keys) as a CSV table at path (folders made); serial."""
    import csv

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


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
