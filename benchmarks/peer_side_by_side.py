"""The clamped semi-cylinder side by side with FEniCSx-Shells' Naghdi demo, on this machine.

FEniCSx-Shells is not a package (no PyPI or Debian entry): give its demo script,
demo/demo_nonlinear-naghdi-clamped-semicylinder.py of its repository, with --peer-demo.
It is run unchanged except for its load steps (and on dolfinx 0.11 two renames: the fourth
argument, None, of determine_point_ownership and the class NewtonSolverNonlinearProblem): for each of --steps N its lines
`PS_diff = 50.0` and `n_step = 40` become 2000/N and N (an error if either line is
missing). Each run is a fresh Python process in a scratch folder (the peer writes its
results into the working folder); the clock covers the script's body, after the imports.
leafshell's rows are benchmarks/work_precision.py's naghdi cases on the same 20x20 mesh
(one capped Newton solve; that solve on the 10x10 mesh, then one on the 20x20 mesh from its
interpolated state; the adaptive continuation), each in its own process too.

Warm runs (the form cache filled by an untimed first run of each variant) are repeated
--repeat times, the variants taking turns, and the median is reported; --cold adds one run
of each with an empty form cache (compilation included). Prints a table and the ratio of
each leafshell row to the peer's fastest run at -0.36 %, writes OUT/peer_side_by_side.csv
and .png. The peer's code never enters this repository.

    python benchmarks/peer_side_by_side.py --peer-demo PATH [--steps 40 20 10] [--repeat 3] [--cold]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from leafshell.io import write_csv
from leafshell.verify import semicylinder
from work_precision import W_REF  # benchmarks/work_precision.py

HERE = Path(__file__).resolve().parent

# the peer's body runs under this clock; its imports are loaded first (leafshell loads dolfinx
# the way this installation needs, e.g. the PyPI build's solver libraries)
PEER_RUNNER = """
import json, re, runpy, sys, time, io, contextlib
import leafshell, dolfinx, ufl, basix.ufl, matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot
out = io.StringIO()
t0 = time.perf_counter()
with contextlib.redirect_stdout(out):
    g = runpy.run_path(sys.argv[1], run_name="__main__")
seconds = time.perf_counter() - t0
V = g["naghdi_shell_FS"]
its = [int(n) for n in re.findall(r"Number of iterations: (\\d+)", out.getvalue())]
print(json.dumps(dict(seconds=seconds, w=-float(g["u3_list"][-1]), newton_its=sum(its), steps=len(its),
                      dofs=V.dofmap.index_map.size_global * V.dofmap.index_map_bs)))
"""

OURS_RUNNER = """
import json, sys
sys.path.insert(0, sys.argv[1])
import work_precision as wp
r = (wp.semicylinder_sequenced("naghdi", 20) if sys.argv[2] == "2 meshes"
     else wp.semicylinder_case("naghdi", 20, one_step=sys.argv[2] == "1 step"))
print(json.dumps(dict(seconds=r["seconds"], w=r["value"], newton_its=r["newton_its"], steps=r["steps"],
                      dofs=r["dofs"])))
"""


def peer_variant(source: str, steps: int) -> str:
    """The peer demo's text with its load split into ``steps`` equal steps to P = 2000, and
    its one call that dolfinx 0.11 changed (determine_point_ownership takes the candidate
    cells, None for all, as a fourth argument) brought up to date. ValueError when the demo
    no longer has the two load lines this relies on."""
    out = source
    for pattern, value in ((r"^PS_diff = [0-9.eE+-]+$", f"PS_diff = {semicylinder.P_MAX / steps!r}"),
                           (r"^n_step = \d+$", f"n_step = {steps}")):
        out, n = re.subn(pattern, value, out, count=1, flags=re.M)
        if n != 1:
            raise ValueError(f"the peer demo has no line matching {pattern!r}: not the expected demo version")
    import dolfinx

    if tuple(int(v) for v in dolfinx.__version__.split(".")[:2]) >= (0, 11):
        out = re.sub(r"(determine_point_ownership\(\s*mesh\._cpp_object,\s*points,\s*1e-6)(\s*\))", r"\1, None\2", out)
        # the Newton-solver problem class it derives from is called NewtonSolverNonlinearProblem there
        out = out.replace("from dolfinx.fem.petsc import NonlinearProblem,",
                          "from dolfinx.fem.petsc import NewtonSolverNonlinearProblem as NonlinearProblem,")
    return out


def run_json(args: list, cwd, cache=None) -> dict:
    """Run a runner process, return its last printed line as JSON (RuntimeError with its
    stderr if it fails). cache: a form-cache folder (empty for a cold run)."""
    env = dict(os.environ)
    if cache is not None:
        env["XDG_CACHE_HOME"] = str(cache)
    p = subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, args[:1]))}... failed:\n{p.stderr[-3000:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer-demo", required=True, type=Path,
                    help="FEniCSx-Shells' demo/demo_nonlinear-naghdi-clamped-semicylinder.py")
    ap.add_argument("--steps", type=int, nargs="+", default=[40, 20, 10], help="the peer's load steps")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cold", action="store_true", help="also one run of each with an empty form cache")
    ap.add_argument("--out", default="results/benchmarks")
    args = ap.parse_args()
    if not args.peer_demo.is_file():
        ap.error(f"--peer-demo {args.peer_demo}: no such file")
    if args.repeat < 1 or any(s < 1 for s in args.steps):
        ap.error("--repeat and --steps must be >= 1")
    source = args.peer_demo.read_text()
    work = Path(tempfile.mkdtemp(prefix="peer_side_by_side_"))
    variants = {}  # {name: the runner's arguments}
    for s in args.steps:
        path = work / f"peer_{s}_steps.py"
        path.write_text(peer_variant(source, s))
        variants[f"FEniCSx-Shells, {s} steps"] = ["-c", PEER_RUNNER, str(path)]
    peers = set(variants)
    for label, kind in (("1 capped Newton solve", "1 step"), ("10x10 then 20x20", "2 meshes"),
                        ("adaptive continuation", "continuation")):
        variants[f"leafshell naghdi, {label}"] = ["-c", OURS_RUNNER, str(HERE), kind]

    def run(name, cache=None):
        return run_json(variants[name], work, cache)

    rows = {name: {"runs": []} for name in variants}
    if args.cold:
        for name in variants:
            with tempfile.TemporaryDirectory(dir=work) as cache:
                rows[name]["cold"] = run(name, cache)["seconds"]
            print(f"cold  {name:42s} {rows[name]['cold']:7.2f} s", flush=True)
    for name in variants:  # fills the form cache
        run(name)
    for k in range(args.repeat):
        for name in variants:
            r = run(name)
            rows[name]["runs"].append(r["seconds"])
            rows[name].update({q: r[q] for q in ("w", "newton_its", "steps", "dofs")})
            print(f"run {k + 1} {name:42s} {r['seconds']:7.2f} s  its {r['newton_its']:4d}  w {r['w']:.5f}", flush=True)
    table = []
    for name, r in rows.items():
        table.append(dict(variant=name, dofs=r["dofs"], steps=r["steps"], newton_its=r["newton_its"],
                          seconds=statistics.median(r["runs"]), cold_seconds=r.get("cold"), w=r["w"],
                          error=(r["w"] - W_REF) / W_REF))
    at_accuracy = [t for t in table if t["variant"] in peers and round(100 * t["error"], 2) >= -0.36]
    best = min(at_accuracy, key=lambda t: t["seconds"]) if at_accuracy else None
    print(f"{'variant':44s} {'dofs':>6s} {'steps':>5s} {'its':>4s} {'s (median)':>10s} {'cold s':>7s} {'error':>8s}"
          + ("  vs peer best" if best else ""))
    for t in table:
        cold = f"{t['cold_seconds']:7.2f}" if t["cold_seconds"] is not None else "      -"
        ratio = f"  {t['seconds'] / best['seconds']:.3f}" if best else ""
        print(f"{t['variant']:44s} {t['dofs']:6d} {t['steps']:5d} {t['newton_its']:4d} {t['seconds']:10.2f} {cold} "
              f"{100 * t['error']:+7.3f}%{ratio}")
    if best:
        print(f"peer's fastest run at -0.36 % or better: {best['variant']} ({best['seconds']:.2f} s)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(table, out / "peer_side_by_side.csv")
    plot(table, peers, out / "peer_side_by_side.png")
    print(f"wrote {out / 'peer_side_by_side.csv'}, {out / 'peer_side_by_side.png'}")


def plot(table, peers, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from leafshell.plot import save_figure

    fig, ax = plt.subplots(figsize=(10, 3.6))
    names = [t["variant"] for t in table]
    secs = [t["seconds"] for t in table]
    colours = ["tab:grey" if n in peers else "tab:blue" for n in names]
    ax.barh(names, secs, color=colours)
    for y, t in enumerate(table):
        ax.text(t["seconds"], y, f" {t['seconds']:.1f} s, {t['newton_its']} its, {100 * t['error']:+.2f} %",
                va="center", fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("wall seconds (median of the warm runs, side by side)")
    ax.set_title(f"clamped semi-cylinder 20x20, naghdi, w(P = {semicylinder.P_MAX:g}) against {W_REF}", fontsize=10)
    ax.set_xlim(0, 1.45 * max(secs))
    fig.tight_layout()
    save_figure(fig, path)


if __name__ == "__main__":
    main()
