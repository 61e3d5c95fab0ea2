"""Every option of a leaf run, in one table: name, type, default, unit, rule, choices, doc.

LeafConfig's fields, the checks of single values, the reading of TOML and ``--set`` values,
``leafshell run --help`` and docs/options.md are all made from OPTIONS. Adding an option is
one line here (plus its use); a check that ties two options together goes in
``leafshell.leaf.config.validate``.

Types: "float" (finite, 0 or of magnitude 1e-100 to 1e100; an integer is read as a float,
``true`` is not a number), "bool"
(``true`` or ``false`` only), "int"
(4.0 is read as 4, 4.9 is refused), "str", "floats" (a list of numbers) and "points" (a list
of [x, y] pairs). Rules: "> a", ">= a", "(a, b)", "[a, b)" and the like, "0 or > a".
Units: mm for lengths, MPa for moduli (so energies are in N mm), "-" for plain numbers.

Regenerate docs/options.md with ``python -m leafshell.leaf.option_table > docs/options.md``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from leafshell.leaf.mesh_sizing import SIZINGS
from leafshell.shell.models import MODEL_NAMES

TYPES = ("float", "bool", "int", "str", "floats", "points")


# ----------------------------------------------------------------------------- rules
_NUM = r"\s*(-?[0-9.]+(?:e-?[0-9]+)?)\s*"


def rule_test(rule: str):
    """A predicate (number -> bool) for ``rule``; ValueError for a rule it cannot read."""
    if m := re.fullmatch(rf"(>=|>|<=|<){_NUM}", rule):
        op, a = m.group(1), float(m.group(2))
        return {">": lambda v: v > a, ">=": lambda v: v >= a, "<": lambda v: v < a, "<=": lambda v: v <= a}[op]
    if m := re.fullmatch(rf"([\[(]){_NUM},{_NUM}([\])])", rule):
        lo, a, b, hi = m.group(1), float(m.group(2)), float(m.group(3)), m.group(4)
        return lambda v: (v >= a if lo == "[" else v > a) and (v <= b if hi == "]" else v < b)
    if m := re.fullmatch(rf"0 or >{_NUM}", rule):
        a = float(m.group(1))
        return lambda v: v == 0 or v > a
    raise ValueError(f"cannot read the rule {rule!r}")


def rule_text(rule: str) -> str:
    """The rule as the end of 'must be ...' ('> 0', 'in [0, 1)', '0 or > 1')."""
    return f"in {rule}" if rule[:1] in "[(" else rule


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class Option:
    """One run option. ``rule`` constrains a number (see the module docstring); ``choices``
    the values of a str option; ``resume``: may change on --restart ("raise": only upwards;
    "any": it does not change the result, e.g. a limit)."""

    name: str
    type: str
    default: object
    unit: str
    doc: str
    rule: str = ""
    choices: tuple = ()
    resume: str = ""

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"option {self.name}: unknown type {self.type!r}")
        if self.rule:
            rule_test(self.rule)  # a rule that cannot be read fails at import

    def allowed(self) -> str:
        """The allowed values in words: 'one of a, b', '> 0', 'in [0, 1)' or ''."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        return rule_text(self.rule) if self.rule else ""

    def help_line(self) -> str:
        """'name = default unit  doc; allowed' for --help."""
        unit = "" if self.unit == "-" else f" {self.unit}"
        allowed = self.allowed()
        return f"{self.name} = {format_value(self.default)}{unit}  {self.doc}" + (f"; {allowed}" if allowed else "")


_O = Option
OPTIONS: tuple[Option, ...] = (
    # geometry and material
    _O("W", "float", 10.0, "mm", "leaf width, across the midvein (y)", "> 0"),
    _O("L", "float", 20.0, "mm", "leaf length, along the midvein (x)", "> 0"),
    _O("h", "float", 0.075, "mm", "lamina thickness", "> 0"),
    _O("R", "float", 0.25, "mm", "midvein half-width (the radius of the paper's cylinder), below W/2", "> 0"),
    _O("E_l", "float", 30.0, "MPa", "Young's modulus of the lamina", "> 0"),
    _O("E_v", "float", 1000.0, "MPa", "Young's modulus of the midvein cylinder or rod (midvein = cylinder, rod)", "> 0"),
    _O("nu", "float", 0.48, "-", "Poisson ratio (0.5: incompressible; the plane-stress laws divide by 1 - nu and "
       "1 - nu^2 only)", "(-1, 0.5]"),
    _O("shape", "str", "rectangle", "-", "outline of the leaf: W x L rectangle, ellipse of axes W and L, or outline",
      choices=("rectangle", "ellipse", "outline")),
    _O("outline", "points", [], "mm", "closed polyline [[x, y], ...] around the origin (shape = outline, >= 3 points)"),
    _O("taper_tip", "float", -1.0, "mm", "midvein half-width at the tip, linear from R at the base "
       "(negative: no taper)"),
    _O("midvein", "str", "cylinder", "-", "cylinder: a strip as stiff as a cylinder (R, E_v); strip: strip_thickness, "
      "strip_modulus; rod: a rod of radius R, modulus E_v, Poisson ratio nu on the centre line y = 0, the lamina "
      "shrinking everywhere (koiter or fvk, profile step, rectangle or ellipse)", choices=("cylinder", "strip", "rod")),
    _O("strip_thickness", "float", 0.0, "mm", "thickness of an explicit midvein strip (midvein = strip)", ">= 0"),
    _O("strip_modulus", "float", 0.0, "MPa", "Young's modulus of an explicit midvein strip (midvein = strip)", ">= 0"),
    _O("rod_band", "float", 0.0, "mm", "half-width of the structured mesh band around a rod midvein's line "
       "(midvein = rod; 0: W/40; the mesh does not depend on R), below W/2", ">= 0"),
    _O("midvein_joint", "str", "rigid", "-", "how the lamina meets a midvein strip (midvein = cylinder, strip): "
       "rigid, one continuous shell; hinged, the strip's edges |y| = R(x) carry only a rotational spring of "
       "joint_stiffness (koiter or fvk)", choices=("rigid", "hinged")),
    _O("joint_stiffness", "float", 1.0, "-", "rotational spring of a hinged midvein joint per unit length, in "
       "units of D_l / W, D_l = E_l h^3 / (12 (1 - nu^2)) (midvein_joint = hinged)", "> 0"),
    _O("profile", "str", "step", "-", "shrinkage across the midvein edge: a step, or tanh of width zeta0",
      choices=("step", "tanh")),
    _O("zeta0", "float", 0.0, "mm", "width of the tanh shrinkage profile (profile = tanh)", ">= 0"),
    # discretisation
    _O("model", "str", "koiter", "-", "shell model (koiter-hhj: koiter with bending = hhj and membrane = blend, "
       "the discretisation of docs/models.md)", choices=MODEL_NAMES),
    _O("penalty", "float", 0.0, "-", "interior-penalty parameter of koiter and fvk (0: the model's default)", ">= 0"),
    _O("membrane", "str", "auto", "-", "koiter's membrane strain: the displacement's (full), or interpolated into the "
       "Regge space against membrane locking of curved states (regge), or a PSRI share h^2/h_cell^2 of the full "
       "strain and the rest Regge's (blend); auto: blend with bending hhj, else full (docs/models.md)",
       choices=("auto", "full", "regge", "blend")),
    _O("bending", "str", "auto", "-", "koiter's bending form: C0 interior penalty (penalty), or the bending moment "
       "as an HHJ unknown, no penalty (hhj; with membrane = blend the discretisation of docs/models.md; no midvein "
       "joint); auto: hhj where it applies (penalty 0, a rigid joint, profile step, no geometric imperfection, "
       "membrane auto or blend), else penalty: the cheapest that meets 2 % on the leaves measured (docs/models.md)",
       choices=("auto", "penalty", "hhj")),
    _O("h_lamina", "float", 1.0, "mm", "mesh size away from the midvein", "> 0"),
    _O("h_edge", "float", 0.0, "mm", "mesh size at the outer edge, growing by mesh_grading inwards (0: no edge "
       "refinement; the run warns when edge cells are too coarse for edge waves at eps0_max)", ">= 0"),
    _O("cells_across_vein", "int", 4, "-", "elements across the midvein strip", ">= 4"),
    _O("mesh_grading", "float", 0.2, "mm/mm", "growth of the mesh size per unit distance from the midvein", "> 0"),
    _O("vein_cell_aspect", "float", 4.0, "-", "midvein cells this many times longer along the strip than across "
      "(1: isotropic; tapered strips stay isotropic)", ">= 1"),
    _O("mesh_sizing", "str", "physics", "-", "physics: each mesh option above left at its default is lowered to what "
       "the midvein's boundary layer (width W^(1/3) h^(2/3)) and the lamina need at the error accuracy (one set "
       "to another value is used as given); edge-waves: also h_edge, a quarter of the edge-wave length at "
       "eps0_max; options: every option as given (leafshell/leaf/mesh_sizing.py, docs/models.md)",
       choices=SIZINGS),
    _O("max_dofs", "int", 500000, "-", "refuse a mesh whose estimated number of unknowns exceeds this", ">= 1",
      resume="any"),
    _O("error_estimate", "str", "refine", "-", "refine: the end state is relaxed on the mesh refined once and "
       "summary.json states the relative discretisation error of energy, kappa_x, w_max/W and fold angle "
       "(leafshell/leaf/error_estimate.py); none: no estimate", choices=("refine", "none"), resume="any"),
    _O("accuracy", "float", 0.02, "-", "relative discretisation error aimed at: it sizes the mesh (mesh_sizing "
       "physics, edge-waves) and the run warns when an estimated error is above it", "(0, 1)"),
    # continuation
    _O("eps0_start", "float", 0.0, "-", "shrinkage of the first state, solved from the seeded state; below eps0_max",
      "[0, 1)"),
    _O("eps0_max", "float", 0.1, "-", "final shrinkage (may be raised on --restart to continue a run)", "[0, 1)",
      resume="raise"),
    _O("eps0_stations", "floats", [], "-", "shrinkages the path lands on exactly, besides its adaptive steps",
      "(0, 1)"),
    _O("continuation", "str", "natural", "-", "natural: steps in eps0 with branch switching; arclength: passes limit "
      "points, no switching", choices=("natural", "arclength")),
    _O("branch_switch", "bool", True, "-", "false: follow the branch the leaf starts on through any unstable stretch "
       "(reported UNSTABLE, nothing bisected), to compare seeded modes on their own branches"),
    _O("release_eps0", "float", 0.0, "-", "0: off; > 0: the paper's path (ABAQUS static, no imperfection): the flat "
       "branch is held up to release_eps0 (no bisection, switch or descent; its unstable states reported UNSTABLE), "
       "then let go (noise of 1e-3 h in w, a pseudo-transient flow along the fastest-growing direction: "
       "leafshell/solve/release.py), then the regular path to eps0_max; in (eps0_start, eps0_max], natural, no seed",
       "[0, 1)"),
    _O("step", "float", 0.002, "-", "first continuation step in eps0", "> 0"),
    _O("max_step", "float", 0.01, "-", "largest continuation step in eps0", "> 0"),
    _O("max_step_rel", "float", 0.5, "-", "no step longer than this fraction of eps0 - eps0_start (0: off), so steps "
       "past a critical strain near 0 grow geometrically", ">= 0"),
    _O("bisect_rtol", "float", 1e-3, "-", "relative width of the bracket a critical eps0 is bisected to", "> 0"),
    _O("newton_step_limit", "float", 0.025, "W", "largest displacement change of one Newton update, as a fraction of W "
      "(0: no limit)", ">= 0"),
    _O("newton_max_it", "int", 25, "-", "Newton iterations before a step counts as failed and is cut", ">= 2"),
    _O("newton_divergence", "float", 100.0, "-", "a step fails once Newton's residual exceeds this multiple of its "
      "first one (0: off)", "0 or > 1"),
    _O("newton_stall", "int", 5, "-", "a step fails once this many Newton iterations in a row brought its residual "
      "below none before them (0: off)", ">= 0"),
    _O("descent_step", "float", 0.0, "-", "0: energy descent on any failed step; > 0: only on failed steps up to this "
      "size in eps0 (longer ones are halved first)", ">= 0"),
    _O("descent_max_it", "int", 1000, "-", "the most factorisations of one energy descent (either descent_method, and "
       "the release's flow): a failed step is cut, a failed release ends the run", ">= 1", resume="any"),
    _O("descent_method", "str", "shifted", "-", "how a failed step (a snap) or start descends to a minimum before "
       "Newton: shifted (Levenberg-Marquardt-shifted Newton, leafshell/solve/descent.py), curvature (also along "
       "the Hessian's negative direction) or flow (the release's pseudo-transient flow, leafshell/solve/release.py)",
       choices=("shifted", "flow", "curvature")),
    _O("mode_search_reuse", "bool", True, "-", "the critical-mode search (SLEPc shift-invert at 0) solves with the "
       "state's Hessian factor; false: it factors on its own"),
    # seeds
    _O("seed", "str", "none", "-", "initial perturbation; C: an arc along x, S: an S along x, fold: a V across "
      "the midvein, random: noise, eigenmode: the flat leaf's softest Hessian mode",
      choices=("none", "C", "S", "fold", "random", "eigenmode")),
    _O("seed_amplitude", "float", 0.0, "mm", "seed amplitude, max |w|", ">= 0"),
    _O("seed_as", "str", "state", "-", "state: a perturbation of the first state (needs eps0_start > 0); geometry: an "
      "imperfect stress-free reference (koiter, naghdi)", choices=("state", "geometry")),
    _O("seed_eps0", "float", 0.0, "-", "eps0 at which the eigenmode seed is computed (0: the first step)", "[0, 1)"),
    # output
    _O("sample_nx", "int", 81, "-", "sample points along x for the measurements and path.h5's surfaces", ">= 5"),
    _O("sample_ny", "int", 41, "-", "sample points along y", ">= 5"),
    _O("surfaces_every", "int", 1, "-", "store the deformed surface in path.h5 every this many steps", ">= 1"),
)
del _O

BY_NAME = {o.name: o for o in OPTIONS}


# ----------------------------------------------------------------------------- text
def format_value(v) -> str:
    """A value as it is written in TOML (strings quoted in lists only)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, list):
        return "[" + ", ".join(format_value(x) if not isinstance(x, str) else f'"{x}"' for x in v) + "]"
    return str(v)


def help_text() -> str:
    """The option list of ``leafshell run --help``: every key with its default and unit."""
    return "\n".join("  " + o.help_line() for o in OPTIONS)


def markdown() -> str:
    """docs/options.md (a test checks that the file is this text)."""
    lines = ["# Options of a leaf run", "",
             "Generated from `leafshell/leaf/option_table.py` by "
             "`python -m leafshell.leaf.option_table > docs/options.md`; a test checks it is current.", "",
             "Give them in a TOML file (at top level or under `[leaf]`) or as `--set KEY=VALUE` "
             "(`leafshell run --help` lists them too). Values are read as TOML: `true` is not a number, "
             "an integer option refuses `4.9`, `inf` and `nan` are refused. Units: mm, MPa, N mm.", "",
             "| option | type | default | unit | allowed | meaning |", "|---|---|---|---|---|---|"]
    for o in OPTIONS:
        allowed = o.allowed() or "any"
        if o.resume == "raise":
            allowed += "; may be raised on --restart"
        elif o.resume:
            allowed += "; may change on --restart"
        lines.append(f"| `{o.name}` | {o.type} | `{format_value(o.default)}` | {o.unit} | {allowed} | {o.doc} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
