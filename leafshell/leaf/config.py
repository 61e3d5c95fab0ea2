"""The leaf scenario's configuration: LeafConfig, made from the option table, and its checks.

Units: lengths in mm, moduli in MPa (N/mm^2), so energies are in N mm. Every value is
checked before anything is computed or written (ValueError naming the key). The fields,
their defaults and the checks of single values come from
:data:`leafshell.leaf.option_table.OPTIONS`; :func:`validate` adds the checks that tie
options together.
"""

from __future__ import annotations

import math
from dataclasses import asdict, field, fields, make_dataclass

from leafshell.leaf.option_table import BY_NAME, OPTIONS, format_value, rule_test, rule_text

_PY_TYPES = {"float": float, "bool": bool, "int": int, "str": str, "floats": list, "points": list}


def _field(o):
    if isinstance(o.default, list):
        return o.name, list, field(default_factory=lambda d=o.default: list(d))
    return o.name, _PY_TYPES[o.type], field(default=o.default)


def _as_dict(self) -> dict:
    """The options as a flat dict {name: value} (lists copied).

    Returns:
        The dict, as from_dict reads it back.
    """
    return asdict(self)


def _arg_line(o) -> str:
    """The Args: entry of option ``o`` in LeafConfig's docstring: doc, default, unit, allowed values."""
    unit = "" if o.unit == "-" else f" {o.unit}"
    allowed = o.allowed()
    return f"    {o.name}: {o.doc} (default {format_value(o.default)}{unit}" + (f"; {allowed})" if allowed else ")")


LeafConfig = make_dataclass("LeafConfig", [_field(o) for o in OPTIONS], namespace={"as_dict": _as_dict})
LeafConfig.__module__ = __name__
LeafConfig.__doc__ = ("A leaf run's options (defaults: the paper's Fig. 3 leaf); see docs/options.md.\n\n"
                      "Build one with :func:`from_dict` or :func:`load` (checked); a LeafConfig made directly\n"
                      "is not checked: pass it to :func:`validate`. Lengths in mm, moduli in MPa.\n\n"
                      "Args:\n" + "\n".join(_arg_line(o) for o in OPTIONS))

# the choices, by name, for callers that list them
MODELS, SHAPES, MIDVEINS, PROFILES, SEEDS, SEED_AS, CONTINUATIONS = (
    BY_NAME[k].choices for k in ("model", "shape", "midvein", "profile", "seed", "seed_as", "continuation"))


def _fail(key, msg):
    raise ValueError(f"config: {key}: {msg}")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


TINY, HUGE = 1e-100, 1e100  # a float option is 0 or of a magnitude in [TINY, HUGE]
MAX_CELLS_ACROSS = 1e6  # a mesh size at least this fraction of the leaf's size
KOITER_HHJ = {"bending": "hhj", "membrane": "blend"}  # what model koiter-hhj stands for


def _moderate(v) -> bool:
    return v == 0 or TINY <= abs(v) <= HUGE


def coerce(key: str, value):
    """``value`` as option ``key``'s type.

    A float option takes any finite number but not a bool, an int option an integral number,
    a str option text, a list option a list of finite numbers (or of [x, y] pairs). Choices
    and rules are not checked here (validate does).

    Args:
        key: an option name (KeyError for an unknown one).
        value: the value as read (TOML, ``--set`` or Python).

    Returns:
        The value as a float, bool, int, str, list of floats or list of [x, y] float pairs.

    Raises:
        ValueError: a value of the wrong type, naming the key.
    """
    o = BY_NAME[key]
    t = o.type
    if t == "float":
        if not _is_number(value):
            _fail(key, f"expects a number, got {value!r}")
        if not math.isfinite(value):
            _fail(key, f"must be a finite number, got {value!r}")
        if not _moderate(value):
            _fail(key, f"must be 0 or of magnitude 1e-100 to 1e100, got {value!r}")
        return float(value)
    if t == "bool":
        if not isinstance(value, bool):
            _fail(key, f"expects true or false, got {value!r}")
        return value
    if t == "int":
        if not _is_number(value) or not math.isfinite(value) or value != int(value):
            _fail(key, f"expects an integer, got {value!r}")
        return int(value)
    if t == "str":
        if not isinstance(value, str):
            _fail(key, f"expects one of {', '.join(o.choices)}, got {value!r}" if o.choices
                  else f"expects text, got {value!r}")
        return value
    if t == "floats":
        if not (isinstance(value, list) and all(_is_number(v) and math.isfinite(v) for v in value)):
            _fail(key, f"expects a list of numbers like [0.01, 0.02], got {value!r}")
        if not all(_moderate(v) for v in value):
            _fail(key, f"each must be 0 or of magnitude 1e-100 to 1e100, got {value!r}")
        return [float(v) for v in value]
    # points
    if not (isinstance(value, list) and all(isinstance(p, list) and len(p) == 2 and all(
            _is_number(v) and math.isfinite(v) and _moderate(v) for v in p) for p in value)):
        _fail(key, f"expects a list of [x, y] points like [[0, 0], [10, 0], [5, 8]], got {value!r}")
    return [[float(x), float(y)] for x, y in value]


def _check_single(c) -> None:
    """Type, rule and choices of every option, one at a time."""
    for o in OPTIONS:
        v = coerce(o.name, getattr(c, o.name))
        if o.choices and v not in o.choices:
            _fail(o.name, f"unknown value {v!r}; choose one of {', '.join(o.choices)}")
        if o.rule:
            test = rule_test(o.rule)
            values = v if isinstance(v, list) else [v]
            bad = [x for x in values if not test(x)]
            if bad:
                what = "each must be" if isinstance(v, list) else "must be"
                _fail(o.name, f"{what} {rule_text(o.rule)}, got {bad if isinstance(v, list) else v!r}")


def discretisation(c) -> tuple[str, str]:
    """The (bending, membrane) a koiter leaf runs with, ``auto`` resolved.

    ``bending = auto`` is hhj (the bending moment an HHJ unknown, no penalty) wherever it
    applies: penalty 0, a rigid midvein joint, the step profile, no geometric imperfection and
    membrane auto or blend; elsewhere penalty. ``membrane = auto`` is blend with hhj, full with
    penalty. On the Fig. 3 and Fig. 4 leaves hhj on the default mesh is the cheapest
    discretisation measured whose energy and kappa_x are within 2 % of the mesh limit
    (docs/models.md, "The default discretisation").

    Args:
        c: a LeafConfig.

    Returns:
        (bending, membrane): ("penalty", "full") for a model other than koiter, where neither
        applies.
    """
    if c.model == "koiter-hhj":
        return KOITER_HHJ["bending"], KOITER_HHJ["membrane"]
    if c.model != "koiter":
        return "penalty", "full"
    geometric_seed = c.seed != "none" and c.seed_as == "geometry"
    hhj_applies = (c.penalty == 0 and c.midvein_joint == "rigid" and c.profile == "step" and not geometric_seed
                   and c.membrane in ("auto", "blend"))
    bending = ("hhj" if hhj_applies else "penalty") if c.bending == "auto" else c.bending
    membrane = ("blend" if bending == "hhj" else "full") if c.membrane == "auto" else c.membrane
    return bending, membrane


def validate(c):
    """Check every option of ``c`` alone and the rules that tie options together.

    Args:
        c: a LeafConfig (lengths in mm and moduli in MPa by convention; any consistent units).

    Returns:
        ``c`` itself, unchanged.

    Raises:
        ValueError: for the first bad value, naming the key ('config: KEY: reason').
    """
    _check_single(c)
    koiter = c.model in ("koiter", "koiter-hhj")
    for k, v in KOITER_HHJ.items():
        if c.model == "koiter-hhj" and getattr(c, k) not in ("auto", v):
            _fail(k, f"model koiter-hhj is koiter with bending = hhj and membrane = blend, got {k} = {getattr(c, k)}: "
                     f"leave {k} out or use model koiter")
    size = _leaf_size(c)
    for k in ("h_lamina", "h_edge"):
        if getattr(c, k) > 0 and size / getattr(c, k) > MAX_CELLS_ACROSS:
            _fail(k, f"must be at least {1 / MAX_CELLS_ACROSS:g} of the leaf's size ({size:g}), got {getattr(c, k)!r}")
    if c.R >= c.W / 2:
        _fail("R", f"midvein half-width R = {c.R} must be below W/2 = {c.W / 2}")
    if c.penalty > 0 and c.model == "naghdi":
        _fail("penalty", "naghdi has no interior penalty (koiter and fvk do)")
    if c.membrane not in ("auto", "full") and not koiter:
        _fail("membrane", f"membrane = {c.membrane} is an option of koiter, not of {c.model}")
    if c.bending not in ("auto", "penalty") and not koiter:
        _fail("bending", f"bending = {c.bending} is an option of koiter, not of {c.model}")
    bending, membrane = discretisation(c)
    if bending == "hhj" and c.penalty > 0:
        _fail("penalty", "bending = hhj has no interior penalty (leave penalty = 0)")
    if bending == "hhj" and membrane == "regge":
        _fail("membrane", "bending = hhj with the pure Regge membrane has spurious soft modes under load (a false "
              "limit point on the semi-cylinder, docs/models.md): use membrane = blend")
    if bending == "hhj" and c.midvein_joint != "rigid":
        _fail("bending", "bending = hhj does not support a midvein joint")
    if membrane != "full" and c.profile == "tanh":
        _fail("membrane", f"membrane = {membrane} interpolates the displacement's strain only: with the tanh profile a "
              "stress-free state would keep a residual strain (use profile = step)")
    if membrane != "full" and c.seed != "none" and c.seed_as == "geometry":
        _fail("membrane", f"membrane = {membrane} with an imperfect reference (seed_as = geometry) would keep a residual "
              "strain in the shrunk stress-free state (seed as state instead)")
    if c.midvein == "strip" and not (c.strip_thickness > 0 and c.strip_modulus > 0):
        _fail("strip_thickness", "an explicit midvein strip needs strip_thickness > 0 and strip_modulus > 0")
    if c.midvein == "rod":
        _check_rod(c)
    if c.midvein_joint == "hinged" and c.midvein == "rod":
        _fail("midvein_joint", "a hinged joint lies at the edges of a midvein strip: use midvein cylinder or strip")
    if c.midvein_joint == "hinged" and c.model == "naghdi":
        _fail("midvein_joint", "a hinged joint needs model koiter or fvk (naghdi's rotations are continuous)")
    if c.profile == "tanh" and not c.zeta0 > 0:
        _fail("zeta0", "the tanh profile needs zeta0 > 0")
    if c.shape == "outline" and len(c.outline) < 3:
        _fail("outline", "shape 'outline' needs at least 3 points [[x, y], ...]")
    if c.seed != "none" and not c.seed_amplitude > 0:
        _fail("seed_amplitude", "a seed needs seed_amplitude > 0")
    if c.seed != "none" and c.seed_as == "geometry" and c.model == "fvk":
        _fail("seed_as", "a geometric imperfection needs a curved reference: use model koiter or naghdi")
    if not (c.eps0_start == 0.0 or c.eps0_start < c.eps0_max):
        _fail("eps0_start", f"must lie in [0, eps0_max = {c.eps0_max}), got {c.eps0_start}")
    if c.seed != "none" and c.seed_as == "state" and c.eps0_start == 0.0:
        _fail("seed_as", "a state seed relaxes back to the flat leaf at eps0 = 0: give eps0_start > 0 "
                         "(the seed then picks the branch) or seed_as = 'geometry'")
    if c.release_eps0 > 0:
        _check_release(c)
    bad = [v for v in c.eps0_stations if v > c.eps0_max]
    if bad:
        _fail("eps0_stations", f"each must lie in (0, eps0_max = {c.eps0_max}], got {bad}")
    return c


def _leaf_size(c) -> float:
    """The leaf's largest extent: max(W, L), or the outline's bounding box."""
    if c.shape == "outline" and c.outline:
        pts = list(zip(*c.outline))
        return max(max(p) - min(p) for p in pts)
    return max(c.W, c.L)


def no_effect(c) -> list[str]:
    """Notes on the options of ``c`` that change nothing: a mesh size above the leaf's size (the
    mesh is the one the size graded from the midvein gives, the same for any such value), an
    edge size not below h_lamina (no edge refinement).

    Args:
        c: a checked LeafConfig.

    Returns:
        One line per such option (empty if none).
    """
    out = []
    size = _leaf_size(c)
    if c.h_lamina > size:
        out.append(f"h_lamina = {c.h_lamina:g} is above the leaf's size ({size:g}): the mesh is the one for "
                   f"h_lamina = {size:g} (graded from the midvein by mesh_grading)")
    if c.h_edge >= c.h_lamina:
        out.append(f"h_edge = {c.h_edge:g} is not below h_lamina = {c.h_lamina:g}: no edge refinement")
    return out


def _check_release(c) -> None:
    """The paper's path (release_eps0 > 0): released inside the run, from the perfect leaf, by natural steps."""
    if not c.eps0_start < c.release_eps0 <= c.eps0_max:
        _fail("release_eps0", f"must lie in (eps0_start = {c.eps0_start}, eps0_max = {c.eps0_max}] (0: off), "
                              f"got {c.release_eps0}")
    if c.continuation != "natural":
        _fail("release_eps0", "the release is a move of natural continuation: use continuation = natural")
    if c.seed != "none":
        _fail("release_eps0", "the paper's path holds the perfect leaf's flat branch: no seed (seed = none)")


def _check_rod(c) -> None:
    """A rod midvein: a model with a rod, a uniformly shrinking lamina, a band that fits."""
    if c.model == "naghdi":
        _fail("midvein", "a rod midvein needs model koiter or fvk (naghdi has no rod coupling)")
    if c.profile != "step":
        _fail("profile", "a rod midvein has a uniformly shrinking lamina: profile must be 'step'")
    if c.shape not in ("rectangle", "ellipse"):
        _fail("shape", "a rod midvein needs a rectangle or an ellipse")
    if not c.rod_band < c.W / 2:
        _fail("rod_band", f"must lie in [0, W/2 = {c.W / 2}) (0: W/40), got {c.rod_band!r}")


def from_dict(d: dict):
    """A checked LeafConfig from a flat dict of options (the others keep their defaults).

    Args:
        d: {option name: value}.

    Returns:
        The LeafConfig, checked by :func:`validate`.

    Raises:
        ValueError: an unknown key, or a bad value (naming the key).
    """
    names = [f.name for f in fields(LeafConfig)]
    unknown = sorted(set(d) - set(names))
    if unknown:
        raise ValueError(f"config: unknown option(s) {', '.join(unknown)}; known: {', '.join(names)}")
    d = {k: coerce(k, v) for k, v in d.items()}
    if d.get("model") == "koiter-hhj":  # koiter with HHJ bending and the blended membrane (validate refuses others)
        validate(LeafConfig(**d))
        d = {**d, "model": "koiter", **{k: v for k, v in KOITER_HHJ.items() if d.get(k, "auto") == "auto"}}
    return validate(LeafConfig(**d))


def same_result(a, b) -> bool:
    """Whether two LeafConfigs give the same run.

    Args:
        a: a LeafConfig.
        b: another LeafConfig.

    Returns:
        True if they differ at most in options that do not change the result (option_table's
        resume = "any"); mesh options are compared as the mesh uses them (mesh_sizing
        resolved, leafshell.leaf.mesh_sizing.sized).
    """
    from leafshell.leaf.mesh_sizing import sized

    a, b = sized(a), sized(b)
    return all(getattr(a, o.name) == getattr(b, o.name) for o in OPTIONS if o.resume != "any")


def differences(a, b, *, resumable=False) -> list[str]:
    """The options in which two LeafConfigs differ.

    Args:
        a: the LeafConfig before (e.g. the run's).
        b: the LeafConfig after (e.g. a --restart's).
        resumable: leave out the options that may change on --restart (option_table's
            ``resume``): eps0_max only when it is raised.

    Returns:
        'key: a -> b' lines, in the order of the option table; mesh options as the mesh uses
        them (mesh_sizing resolved).
    """
    from leafshell.leaf.mesh_sizing import sized

    a, b = sized(a), sized(b)
    out = []
    for o in OPTIONS:
        va, vb = getattr(a, o.name), getattr(b, o.name)
        if va == vb:
            continue
        if resumable and (o.resume == "any" or (o.resume == "raise" and vb > va)):
            continue
        out.append(f"{o.name}: {va!r} -> {vb!r}")
    return out


# reading options from TOML and --set (kept importable from here: leafshell.leaf.config.load, ...)
from leafshell.leaf.config_files import apply_overrides, load, override_keys, parse_value, read_toml  # noqa: E402,F401
