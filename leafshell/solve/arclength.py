"""Pseudo-arclength (Keller) steps: follow a path through limit points (snap-through).

The unknowns are the state q and the parameter lam. With the weighted inner product
<(a, l), (b, m)> = a.b + c2 l m (c2 balances parameter against state), a step of length ds
from a converged point (q0, lam0) with unit tangent t = (t_q, t_l) solves

    R(q, lam) = 0,    <(q - q0, lam - lam0), t> = ds,

by Newton with the bordered system solved by block elimination (two solves, one
LDL^T factorisation of the Jacobian J = dR/dq, the problem's Hessian): J a = -R, J b = -dR/dlam, then
dlam = -(g + t_q.a) / (t_q.b + c2 t_l), dq = a + dlam b. dR/dlam is a central difference of
the residual. Converged when |R| <= max(atol, rtol |R_0|) or |dq| <= stol |q|, as Newton
(the Newton solver's tolerances; not its round-off step, meant for states at rest, which an
arclength step never starts from): the residual's round-off can exceed rtol |R_0| (the
default leaf near its fold: 1e-9 against 1e-10), and only the update's size ends those.
The tangent at a converged point is (z, 1) normalised with J z = -dR/dlam, oriented along
the previous one; its t_l changes sign at a limit point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from leafshell.runtime.compat import function_vector, petsc_vector
from leafshell.solve.newton import NewtonResult, NotConverged
from leafshell.solve.path import step_factor
from leafshell.solve.stepping import StepResult


@dataclass
class Tangent:
    """Unit tangent (weighted norm): t_q (dof array, full local incl. ghosts) and t_l."""

    q: np.ndarray
    lam: float


class ArclengthSolver:
    """Corrector and tangents for ``problem`` with ``parameter`` (a dolfinx Constant), reusing
    the Jacobian, residual and options of ``newton`` (a NewtonSolver)."""

    def __init__(self, problem, parameter, newton, *, max_it=None, prefix="leafshell_arclength_"):
        self.problem, self.parameter, self.newton = problem, parameter, newton
        self.rtol, self.atol, self.stol, its = newton.snes.getTolerances()
        self.max_it = max_it or its
        self.hessian = newton.hessian
        self.c2 = None  # parameter weight, set from the first tangent
        A = self.hessian.A
        self.R, self.Rp, self.Rm = (petsc_vector(problem.residual_form) for _ in range(3))
        self.a, self.b = A.createVecRight(), A.createVecRight()
        self.x = function_vector(problem.q)

    # ------------------------------------------------------------------ pieces
    def _owned(self, arr):
        n = self.problem.V.dofmap.index_map.size_local * self.problem.V.dofmap.index_map_bs
        return arr[:n]

    def dot(self, u, v) -> float:
        """Global Euclidean dot of two full local dof arrays (owned parts only)."""
        return self.problem.comm.allreduce(float(np.dot(self._owned(u), self._owned(v))))

    def _residual(self, out, lam):
        self.parameter.value = lam
        self.newton._residual(None, self.x, out)

    def _factor(self):
        self.hessian.factor()  # the Jacobian's LDL^T at the current state (reused if it is there)

    def _dR_dlam(self, lam):
        """Central difference of the residual in the parameter (into self.b's right-hand side)."""
        d = 1e-6 * max(1.0, abs(lam))
        self._residual(self.Rp, lam + d)
        self._residual(self.Rm, lam - d)
        self.parameter.value = lam
        self.Rp.axpy(-1.0, self.Rm)
        self.Rp.scale(1.0 / (2 * d))
        return self.Rp

    def _solve(self, rhs, out):
        self.hessian.solve(rhs, out)
        reason = self.hessian.ksp.getConvergedReason()
        if reason < 0:
            raise RuntimeError(f"linear solve failed in the arclength corrector ({reason})")
        return out

    # ------------------------------------------------------------------ tangent
    def tangent(self, previous: Tangent | None = None) -> Tangent:
        """Unit tangent at the current (converged) state; along ``previous`` if given, else
        with increasing parameter. Sets c2 on the first call."""
        lam = float(self.parameter.value)
        self._factor()
        rhs = self._dR_dlam(lam)
        rhs.scale(-1.0)
        self._solve(rhs, self.a)
        z = self.a.getArray(readonly=True).copy()
        zz = self.problem.comm.allreduce(float(np.dot(z, z)))
        if self.c2 is None:
            self.c2 = zz if zz > 0 else 1.0
        norm = math.sqrt(zz + self.c2)
        tq = np.zeros_like(self.problem.q.x.array)
        tq[: z.size] = z / norm
        t = Tangent(self._scatter(tq), 1.0 / norm)
        sign = 1.0
        if previous is not None:
            sign = 1.0 if self.dot(t.q, previous.q) + self.c2 * t.lam * previous.lam >= 0 else -1.0
        return Tangent(sign * t.q, sign * t.lam)

    def _scatter(self, full):
        """Ghost-update a full local dof array (owned part given)."""
        q = self.problem.q
        saved = q.x.array.copy()
        q.x.array[:] = full
        q.x.scatter_forward()
        out = q.x.array.copy()
        q.x.array[:] = saved
        return out

    def parameter_length(self, tangent: Tangent, dlam: float) -> float:
        """The arclength ds whose predictor moves the parameter by dlam along ``tangent``."""
        return abs(dlam / tangent.lam) if tangent.lam != 0 else abs(dlam) * math.sqrt(self.c2 or 1.0)

    # ------------------------------------------------------------------ corrector
    def correct(self, q0, lam0, tangent: Tangent, ds) -> NewtonResult:
        """One arclength step of length ds from the converged (q0, lam0). On success the problem
        holds the new state and the parameter its value; on failure both are restored to
        (q0, lam0). The caller must check .converged."""
        prob = self.problem
        q = prob.q
        q.x.array[:] = q0 + ds * tangent.q
        lam = lam0 + ds * tangent.lam
        r0 = None
        res_norm = math.inf
        step_small = False
        for it in range(self.max_it + 1):
            self._residual(self.R, lam)
            res_norm = self.R.norm()
            if r0 is None:
                r0 = res_norm
            if not math.isfinite(res_norm):
                break
            g = self.dot(q.x.array - q0, tangent.q) + self.c2 * (lam - lam0) * tangent.lam - ds
            if it > 0 and (res_norm <= max(self.atol, self.rtol * r0) or step_small):
                self.parameter.value = lam
                return NewtonResult(True, 2, "CONVERGED_ARCLENGTH", it, res_norm, 2 * it)
            if it == self.max_it:
                break
            self._factor()
            rhs = self._dR_dlam(lam)
            rhs.scale(-1.0)
            self._solve(rhs, self.b)
            self.R.scale(-1.0)
            self._solve(self.R, self.a)
            a = self.a.getArray(readonly=True)
            b = self.b.getArray(readonly=True)
            n = a.size
            tq = tangent.q[:n]
            comm = prob.comm
            ta, tb = comm.allreduce(float(np.dot(tq, a))), comm.allreduce(float(np.dot(tq, b)))
            denom = tb + self.c2 * tangent.lam
            if denom == 0 or not math.isfinite(denom):
                break
            dlam = -(g + ta) / denom
            dq = a + dlam * b
            q.x.array[:n] += dq
            q.x.scatter_forward()
            lam += dlam
            dq_norm = math.sqrt(comm.allreduce(float(np.dot(dq, dq))))
            q_norm = math.sqrt(comm.allreduce(float(np.dot(q.x.array[:n], q.x.array[:n]))))
            step_small = dq_norm <= self.stol * max(q_norm, 1e-300)
        q.x.array[:] = q0
        self.parameter.value = lam0
        return NewtonResult(False, -5, "DIVERGED_ARCLENGTH", it, res_norm, 2 * it)

    def destroy(self):
        """Free the corrector's PETSc vectors (collective)."""
        for obj in (self.R, self.Rp, self.Rm, self.a, self.b):
            obj.destroy()


class ArclengthStepper:
    """The pseudo-arclength steps on ``context`` (a StepContext; method 'arclength'): limit
    points are passed and located, states past one are reported unstable, and critical points
    are recorded but not switched at. It keeps the tangent and the arclength step; every move
    returns a StepResult for the driver to apply."""

    def __init__(self, context):
        self.c = context
        self.solver = ArclengthSolver(context.problem, context.parameter, context.solver)
        self.tangent = self.ds = self.ds0 = None

    # ------------------------------------------------------------- driver hooks
    def accepted(self, last, branch_changed):
        """A state was accepted (nothing to keep: the tangent is updated by the step)."""

    def save(self, meta, extra):
        """Add the tangent and the step lengths to a checkpoint's meta and arrays."""
        if self.tangent is not None:
            meta["arclength"] = {"ds": self.ds, "ds0": self.ds0, "c2": self.solver.c2, "t_lam": self.tangent.lam}
            extra["tangent"] = self.tangent.q

    def restore(self, meta):
        """The tangent and step lengths from a checkpoint's meta (see save)."""
        if "arclength" in meta:
            a = meta["arclength"]
            self.ds, self.ds0, self.solver.c2 = a["ds"], a["ds0"], a["c2"]
            self.tangent = Tangent(meta["extra"]["tangent"], a["t_lam"])

    def destroy(self):
        """Free the corrector's PETSc vectors (collective)."""
        self.solver.destroy()

    def start(self, rec) -> StepResult:
        """Report the start state (no branch switch in arclength mode)."""
        return StepResult(record=rec)

    # ------------------------------------------------------------- steps
    def advance(self, stop) -> StepResult:
        """One pseudo-arclength step; lands exactly on ``stop`` with a Newton solve at fixed parameter."""
        c, o, al = self.c, self.c.options, self.solver
        if self.tangent is None:
            self.tangent = al.tangent(None)
            self.ds = self.ds0 = al.parameter_length(self.tangent, c.step)
        # step bounds in arclength, in the ratio of the parameter bounds to the first step
        ds_min, ds_max = self.ds0 * o.min_step / o.step, self.ds0 * o.max_step / o.step
        lam0, q0, t = c.value, c.problem.q.x.array.copy(), self.tangent
        prev = c.last
        if t.lam > 0 and lam0 + self.ds * t.lam >= stop:
            s = (stop - lam0) / t.lam
            try:
                res = c.solve_at(stop, q0 + s * t.q)
            except NotConverged as exc:
                c.set_state(lam0, q0)  # back to the accepted state (solve_at left its predictor)
                self.ds = 0.5 * s
                c.message(f"      final step to {stop:.6g} failed ({exc.result.reason_name}); arclength step halved")
                return StepResult()
            return self.finish(res, lam0, t, prev, s, q0)
        res = al.correct(q0, lam0, t, self.ds)
        if not res.converged:
            self.ds *= 0.5
            c.message(f"      arclength step from {c.name} = {lam0:.6g} failed ({res.reason_name}); step halved")
            return StepResult(failure=f"minimum arclength step reached at {c.name} = {lam0:.6g}"
                              if self.ds < ds_min else None)
        ds = self.ds
        self.ds = float(np.clip(ds * step_factor(res.iterations, o.target_its), ds_min, ds_max))
        return self.finish(res, lam0, t, prev, ds, q0)

    def locate_limit(self, lam0, q0, t, ds, t_end, tol=1e-9, max_it=12):
        """(parameter, located) at the limit point between (lam0, q0) and the current state: the
        zero of dlam/ds along the step by the secant (Illinois) method on s in [0, ds], to solver
        tolerance (located True); if a corrector fails, the estimate with dlam/ds linear in s
        (located False). The current state is restored."""
        c = self.c
        q_end, lam_end = c.problem.q.x.array.copy(), c.value
        a, fa, b, fb = 0.0, t.lam, ds, t_end.lam
        best = lam0 + 0.5 * t.lam * ds * t.lam / (t.lam - t_end.lam)
        refined = False
        for _ in range(max_it):
            s = (a * fb - b * fa) / (fb - fa)
            res = self.solver.correct(q0, lam0, t, s)
            if not res.converged:
                refined = False
                break
            best, refined = c.value, True
            f = self.solver.tangent(t).lam
            if abs(f) <= tol * abs(t.lam) or abs(b - a) <= tol * ds:
                break
            if f * fb < 0:
                a, fa = b, fb
            else:
                fa *= 0.5  # Illinois: keep the retained end from stalling
            b, fb = s, f
        c.set_state(lam_end, q_end)
        return best, refined

    def finish(self, res, lam0, t, prev, ds, q0) -> StepResult:
        """Inertia, new tangent, limit-point and stability-change bookkeeping; report the state."""
        c = self.c
        inertia = c.inertia()
        new_t = self.solver.tangent(t)
        lam = c.value
        notes, critical = [], []
        if new_t.lam * t.lam < 0:
            lam_star, refined = self.locate_limit(lam0, q0, t, ds, new_t)
            kind = "limit (maximum)" if t.lam > 0 else "limit (minimum)"
            critical.append({"parameter": lam_star, "bracket": sorted([lam0, lam]), "kind": kind, "located": refined})
            notes.append(f"{kind} passed near {c.name} = {lam_star:.6g}")
        elif inertia is not None and prev.negative >= 0 and inertia.negative != prev.negative:
            critical.append({"parameter": 0.5 * (lam0 + lam), "bracket": sorted([lam0, lam]), "kind": "bifurcation"})
            notes.append("stability changed without a limit point (bifurcation; not switched in arclength mode)")
        if inertia is not None and inertia.negative > 0:
            notes.append("UNSTABLE")
        self.tangent = new_t
        return StepResult(critical=critical, record=c.record("step", res.iterations, inertia, note="; ".join(notes)))
