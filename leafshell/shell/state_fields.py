"""Set the state of a ShellProblem from functions of the coordinates (any number of ranks).

Values are computed at the interpolation points of each sub-space, so the resulting state
does not depend on how the mesh is partitioned or numbered.
"""

from __future__ import annotations

import numpy as np

from leafshell.runtime.compat import dolfinx


def interpolate_state(problem, values, layout=None):
    """Set problem.q to ``values(x, k, n)`` where x: (3, m) points, k: index of the sub-space
    in ``layout`` (default model.state_layout), n its number of components; values returns an
    (n, m) array. The rest of q is untouched; Dirichlet dofs are then set to their values."""
    q = problem.q
    for k, (S, n) in enumerate(problem.model.state_layout(problem.V) if layout is None else layout):
        if S is problem.V:
            q.interpolate(lambda x, n=n: values(x, 0, n))
            continue
        Vk, dofs = S.collapse()
        g = dolfinx.fem.Function(Vk)
        g.interpolate(lambda x, k=k, n=n: values(x, k, n))
        q.x.array[np.asarray(dofs)] = g.x.array
    for bc in problem.bcs:
        bc.set(q.x.array)
    q.x.scatter_forward()


def random_multipliers(problem, amplitude, seed=1):
    """The multipliers of problem.q (model.multiplier_layout; e.g. koiter-hhj's moment tau,
    dimensionless m / (E h) in mm) = amplitude * symmetric coordinate noise, the same for
    any number of ranks; the displacement is untouched, Dirichlet dofs set to their values.
    A no-op for a model without multipliers."""
    layout = getattr(problem.model, "multiplier_layout", None)

    def values(x, k, n):  # n = 4: a symmetric 2x2 tensor, row-major
        a, b, c = amplitude * coordinate_noise(x, 3, seed + 101 * k)
        return np.vstack([a, b, b, c])

    interpolate_state(problem, values, layout(problem.V) if layout else [])


def coordinate_noise(x, n_components, seed, quantum=1e-9):
    """Uniform(-1, 1) noise (n_components, n) that depends only on the point and the seed."""
    keys = np.round(np.asarray(x) / quantum).astype(np.int64)
    out = np.empty((n_components, keys.shape[1]))
    for c in range(n_components):
        h = hash_u64(keys[0], seed * 7919 + c)
        h = hash_u64(keys[1].astype(np.uint64) ^ h, seed * 104729 + c)
        out[c] = (h >> np.uint64(11)).astype(np.float64) / float(1 << 53) * 2.0 - 1.0
    return out


def hash_u64(values, seed):
    """splitmix64 of values (+ seed), elementwise, as uint64."""
    with np.errstate(over="ignore"):
        z = np.asarray(values).astype(np.uint64) + np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


def random_state(problem, amplitude, seed=1):
    """problem.q = amplitude * coordinate noise, the same for any number of ranks."""

    def values(x, k, n):
        return amplitude * coordinate_noise(x, n, seed + 101 * k)

    interpolate_state(problem, values)
