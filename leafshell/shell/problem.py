"""ShellProblem: an incompatible thin shell on a 2D parameter mesh, ready for Newton.

It builds, for the chosen model, the total energy (elastic minus the work of the loads
times the load factor), its residual and Jacobian, the Dirichlet conditions and the forms
that split the energy by kind and tagged region. It assembles; solving is elsewhere
(leafshell.solve). Units are the caller's; energies are in force x length.
"""

from __future__ import annotations

import hashlib

import numpy as np
import ufl

from leafshell.runtime.compat import dolfinx
from leafshell.runtime.compat import jit_options as compat_jit_options
from leafshell.shell import fields
from leafshell.shell.material import Material
from leafshell.shell.models import get_model
from leafshell.shell.models.base import ShellContext
from leafshell.shell.reference import ReferenceSurface
from leafshell.shell.evaluation import KINDS, EvaluationMixin
from leafshell.shell.load_work import load_work
from leafshell.shell.supports import SupportsMixin
from leafshell.shell.tensors import curvature, metric, unit_normal



class ShellProblem(SupportsMixin, EvaluationMixin):
    """The discrete shell: state ``q``, load factor ``load_factor`` and compiled forms.

    Construction is collective (every rank of ``mesh.comm``) and compiles the forms. Units are
    the caller's, consistent: lengths in any unit (e.g. mm), moduli in force / length^2 (e.g.
    MPa); energies are then in force x length. Attributes for the caller: ``q`` (the state, a
    Function of ``V``), ``u`` (its displacement part, UFL), ``load_factor`` (a Constant, 0 at
    first, that scales every load), ``bcs`` (the Dirichlet conditions), ``multipliers`` (the
    number of Lagrange-multiplier dofs in q: 0 but for koiter with bending='hhj', whose
    Hessian has that many negative directions more than its energy) and ``comm``.

    Args:
        mesh: dolfinx mesh of the 2D parameter domain (for koiter/fvk interior facets in
            parallel it must use ghost mode shared_facet, the default of dolfinx's mesh constructors).
        material: Material (thickness, Young's modulus, Poisson ratio).
        model: 'naghdi', 'koiter', 'fvk' or a model instance.
        model_options: keywords of the model named by ``model`` (unused with an instance).
        reference: ReferenceSurface (default: the plane).
        abar: target metric as a UFL 2x2 (default: the reference's).
        bbar: target curvature as a UFL 2x2, 1/length (default: the reference's).
        cell_tags: MeshTags of the regions (cells), for region-wise fields and :meth:`energies`.
        facet_tags: MeshTags of the edges (conditions and loads on tagged edges need them).
        region_names: {cell tag: name} for :meth:`energies` (default 'region<tag>').
        conditions: boundary conditions (leafshell.shell.conditions).
        loads: loads (leafshell.shell.loads), each scaled by ``load_factor``.
        jit_options: overrides of the form-compiler options (leafshell.runtime.compat.jit_options).
        rod: a leafshell.shell.rod.Rod tied to the shell along its line (koiter, fvk), its energy
            reported as the region 'midvein'; its facets are added to ``facet_tags``.
        joint: a leafshell.shell.joint.Joint (koiter, fvk; needs ``cell_tags``): the facets between
            its two regions carry only its rotational spring, not the shell's bending moment.

    Raises:
        ValueError: an unknown model (or fvk on a curved reference); edge tags of conditions
            or loads missing from ``facet_tags``; a Symmetry normal that is not a coordinate
            axis; free-floating support points that are not three distinct, non-collinear
            vertices; a point force off the mesh vertices; a RodMoment without a rod; a rod
            line without mesh edges; a joint on naghdi or on tags the mesh lacks.
        TypeError: an unsupported condition or load.
    """

    def __init__(self, mesh, *, material: Material, model="koiter", model_options=None, reference=None,
                 abar=None, bbar=None, cell_tags=None, facet_tags=None, region_names=None,
                 conditions=(), loads=(), jit_options=None, rod=None, joint=None):
        self.mesh = mesh
        self.comm = mesh.comm
        self.cell_tags, self.facet_tags = cell_tags, facet_tags
        self.model = get_model(model)(**(model_options or {})) if isinstance(model, str) else model
        self.reference = reference or ReferenceSurface.plane()
        self.conditions = tuple(conditions)
        self.loads = tuple(loads)
        self._check_tags()
        if getattr(self.model, "saddle_point", False) and joint is not None:
            raise ValueError(f"{self.model.name} with a moment unknown (bending='hhj') supports no joint")
        self.rod, self.rod_line = rod, None
        if rod is not None:
            from leafshell.shell.rod_line import find_rod_line

            self.rod_line = find_rod_line(mesh, facet_tags, rod.y0)
            self.facet_tags = self.rod_line.facet_tags
        jit_options = compat_jit_options(comm=mesh.comm, **(jit_options or {}))
        self.jit_options = jit_options

        self.ctx = self._context(material, abar, bbar, joint)
        self.V = dolfinx.fem.functionspace(mesh, self.model.element(mesh))
        self.q = dolfinx.fem.Function(self.V, name="state")
        self.load_factor = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(0.0))
        self.u = self.model.displacement(self.q)

        self._region_tags = self._regions(region_names)
        self._chi = fields.indicator(mesh, None, None)
        self._weights = dolfinx.fem.Constant(mesh, np.ones(len(KINDS), dtype=dolfinx.default_scalar_type))

        terms = self.model.terms(self.ctx, self.q, self.conditions)
        if rod is not None:
            from leafshell.shell.rod import rod_terms

            terms.facets += rod_terms(self.model, self.ctx, self.q, self.rod_line, rod)
        self._term_regions = {t.region: dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(1.0))
                              for t in terms.facets if t.region is not None}
        self._moment_refs = []
        self._compile(terms)
        self.bcs = self._dirichlet()
        extra = getattr(self.model, "extra_dirichlet", None)
        extra = extra(self.V, mesh, self.facet_tags, self.conditions, self.loads) if extra is not None else []
        self.bcs += extra
        counts = getattr(self.model, "multipliers", None)
        self.multipliers = counts(self.V, extra, self.comm) if counts is not None else 0
        self._point_dofs = self._locate_point_forces()

    # ---------------------------------------------------------------- construction
    def _context(self, material, abar, bbar, joint):
        """The model's ShellContext: reference surface, targets, material fields, joint."""
        mesh, cell_tags = self.mesh, self.cell_tags
        x = ufl.SpatialCoordinate(mesh)
        phi0 = self.reference(x)
        F0 = ufl.grad(phi0)
        self.phi0 = phi0
        abar = metric(F0) if abar is None else abar
        bbar = curvature(phi0, unit_normal(F0)) if bbar is None else bbar
        ctx = ShellContext(
            mesh=mesh, x=x, phi0=phi0, F0=F0, abar=abar, bbar=bbar,
            h=fields.as_field(material.h, mesh, cell_tags, name="h"),
            E=fields.as_field(material.E, mesh, cell_tags, name="E"),
            nu=fields.as_field(material.nu, mesh, cell_tags, name="nu"),
            shear_factor=material.shear_factor, flat=self.reference.flat, smooth=self.reference.smooth,
            reference=self.reference)

        if joint is not None:
            ctx.joint = self._joint_terms(joint)
        return ctx

    def _compile(self, terms):
        """Compile the energy, its split, residual and Jacobian forms of ``terms``."""
        total, split = self._energy(terms)
        v, dq = ufl.TestFunction(self.V), ufl.TrialFunction(self.V)
        residual = ufl.derivative(total, self.q, v)
        jacobian = ufl.derivative(residual, self.q, dq)
        compile_ = lambda f: dolfinx.fem.form(f, jit_options=self.jit_options)  # noqa: E731
        self.energy_form = compile_(total)
        self.split_form = compile_(split)
        self.residual_form = compile_(residual)
        self.jacobian_form = compile_(jacobian)
        self._jacobian_ufl = jacobian
        self._constants = ufl.algorithms.analysis.extract_constants(jacobian)
        self._action_forms = {}
        self._scale_form = compile_(self.ctx.E * self.ctx.h * self.ctx.J * self.measure("dx", 2))

    def _check_tags(self):
        need = {c.tag for c in self.conditions if hasattr(c, "tag")} | {ld.tag for ld in self.loads if hasattr(ld, "tag")}
        if need and self.facet_tags is None:
            raise ValueError(f"conditions/loads on edges {sorted(need)} need facet tags")
        if need:
            have = fields.tag_values(self.facet_tags, self.comm)
            missing = need - have
            if missing:
                raise ValueError(f"edge tags {sorted(missing)} not found among facet tags {sorted(have)}")

    def _joint_terms(self, joint):
        """(on-joint facet indicator, stiffness Constant) for the model's interior-facet terms."""
        from leafshell.shell.joint import on_joint
        from leafshell.shell.models.interior_penalty import DisplacementModel

        if not isinstance(self.model, DisplacementModel):
            raise ValueError(f"a joint needs a displacement-only model (koiter or fvk), not {self.model.name}")
        k = dolfinx.fem.Constant(self.mesh, dolfinx.default_scalar_type(joint.stiffness))
        return on_joint(joint, self.mesh, self.cell_tags), k

    def _regions(self, names):
        if self.cell_tags is None:
            return {"all": None}
        tags = sorted(fields.tag_values(self.cell_tags, self.comm))
        names = names or {}
        return {names.get(t, f"region{t}"): t for t in tags}

    def measure(self, kind, degree, tag=None, scheme=None):
        """UFL measure 'dx', 'ds' or 'dS' with an explicit quadrature degree.

        Args:
            kind: 'dx' (cells, over ``cell_tags``), 'ds' (boundary facets, over ``facet_tags``)
                or 'dS' (interior facets; tagged only along a rod's line).
            degree: quadrature degree.
            tag: restrict to the cells or facets with this tag (None: all).
            scheme: a quadrature rule such as 'vertex' (None: the default rule).

        Returns:
            The ufl.Measure.
        """
        # interior facets carry tags only along a rod's line: other problems keep untagged dS
        data = {"dx": self.cell_tags, "ds": self.facet_tags, "dS": self.facet_tags if self.rod_line is not None else None}[kind]
        metadata = {"quadrature_degree": degree} if scheme is None else \
            {"quadrature_degree": degree, "quadrature_rule": scheme}
        m = ufl.Measure(kind, domain=self.mesh, subdomain_data=data, metadata=metadata)
        return m(tag) if tag is not None else m

    def _energy(self, terms):
        """Total energy and the kind/region-weighted copy used for the split report."""
        w, chi = self._weights, self._chi
        total, split = 0, 0
        for t in terms.cells:
            k = KINDS.index(t.kind)
            total += t.density * self.measure("dx", t.degree)
            shown = t.density if t.report is None else t.report
            split += w[k] * chi * shown * self.measure("dx", t.degree)
        for t in terms.facets:
            k = KINDS.index(t.kind)
            m = self.measure(t.measure, t.degree, t.tag, t.scheme)
            total += t.integrand * m
            where = self._term_regions[t.region] if t.region is not None else \
                (ufl.avg(chi) if t.measure == "dS" else chi)
            shown = t.integrand if t.report is None else t.report
            if not (isinstance(shown, (int, float)) and shown == 0):
                split += w[k] * where * shown * m
        k = KINDS.index("external")
        for integrand, m in load_work(self):
            total -= self.load_factor * integrand * m
            where = ufl.avg(chi) if m.integral_type() == "interior_facet" else chi
            split -= w[k] * self.load_factor * where * integrand * m
        return total, split

    def _edge_mean_forms(self, expr, tag, degree=4):
        ds = self.measure("ds", degree, tag)
        one = dolfinx.fem.Constant(self.mesh, dolfinx.default_scalar_type(1.0))
        return (dolfinx.fem.form(expr * ds, jit_options=self.jit_options),
                dolfinx.fem.form(one * ds, jit_options=self.jit_options))

    def _mean(self, forms):
        val, length = (self.comm.allreduce(dolfinx.fem.assemble_scalar(f)) for f in forms)
        return val / length

    def edge_mean(self, expr, tag, degree=4):
        """Mean of a UFL scalar over the edges tagged ``tag`` (collective; compiles a form).

        Args:
            expr: UFL scalar expression on the mesh.
            tag: facet tag of the edges.
            degree: quadrature degree.

        Returns:
            The integral of ``expr`` over the edges divided by their length (a float).
        """
        return self._mean(self._edge_mean_forms(expr, tag, degree))

    # ---------------------------------------------------------------- evaluation
    def constants_key(self) -> bytes:
        """Digest of the values of the forms' Constants (load factor, shrinkage, ...).

        Returns:
            16 bytes: what changes the state-independent blocks of the Hessian (a saddle
            point's multiplier block). Local to this rank (the Constants are the same on all).
        """
        h = hashlib.blake2b(digest_size=16)
        for c in self._constants:
            h.update(np.asarray(c.value).tobytes())
        return h.digest()

    def state_key(self) -> bytes:
        """Digest of what the Jacobian depends on and a solve changes.

        Returns:
            16 bytes hashing the state q (this rank's entries) and the values of the forms'
            Constants (load factor, shrinkage, ...). Local: compare it on every rank
            (leafshell.solve.stability does).
        """
        h = hashlib.blake2b(self.q.x.array.tobytes(), digest_size=16)
        for c in self._constants:
            h.update(np.asarray(c.value).tobytes())
        return h.digest()

    def action_form(self, w):
        """The compiled form of the Jacobian's action on ``w``, compiled once per ``w``.

        Args:
            w: a Function of ``V``.

        Returns:
            The dolfinx form whose assembly gives H(q) w without a matrix.
        """
        key = id(w)
        if key not in self._action_forms:
            self._action_forms[key] = (w, dolfinx.fem.form(ufl.action(self._jacobian_ufl, w),
                                                            jit_options=self.jit_options))
        return self._action_forms[key][1]

    def after_step(self):
        """Call after each accepted step: re-centres the branch of the edge-moment angles (collective)."""
        for ref, forms in self._moment_refs:
            ref.value = self._mean(forms)

    @property
    def num_dofs(self) -> int:
        """Global number of unknowns (the size of ``q`` over all ranks)."""
        return self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
