"""Carry a state from one ShellProblem to another of the same model on another mesh.

Used for mesh sequencing: solve on a coarse mesh, where Newton's iterations are cheap, and
start the fine mesh's Newton from the result. Each part of the state is interpolated into
the target's element (its interpolation points located in the source mesh). The target's
Newton solve decides the answer: the caller must still solve (and check) on the target.
"""

from __future__ import annotations

import numpy as np

from leafshell.runtime.compat import dolfinx


def transfer_state(source, target) -> None:
    """Set ``target.q`` from ``source.q`` by interpolation. Collective on both problems.

    The caller must still solve on the target (and check that solve): the carried state is
    a start, not a solution.

    Args:
        source: the ShellProblem holding the state.
        target: a ShellProblem of the same model whose mesh lies within the source's (cells'
            bounding boxes padded by 1e-8, in the mesh's length unit); its ``q`` is overwritten
            and its ghosts updated.

    Raises:
        ValueError: the two problems have different models or state layouts.
    """
    if source.model.name != target.model.name:
        raise ValueError(f"cannot carry a {source.model.name} state into a {target.model.name} problem")
    layouts = zip(source.model.state_layout(source.V), target.model.state_layout(target.V))
    for (S_from, n_from), (S_to, n_to) in layouts:
        if n_from != n_to:
            raise ValueError("source and target states have different layouts")
        _transfer_part(source.q, S_from, target.q, S_to)
    target.q.x.scatter_forward()


def collapsed(q, S):
    """(collapsed space, parent dofs) of the sub-space S of q's space (q's own for the whole)."""
    if S is q.function_space:
        return S, np.arange(len(q.x.array), dtype=np.int32)
    C, parent = S.collapse()
    return C, np.asarray(parent, dtype=np.int32).ravel()  # a list (0.9) or a list of one array


def _transfer_part(q_from, S_from, q_to, S_to):
    C_from, map_from = collapsed(q_from, S_from)
    C_to, map_to = collapsed(q_to, S_to)
    f_from = dolfinx.fem.Function(C_from)
    f_from.x.array[:] = q_from.x.array[map_from]
    f_from.x.scatter_forward()
    tdim = C_to.mesh.topology.dim
    cmap = C_to.mesh.topology.index_map(tdim)
    cells = np.arange(cmap.size_local + cmap.num_ghosts, dtype=np.int32)
    data = dolfinx.fem.create_interpolation_data(C_to, C_from, cells, padding=1e-8)
    f_to = dolfinx.fem.Function(C_to)
    f_to.interpolate_nonmatching(f_from, cells, data)
    q_to.x.array[map_to] = f_to.x.array
