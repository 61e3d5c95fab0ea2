"""A plain incremental load loop (no stability analysis): the workhorse of verification.

For path following with stability checks and branch switching use leafshell.solve.continuation.
"""

from __future__ import annotations

from leafshell.solve.newton import NewtonSolver, NotConverged


def load_loop(problem, targets, *, solver=None, on_step=None, max_cutbacks=6):
    """Drive problem.load_factor through the increasing values ``targets`` (no stability check:
    a converged state need not be stable).

    Each target is reached by Newton from the last converged state; a failed solve restores
    that state and halves the increment.

    Args:
        problem: the ShellProblem (its load_factor a dolfinx Constant).
        targets: increasing load factors to reach.
        solver: the NewtonSolver (default: a new one).
        on_step: called as on_step(lam, result) at every converged state, intermediate ones
            included.
        max_cutbacks: halvings allowed per target.

    Returns:
        The total number of Newton iterations.

    Raises:
        NotConverged: a target needed more than max_cutbacks halvings.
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
