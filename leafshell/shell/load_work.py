"""The work of a ShellProblem's distributed loads, as UFL integrands and measures."""

from __future__ import annotations

import numpy as np
import ufl

from leafshell.runtime.compat import dolfinx
from leafshell.shell.loads import EdgeForce, EdgeMoment, PointForce, Pressure, RodMoment, SurfaceForce
from leafshell.shell.tensors import metric, unit_normal


def load_work(problem):
    """The distributed loads' work at unit load factor, as (integrand, measure) pairs.

    Point forces are added to assembled vectors instead. An edge moment registers its angle's
    reference with the problem (``problem._moment_refs``), re-centred after each step.

    Args:
        problem: the ShellProblem under construction (its ``ctx``, ``q``, ``u``, ``loads``).

    Returns:
        [(UFL integrand, UFL measure)] (force x length once integrated).

    Raises:
        ValueError: a RodMoment without a rod. TypeError: a load of an unknown kind.
    """
    deg = getattr(problem.model, "quadrature", 4)
    area = ufl.sqrt(ufl.det(metric(problem.ctx.F0)))  # reference surface area per parameter area
    work = []
    for ld in problem.loads:
        if isinstance(ld, EdgeForce):
            w = ufl.dot(constant(problem.mesh, ld.force), problem.u), problem.measure("ds", deg, ld.tag)
        elif isinstance(ld, Pressure):
            normal = unit_normal(problem.ctx.F0)
            w = constant(problem.mesh, ld.value) * ufl.dot(normal, problem.u) * area, problem.measure("dx", deg)
        elif isinstance(ld, SurfaceForce):
            w = ufl.dot(constant(problem.mesh, ld.force), problem.u) * area, problem.measure("dx", deg)
        elif isinstance(ld, EdgeMoment):
            ref = dolfinx.fem.Constant(problem.mesh, dolfinx.default_scalar_type(0.0))
            angle = problem.model.edge_rotation(problem.ctx, problem.q, ld.axis, ref)
            problem._moment_refs.append((ref, problem._edge_mean_forms(angle, ld.tag)))
            w = constant(problem.mesh, ld.moment) * angle, problem.measure("ds", deg, ld.tag)
        elif isinstance(ld, RodMoment):
            if problem.rod_line is None:
                raise ValueError("a RodMoment needs a rod (ShellProblem(..., rod=...))")
            from leafshell.shell.rod import end_moment_work
            from leafshell.shell.rod_line import ROD_LINE

            angle, degree = end_moment_work(problem.model, problem.ctx, problem.q, problem.rod_line, ld.point, ld.axis)
            w = constant(problem.mesh, ld.moment) * angle, problem.measure("dS", degree, ROD_LINE)
        elif isinstance(ld, PointForce):
            continue
        else:
            raise TypeError(f"unsupported load {ld!r}")
        work.append(w)
    return work

def constant(mesh, value):
    """A load's number(s) as a dolfinx Constant: problems that differ only in their loads
    share compiled forms."""
    return dolfinx.fem.Constant(mesh, np.asarray(value, dtype=dolfinx.default_scalar_type))
