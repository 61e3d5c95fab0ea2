"""Letting an unstable equilibrium go: a tiny random perturbation, then a pseudo-transient
flow down the energy along the fastest-growing direction.

What ABAQUS's automatic stabilisation does to a state that is held on an unstable branch:
viscous forces M dq/dt with an artificial mass M of unit density damp the motion, and the
state creeps away from the saddle along the direction that grows fastest. Here the flow
is integrated by implicit (backward Euler) steps

    (M / dt + H(q)) dq = -g(q),

H the Hessian and g the energy's gradient at q, each step accepted when M/dt + H is positive
definite (its inertia), the update's largest entry is within ``max_update`` and the energy
did not increase; dt then doubles (ten-fold until the first rejection; after a rejection it
is held for CALM accepted steps), and a rejected step is retried with a shorter dt (half
after an indefinite matrix, a quarter after a higher energy, in proportion to an update over
max_update). Near the saddle q_s a step multiplies the component of q - q_s along a
generalised eigenvector (H v = lambda M v) by 1 / (1 + lambda dt): the most negative lambda
grows fastest, whatever dt, while M/dt + H stays definite (dt < 1 / |lambda_min|). As dt
grows, the steps become Newton steps of the local minimum the flow reached. A shifted-Newton
descent (leafshell.solve.descent: a shift relative to diag(H), a line search) need not take
that direction: from the same noise on the coarse leaf of tests/test_release.py it left the
flat state at cos 0.73 to the most negative mode, the flow at 1.000.

The metric M is the diagonal of the consistent L2 mass of the displacement, int u . v dA
(unit areal density, like ABAQUS's): its generalised eigenvectors are those of the continuum,
whatever the mesh's grading, where the identity (dof) metric's most negative eigenvector
leans towards the smallest cells; a diagonal, so the Hessian's shifted LDL^T
(Hessian.shifted_inertia) factors M/dt + H with no other matrix. Units: M in length^2
(area), so 1/dt, a shift, is in energy / length^4. Unknowns that are no displacement (a
moment multiplier, naghdi's rotations) have no mass: they follow the displacement
quasi-statically (with multipliers the flow descends the displacement's energy, see
leafshell.solve.saddle).

The flow's end is only an approximation of an equilibrium: the caller must polish it with
Newton, check the inertia of the polished state and report nothing that did not converge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from leafshell.runtime.compat import assemble_matrix, dolfinx, function_vector, petsc_matrix
from leafshell.shell.state_fields import coordinate_noise
from leafshell.solve.descent import _gradient

__all__ = ["FlowResult", "flow", "mass_metric", "perturbation", "RELEASE_SEED"]

RELEASE_SEED = 11  # the noise of the perturbation (leafshell.shell.state_fields.coordinate_noise)
GROWTH = 2.0  # dt *= GROWTH after an accepted step, /= GROWTH after an indefinite M/dt + H ...
RAMP = 10.0  # ... but *= RAMP after an accepted step while none has been rejected (from the
# stiffest time scale to the saddle's: the steps far above 1/|lambda_min| only damp the noise)
CALM = 3  # after a rejection dt is held until this many steps in a row were accepted
# The flow ends once 1/dt is below END_SHIFT times the first 1/dt at which M/dt + H was
# indefinite (|lambda_min| of the saddle within a factor 2; the flow's first 1/dt if none): then H
# itself is all but definite, the state has left the saddle, and the steps are Newton's ...
END_SHIFT = 1e-4
RTOL = 1e-6  # ... and once |g| is below this fraction of the largest |g| along the flow,
# and H (unshifted) is positive definite there
ENERGY_ROUNDOFF = 1e-13  # an energy increase up to this fraction of |E| is round-off, not an increase
MAX_IT = 1000  # factorisations (accepted and rejected steps; the Fig. 4 leaf's release at eps0 = 0.01 took 299)


@dataclass
class FlowResult:
    """Outcome of :func:`flow`; the caller must polish the state with Newton and check it.

    Attributes:
        steps: accepted steps.
        rejected: rejected steps (indefinite M/dt + H, an update over max_update, or a
            higher energy), each one factorisation too.
        energy: the energy at the final state.
        gradient_norm: the final gradient's 2-norm (force units).
        shift: the final 1/dt (energy / length^4).
        converged: everything finite, 1/dt below END_SHIFT of the saddle's (see END_SHIFT),
            |g| below RTOL of its largest value along the flow, H positive definite.
    """

    steps: int
    rejected: int
    energy: float
    gradient_norm: float
    shift: float
    converged: bool


def mass_metric(problem, hessian) -> PETSc.Vec:
    """The flow's metric: the diagonal of int u . v dA over the displacement, zero on every
    other unknown and on the Dirichlet rows (collective; compiles one small form).

    Args:
        problem: the ShellProblem.
        hessian: its Hessian (the vector has its matrix's layout).

    Returns:
        A PETSc Vec (length^2); the caller destroys it.
    """
    V = problem.V
    u, v = (problem.model.displacement(f(V)) for f in (ufl.TrialFunction, ufl.TestFunction))
    form = dolfinx.fem.form(ufl.inner(u, v) * ufl.dx, jit_options=problem.jit_options)
    M = petsc_matrix(form)
    assemble_matrix(M, form)
    M.assemble()
    d = hessian.assemble().createVecRight()
    M.getDiagonal(d)
    M.destroy()
    d.array[hessian.dirichlet_rows] = 0.0
    return d


def perturbation(problem, amplitude: float, seed: int = RELEASE_SEED) -> np.ndarray:
    """A random out-of-plane displacement, uniform in [-amplitude, amplitude] at the
    interpolation points of u_z, the same for any number of ranks and any partition
    (coordinate noise); zero on the Dirichlet dofs.

    Args:
        problem: the ShellProblem.
        amplitude: its largest |u_z| (length units).
        seed: the noise's seed.

    Returns:
        A full local dof array (ghosts included) to add to problem.q.x.array.
    """
    Vz, dofs = problem.model.displacement_subspace(problem.V, 2).collapse()
    w = dolfinx.fem.Function(Vz)
    w.interpolate(lambda x: amplitude * coordinate_noise(x, 1, seed)[0])
    out = dolfinx.fem.Function(problem.V)
    out.x.array[np.asarray(dofs)] = w.x.array
    for bc in problem.bcs:
        out.x.array[bc.dof_indices()[0]] = 0.0
    out.x.scatter_forward()
    return out.x.array.copy()


def _first_shift(hessian, metric) -> float:
    """max H_ii / M_ii over the rows with mass: the Rayleigh quotient of the stiffest unit
    vector, a lower bound of the largest generalised eigenvalue (collective)."""
    diag = hessian.assemble().getDiagonal()
    h, m = np.abs(diag.array), metric.array
    diag.destroy()
    local = float(np.max(h[m > 0] / m[m > 0], initial=0.0))
    shift = hessian.comm.allreduce(local, op=MPI.MAX)
    return shift if shift > 0 and math.isfinite(shift) else 1.0


def _try(problem, hessian, metric, shift, vectors, max_update, energy):
    """One implicit step at ``shift`` = 1/dt from the current state (collective).

    Returns (energy, 0, False) with the state moved when it is accepted, else (None, the
    factor to raise the shift by, whether M shift + H was indefinite) with the state kept:
    GROWTH for an indefinite matrix (the saddle's 1/|lambda_min| is kept within a factor 2),
    GROWTH^2 for a higher energy, max |dq| / max_update (at least GROWTH) for a step over
    max_update (where the shift dominates, the step scales as 1/shift).
    """
    x, b, dq = vectors
    if not hessian.shifted_inertia(shift, metric).stable:
        return None, GROWTH, True
    _gradient(problem, b)
    b.scale(-1.0)
    hessian.solve_shifted(b, dq)
    size = dq.norm(PETSc.NormType.INFINITY)
    if max_update is not None and size > max_update:
        return None, max(GROWTH, size / max_update), False
    q = problem.q
    q0 = q.x.array.copy()
    x.axpy(1.0, dq)
    q.x.scatter_forward()
    hessian.relax_multipliers()
    e_new = problem.energy()
    if math.isfinite(e_new) and e_new <= energy + ENERGY_ROUNDOFF * abs(energy):
        return e_new, 0.0, False
    q.x.array[:] = q0
    q.x.scatter_forward()
    hessian.relax_multipliers()
    return None, GROWTH**2, False


def flow(problem, hessian, metric, *, max_update=None, max_it=MAX_IT, report=None) -> FlowResult:
    """Follow the pseudo-transient flow from the current state to where it comes to rest
    (collective); see the module docstring. The first dt is 1 / max(H_ii / M_ii), the
    shortest time scale of the discretisation.

    Args:
        problem: the ShellProblem, at the (perturbed) state to let go.
        hessian: its Hessian (its shifted factorisation factors M/dt + H).
        metric: the diagonal of M (:func:`mass_metric`).
        max_update: the largest entry of an accepted step (units of the unknowns; None: any).
        max_it: the most factorisations.
        report: called as report(steps, energy, gradient_norm, shift, accepted) after every
            step, the problem at the flow's current state.

    Returns:
        The FlowResult; problem.q holds the last accepted state (multipliers relaxed).
    """
    x = function_vector(problem.q)
    b, dq = x.duplicate(), x.duplicate()
    hessian.relax_multipliers()
    energy = problem.energy()
    gnorm = gmax = _gradient(problem, b).norm()
    shift = saddle = _first_shift(hessian, metric)
    steps = rejected = calm = 0
    found_saddle = converged = False
    finite = math.isfinite(energy) and math.isfinite(gnorm)
    for _ in range(max_it):
        if not finite:
            break
        if shift <= END_SHIFT * saddle and gnorm <= RTOL * gmax:
            converged = hessian.inertia().stable  # H itself: a saddle whose |lambda_min| is below 1/dt is no end
            if converged:
                break
            saddle, found_saddle = shift, True
        e_new, raise_by, indefinite = _try(problem, hessian, metric, shift, (x, b, dq), max_update, energy)
        if indefinite and not found_saddle:
            saddle, found_saddle = shift, True
        if e_new is not None:
            steps, energy, calm = steps + 1, e_new, calm + 1
            shift /= RAMP if not rejected else GROWTH if calm >= CALM else 1.0
            gnorm = _gradient(problem, b).norm()
            gmax = max(gmax, gnorm)
            finite = math.isfinite(gnorm)
        else:
            rejected, shift, calm = rejected + 1, shift * raise_by, 0
        if report:
            report(steps, energy, gnorm, shift, e_new is not None)
    for v in (b, dq):
        v.destroy()
    return FlowResult(steps, rejected, energy, gnorm, shift, bool(converged and finite))
