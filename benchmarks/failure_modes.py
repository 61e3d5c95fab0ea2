"""Where methods fail, each with a figure, and what leafshell does about it.

1. Locking: the end-moment cantilever (exact arcs) rolled to a quarter turn with thickness
   t/L from 1e-2 to 1e-4 at fixed bending stiffness E t^3 (so only the membrane and shear
   stiffness grow, and solver tolerances mean the same): naghdi with full integration (quadrature 4 everywhere) against
   its partial selective reduced integration (PSRI, membrane and shear at 2), and koiter.
2. Interior penalty too small: eps0_c of the coarse Fig. 4 fold leaf (koiter P2) with the
   penalty alpha from 0.3 to 100 (default 10).
3. No stability check and no seed: the coarse Fig. 4 fold leaf followed with plain Newton
   (no inertia, no switch) stays flat; checking its inertia afterwards finds negative
   directions at every state past eps0_c, and its energy is above the buckled branch's.
4. Steps too large with and without adaptivity: the same leaf with fixed steps of 0.005
   (no cut-backs, Newton must converge at every step) against the adaptive driver.
A mesh too coarse for the edge waves is in docs/reproduction.md ("Wavy edges").

    python benchmarks/failure_modes.py [--out benchmarks/results/failure_modes] [--only 1 2 3 4]

Prints one table per case and writes failure_modes.png and failure_modes.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import leafshell  # noqa: F401  (orders the FEniCSx imports)

QUARTER = 0.25  # M / M_max: a quarter of the full roll-up


def locking():
    from leafshell.verify import cantilever

    rows = []
    for t_over_L in (1e-2, 1e-3, 1e-4):
        t = t_over_L * cantilever.L
        for label, model, opts in (("naghdi full", "naghdi", dict(reduced=4)), ("naghdi PSRI", "naghdi", {}),
                                   ("koiter P2", "koiter", {})):
            try:
                errs, secs = cantilever.tip_errors(model, 24, 2, [QUARTER], thickness=t, **opts)
                rows.append(dict(case=label, t_over_L=t_over_L, error=errs[0], seconds=secs))
            except Exception as exc:  # a locked or diverged solve is a result here
                rows.append(dict(case=label, t_over_L=t_over_L, error=float("nan"), seconds=float("nan"),
                                 failure=f"{type(exc).__name__}: {exc}"[:120]))
            print(f"  locking  {label:12s} t/L {t_over_L:7.0e}: tip error/L {rows[-1]['error']:.3e}", flush=True)
    return rows


def penalty():
    """eps0_c of the coarse fold leaf against the koiter interior penalty alpha, and the
    negative Hessian directions of the unloaded flat leaf: too small an alpha loses
    coercivity (the slope jumps cost too little), so even the stress-free leaf reads as
    unstable and no bifurcation can be located (eps0_c NaN)."""
    import dataclasses

    from leafshell.leaf.studies import critical_strain
    from leafshell.leaf import build_leaf
    from leafshell.solve import Hessian

    rows = []
    for alpha in (0.3, 1.0, 3.0, 10.0, 30.0, 100.0):
        cfg = dataclasses.replace(_fold_leaf(), penalty=alpha)
        leaf = build_leaf(cfg)
        negative = Hessian(leaf.problem).inertia().negative  # of the unloaded flat leaf: 0 if coercive
        try:
            c = critical_strain(cfg, rtol=1e-3)
            # None: no instability up to eps0_max
            rows.append(dict(alpha=alpha, eps0_c=float("nan") if c.eps0_c is None else c.eps0_c, seconds=c.seconds,
                             negative_at_rest=negative))
        except Exception as exc:
            rows.append(dict(alpha=alpha, eps0_c=float("nan"), seconds=float("nan"), negative_at_rest=negative,
                             failure=f"{type(exc).__name__}: {str(exc).splitlines()[0]}"[:120]))
        print(f"  penalty  alpha {alpha:7g}: negative directions of the unloaded leaf {negative}, "
              f"eps0_c = {rows[-1]['eps0_c']:.6g}"
              + (f"  ({rows[-1]['failure']})" if "failure" in rows[-1] else ""), flush=True)
    ref = next(r["eps0_c"] for r in rows if r["alpha"] == 10.0)
    for r in rows:
        r["relative_to_default"] = r["eps0_c"] / ref - 1
    return rows


def _fold_leaf():
    from leafshell.leaf.studies import coarse_leaf, cylinder_ratios, matched_strip

    base = coarse_leaf(R=0.5, eps0_max=0.03)
    return matched_strip(base, *cylinder_ratios(2.5, 1e-2))


def _follow(cfg, **options):
    from leafshell.leaf import build_leaf
    from leafshell.leaf import continuation_options
    from leafshell.solve import Continuation

    leaf = build_leaf(cfg)
    t0 = time.perf_counter()
    cont = Continuation(leaf.problem, leaf.eps0, options=continuation_options(cfg, progress=False, **options),
                        name="eps0")
    try:
        path = cont.run(cfg.eps0_max)
        error = None
    except Exception as exc:  # the failure is the result
        path, error = cont.path, f"{type(exc).__name__}: {str(exc).splitlines()[0]}"[:160]
    return leaf, cont, path, time.perf_counter() - t0, error


def no_stability_check():
    from leafshell.solve import Hessian

    cfg = _fold_leaf()
    out = {}
    for label, options in (("stability + switch", {}), ("plain Newton", dict(stability=False, switch=False))):
        leaf, cont, path, secs, error = _follow(cfg, **options)
        recs = path.records
        neg = []
        if label == "plain Newton":  # check afterwards what the plain path never looked at
            hess = Hessian(leaf.problem)
            for r in recs[-1:]:
                neg.append(hess.inertia().negative)
        out[label] = dict(eps0=[r.parameter for r in recs], w=[r.max_deflection for r in recs],
                          energy_final=recs[-1].energy, seconds=secs, error=error, negative_final=neg)
        print(f"  stability {label:20s}: {len(recs)} states in {secs:.1f} s, max |u_z| at the end "
              f"{recs[-1].max_deflection:.4g} mm, energy {recs[-1].energy:.6g}"
              + (f", negative directions of the end state {neg}" if neg else ""), flush=True)
    return out


def large_steps():
    cfg = _fold_leaf()
    out = {}
    for label, options in (("adaptive", {}), ("fixed 0.005", dict(step=0.005, min_step=0.005, max_step=0.005,
                                                                     descent=False))):
        leaf, cont, path, secs, error = _follow(cfg, **options)
        recs = path.records
        out[label] = dict(eps0=[r.parameter for r in recs], w=[r.max_deflection for r in recs],
                          its=[r.newton_its for r in recs], seconds=secs, error=error, reached=recs[-1].parameter)
        print(f"  steps    {label:12s}: reached eps0 = {recs[-1].parameter:.4g} in {secs:.1f} s, "
              f"{sum(r.newton_its for r in recs)} Newton its in accepted states" + (f"; {error}" if error else ""),
              flush=True)
    return out


def figure(results, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8.5), layout="constrained")
    ax = axes[0, 0]
    if "locking" in results:
        for case in dict.fromkeys(r["case"] for r in results["locking"]):
            sel = [r for r in results["locking"] if r["case"] == case]
            ax.loglog([r["t_over_L"] for r in sel], [r["error"] for r in sel], "o-", label=case)
        ax.set(xlabel="t / L", ylabel="tip error / L at M = M_max/4", title="1. locking (cantilever 24x2)")
        ax.invert_xaxis()
        ax.legend(fontsize=8)
    ax = axes[0, 1]
    if "penalty" in results:
        rows = results["penalty"]
        ax.semilogx([r["alpha"] for r in rows], [r["eps0_c"] for r in rows], "o-")
        for r in rows:
            if "failure" in r or r.get("negative_at_rest", 0) > 0:
                ax.axvline(r["alpha"], color="red", ls=":", lw=1)
                ax.annotate(f"{r.get('negative_at_rest', '?')} negative\ndirections\nat rest", (r["alpha"], 0.5),
                            xycoords=("data", "axes fraction"), color="red", fontsize=8, ha="center")
        ax.axvline(10.0, color="0.5", ls="--", lw=1, label="default 10")
        ax.set(xlabel="interior penalty alpha", ylabel="eps0_c",
               title="2. penalty too small (koiter P2, coarse fold leaf)")
        ax.legend(fontsize=8)
    ax = axes[1, 0]
    if "stability" in results:
        for label, r in results["stability"].items():
            ax.plot(r["eps0"], r["w"], "o-", ms=3, label=label)
        ax.set(xlabel="eps0", ylabel="max |u_z| (mm)", title="3. no stability check, no seed: the flat branch")
        ax.legend(fontsize=8)
    ax = axes[1, 1]
    if "steps" in results:
        for label, r in results["steps"].items():
            ax.plot(r["eps0"], r["w"], "o-", ms=3, label=f"{label}: reached {r['reached']:.3g}")
        ax.set(xlabel="eps0", ylabel="max |u_z| (mm)", title="4. steps too large: fixed against adaptive")
        ax.legend(fontsize=8)
    for a in axes.flat:
        a.grid(alpha=0.3, which="both")
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=130)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="benchmarks/results/failure_modes")
    p.add_argument("--only", nargs="*", type=int, default=[1, 2, 3, 4])
    p.add_argument("--replot", action="store_true", help="redraw the figure from OUT/failure_modes.json")
    args = p.parse_args(argv)
    out = Path(args.out)
    if args.replot:
        figure(json.loads((out / "failure_modes.json").read_text()), out / "failure_modes.png")
        return
    cases = {1: ("locking", locking), 2: ("penalty", penalty), 3: ("stability", no_stability_check),
             4: ("steps", large_steps)}
    results = {}
    for k in args.only:
        name, fn = cases[k]
        results[name] = fn()
    out.mkdir(parents=True, exist_ok=True)
    (out / "failure_modes.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    figure(results, out / "failure_modes.png")
    print(f"wrote {out / 'failure_modes.png'}, {out / 'failure_modes.json'}")


if __name__ == "__main__":
    main()
