"""A plain incremental load loop (no stability analysis): the workhorse of verification.

For path following with stability checks and branch switching use leafshell.solve.continuation.
"""

from __future__ import annotations

from leafshell.solve.newton import NewtonSolver, NotConverged


def load_loop(problem, targets, *, solver=None, on_step=None, max_cutbacks=6):
    """Drive problem.load_factor through the increasing values ``targets``.

    Each target is reached by Newton from the last converged state; a failed solve restores
    that state and halves the increment (at most ``max_cutbacks`` times per target, then
    NotConverged propagates). on_step(lam, result) is called at every converged state,
    including intermediate ones. Returns the total number of Newton iterations.
    """
    solver = solver or NewtonSolver(problem)
    lam = float(problem.load_factor.value)
    total = 0
    for target in targets:
        step = target - lam
        cuts = 0
        while lam < target - 1e-14 * max(1.0, abs(target)):
            trial = min(lam + step, target)
            saved = problem.q.x.array.copy()
            problem.load_factor.value = trial
            try:
                res = solver.solve()
            except NotConverged:
                problem.q.x.array[:] = saved
                problem.load_factor.value = lam
                cuts += 1
                if cuts > max_cutbacks:
                    raise
                step *= 0.5
                continue
            total += res.iterations
            lam = trial
            problem.after_step()
            if on_step is not None:
                on_step(lam, res)
    return total
