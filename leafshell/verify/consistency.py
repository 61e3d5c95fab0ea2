"""Consistency: residual and Jacobian agree with central finite differences of the energy.

At a random state q and direction v (both reproducible; multipliers included): R(q).v against the fourth-order
central difference of E(q + s v) in s, and J(q) v against that of R(q + s v), step e = 1e-5
(truncation O(e^4), round-off O(1e-16 / e)).
"""

from __future__ import annotations

import time

from leafshell.runtime.compat import dolfinx, petsc_matrix
from leafshell.meshing.rectangle import LEFT, rectangle
from leafshell.shell import Clamped, Material, ReferenceSurface, ShellProblem
from leafshell.shell.state_fields import random_multipliers, random_state
from leafshell.verify.at_rest import at_rest
from leafshell.verify.result import CaseResult


def run(model, quick=True):
    """Residual and Jacobian against finite differences, at a random state. Collective on COMM_WORLD.

    Args:
        model: a model name of :data:`leafshell.shell.MODEL_NAMES`.
        quick: the coarse meshes of ``leafshell verify`` (False: the finer ones of --full).

    Returns:
        The CaseResult rows; the caller checks ``passed`` (or ``regressed``).
    """
    t0 = time.perf_counter()
    mesh, ft = rectangle((0.0, 0.0), (1.0, 1.0), 3, 3)
    ref = ReferenceSurface.plane() if model == "fvk" else ReferenceSurface.cylinder(1.5)
    prob = ShellProblem(mesh, material=Material(0.05, 1.0e3, 0.3), model=model, reference=ref, facet_tags=ft,
                        conditions=[Clamped(LEFT)])
    rest = at_rest("consistency", model, prob)
    # the multipliers (koiter-hhj's tau = m / (E h)) random too, so that their blocks are
    # checked: large enough that the complementary energy psi*(m) is comparable with the
    # membrane energy of the random displacement (the Lagrangian is quadratic in tau)
    random_state(prob, 1.0, seed=11)  # the direction (zero on Dirichlet dofs)
    random_multipliers(prob, 0.1, seed=13)
    v = prob.q.x.array.copy()
    random_state(prob, 0.05, seed=3)  # the state
    random_multipliers(prob, 5e-3, seed=5)
    q0 = prob.q.x.array.copy()
    imap, bs = prob.V.dofmap.index_map, prob.V.dofmap.index_map_bs
    eps = 1e-5

    def at(scale):
        prob.q.x.array[:] = q0 + scale * v
        prob.q.x.scatter_forward()

    at(0.0)
    R = prob.assemble_residual()
    A = petsc_matrix(prob.jacobian_form)
    dolfinx.fem.petsc.assemble_matrix(A, prob.jacobian_form)
    A.assemble()
    vv = R.duplicate()
    n_owned = imap.size_local * bs
    vv.array[:] = v[:n_owned]
    Rv = R.dot(vv)
    Jv = R.duplicate()
    A.mult(vv, Jv)
    energies, residuals = {}, {}
    for s in (-2, -1, 1, 2):
        at(s * eps)
        energies[s], residuals[s] = prob.energy(), prob.assemble_residual()
    at(0.0)
    weights = {-2: 1.0, -1: -8.0, 1: 8.0, 2: -1.0}  # (8 (f1 - f-1) - (f2 - f-2)) / 12 e
    fd_grad = sum(w * energies[s] for s, w in weights.items()) / (12 * eps)
    fd_J = Jv.duplicate()
    fd_J.set(0.0)
    for s, w in weights.items():
        fd_J.axpy(w / (12 * eps), residuals[s])
    err_grad = abs(Rv - fd_grad) / abs(fd_grad)
    diff = fd_J.copy()
    diff.axpy(-1.0, Jv)
    err_J = diff.norm() / Jv.norm()
    secs = time.perf_counter() - t0
    for obj in (R, A, vv, Jv, fd_J, diff, *residuals.values()):
        obj.destroy()
    tol = 1e-6
    return [rest,
            CaseResult("consistency: residual vs FD of energy", model, err_grad, 0.0, err_grad, err_grad < tol, secs / 2, tol),
            CaseResult("consistency: Jacobian vs FD of residual", model, err_J, 0.0, err_J, err_J < tol, secs / 2, tol)]
