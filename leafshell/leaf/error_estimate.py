"""How far a run's reported measures are from the mesh limit: the end state relaxed on the mesh refined once.

The run's mesh has cell sizes h(x) set by h_lamina, the midvein's cells (cells_across_vein),
h_edge and mesh_grading. :func:`refined_config` halves every one of them (the grading too, so
that the size field min(h_lamina, h_vein + grading d) halves everywhere): about four times the
unknowns. :func:`estimate_errors` carries the end state onto that mesh, relaxes it there at
the same eps0 (leafshell.leaf.remesh.relax_onto: Newton from the carried state, an energy
descent if Newton fails) and compares. For a measure Q that converges as C h^p, the error of
the run's value is

    |Q_h - Q_lim| ~ |Q_h/2 - Q_h| 2^p / (2^p - 1),

and with p = ORDER = 1 the estimate is 2 |Q_h/2 - Q_h|: an upper bound of the run's error
wherever the measure converges monotonically at least at first order, which is what the thin
leaves show before their asymptotic range (the energy fell 21 % then 12 % from level to level
at h/W = 1e-3, p of about 0.8 to 1: docs/models.md). Errors are relative to |Q_h/2|.

The estimate is valid only for the same state: if the relaxed state on the refined mesh is not
stable, not converged, or of another mode, the estimate says so (``same_state`` false) and
its numbers measure the distance to another state, not the discretisation error.
"""

from __future__ import annotations

import dataclasses
import math

ORDER = 1.0  # the convergence order assumed in the estimate (an upper bound for p >= 1)
MEASURES = ("energy", "kappa_x", "w_max_over_W", "fold_angle")
METHOD = ("end state relaxed on the mesh refined once (every cell size halved); relative error of the run's "
          "value estimated as 2 |Q_fine - Q| / |Q_fine| (first order)")


def refined_config(config):
    """The same leaf on the mesh refined once: every cell size halved.

    Args:
        config: a LeafConfig.

    Returns:
        A LeafConfig (mesh_sizing = options) with the sizes ``config`` meshes with
        (leafshell.leaf.mesh_sizing.sized): h_lamina, h_edge and mesh_grading halved and
        cells_across_vein doubled (a rod midvein's band keeps its width, with twice its
        layers' cells across).
    """
    from leafshell.leaf.mesh_sizing import sized

    config = sized(config)
    return dataclasses.replace(config, h_lamina=config.h_lamina / 2, h_edge=config.h_edge / 2,
                               mesh_grading=config.mesh_grading / 2, cells_across_vein=2 * config.cells_across_vein)


def relative_error(value: float, finer: float, order: float = ORDER) -> float | None:
    """Estimated relative error of ``value`` from the same measure on a mesh twice as fine.

    Args:
        value: the measure on the run's mesh.
        finer: the measure on the mesh refined once.
        order: the convergence order assumed (p in C h^p).

    Returns:
        |finer - value| 2^p / (2^p - 1) / |finer|, or None when either is missing or not
        finite, or finer is 0.
    """
    if value is None or finer is None or not (math.isfinite(value) and math.isfinite(finer)) or finer == 0:
        return None
    factor = 2.0**order / (2.0**order - 1.0)
    return factor * abs(finer - value) / abs(finer)


def _finite(v):
    return float(v) if v is not None and math.isfinite(v) else None


def estimate_errors(problem, config, eps0: float, values: dict, mode: str, comm=None) -> dict:
    """The relative discretisation errors of a run's end-state measures. Collective.

    Args:
        problem: the run's ShellProblem, holding its end state (unchanged here).
        config: the run's LeafConfig.
        eps0: the end state's shrinkage (-).
        values: the run's measures at the end state: energy (N mm), kappa_x (1/mm),
            w_max_over_W (-), fold_angle (rad).
        mode: the end state's mode (leafshell.analysis.classify).
        comm: MPI communicator (default COMM_WORLD).

    Returns:
        summary.json's ``error_estimate``: {measure: relative error or None, "method",
        "same_state" (the refined relaxation converged, is stable and has the run's mode),
        "refined": {"dofs", measures on the refined mesh, "mode", "stable", "converged"}},
        or {"method": "none: <reason>"} where no estimate is made (error_estimate = none, a
        model that cannot carry its state, or a refined mesh above max_dofs). The caller
        checks ``same_state`` before trusting the numbers.
    """
    from leafshell.errors import UserError
    from leafshell.leaf.mesh_estimate import estimate_dofs
    from leafshell.leaf.remesh import check_carriable, relax_onto

    if config.error_estimate == "none":
        return {"method": "none: error_estimate = none"}
    fine = refined_config(config)
    try:
        check_carriable(config)
    except UserError as exc:
        return {"method": f"none: {exc}"}
    need = estimate_dofs(fine)
    if need > config.max_dofs:
        return {"method": f"none: the refined mesh would have about {need:,} unknowns, above max_dofs = "
                          f"{config.max_dofs:,}"}
    carried = relax_onto(problem, fine, eps0, comm, target="refined once", source_name="end state", newton_first=True)
    finer = {k: _finite(getattr(carried, k)) if carried.converged else None for k in MEASURES}  # never an unconverged state's
    same = bool(carried.converged and carried.stable and carried.mode == mode)
    out = {k: relative_error(values.get(k), finer[k]) for k in MEASURES}
    out.update(method=METHOD, same_state=same,
               refined={"dofs": carried.dofs, **finer, "mode": carried.mode, "stable": carried.stable,
                        "converged": carried.converged, "newton_iterations": carried.newton_iterations})
    return out


def warnings(estimate: dict, accuracy: float) -> list[str]:
    """One line per measure whose estimated error exceeds ``accuracy``, or on another state.

    Args:
        estimate: the result of estimate_errors.
        accuracy: the relative error aimed at (the run's ``accuracy`` option).

    Returns:
        Warning lines (empty when the estimate meets the target or was not made).
    """
    if "same_state" not in estimate:
        return []
    if not estimate["same_state"]:
        r = estimate["refined"]
        if not r["converged"]:
            return [f"on the mesh refined once the end state did not relax to an equilibrium ({r['newton_iterations']} "
                    f"Newton iterations after the energy descent): no error estimate; the same path on that mesh "
                    f"(h_lamina, cells_across_vein and mesh_grading halved) gives one"]
        return [f"on the mesh refined once the end state relaxes to another state (mode {r['mode']}, stable "
                f"{r['stable']}): this mesh's end state is not converged"]
    return [f"estimated discretisation error of {k}: {estimate[k]:.2%}, above accuracy = {accuracy:g} "
            f"(refine the mesh: h_lamina, cells_across_vein, h_edge)"
            for k in MEASURES if estimate.get(k) is not None and estimate[k] > accuracy]
