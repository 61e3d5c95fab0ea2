"""The leaf scenario's configuration: defaults (the paper's Fig. 3 leaf), TOML, checks.

Units: lengths in mm, moduli in MPa (N/mm^2), so energies are in N mm. Every value is
checked before anything is computed or written (ValueError with the offending key).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields

MODELS = ("koiter", "naghdi", "fvk")
SHAPES = ("rectangle", "ellipse", "outline")
MIDVEINS = ("cylinder", "strip", "rod")
PROFILES = ("step", "tanh")
SEEDS = ("none", "C", "S", "random", "eigenmode")
SEED_AS = ("state", "geometry")
CONTINUATIONS = ("natural", "arclength")


@dataclass
class LeafConfig:
    """Leaf W x L (mm), lamina thickness h, midvein half-width R, moduli E_l, E_v (MPa), nu.

    midvein: 'cylinder' (strip equivalent to a cylinder of radius R, modulus E_v), 'strip'
    (explicit strip_thickness, strip_modulus) or 'rod' (a rod of radius R, modulus E_v, Poisson
    ratio nu on the centre line y = 0; the lamina shrinks everywhere; koiter or fvk, profile
    step, rectangle or ellipse; rod_band: half-width of the mesh's structured band around the
    line, mm, 0: W/40, independent of R). profile: 'step' or 'tanh' (zeta0).
    penalty: interior-penalty parameter of koiter/fvk (0: the default, 10 for P2).
    h_lamina: mesh size away from the midvein; cells_across_vein (>= 4); mesh_grading: growth
    of the mesh size per unit distance from the midvein (a ratio, mm/mm); vein_cell_aspect
    (>= 1): midvein cells that many times longer along the strip than across it (structured
    layers; the lamina next to the strip starts from that length; tapered strips and
    outlines whose layers are not four-sided bands stay isotropic).
    eps0_start: shrinkage of the first state (solved from the seeded state); eps0_max: final
    shrinkage; step/max_step: continuation steps in eps0; eps0_stations: strains the path lands
    on exactly (besides its adaptive steps), e.g. those of a figure; bisect_rtol: relative
    width of the bracket eps0_c is bisected to; newton_step_limit: largest displacement
    change of one Newton update as a fraction of W (longer updates are scaled down; 0: no
    limit), which keeps Newton from leaping away from a poor predictor near soft modes;
    newton_max_it: Newton iterations before a step counts as failed (and is cut);
    newton_divergence: a step counts as failed as soon as Newton's residual norm exceeds this
    multiple of its first one (0: off), so a diverging attempt hands over to the energy
    descent early;
    descent_step: 0 (default) tries an energy descent whenever Newton fails on a step (it
    finds the state a fold snaps to, but may also leave a branch Newton merely lost); > 0
    only for failed steps up to this size (in eps0), longer ones being halved first, which
    follows a chosen branch (e.g. a seeded S-mode) more faithfully; continuation: 'natural'
    (with branch switching) or 'arclength' (passes limit points, no switching).
    seed: 'none', 'C', 'S', 'random' or 'eigenmode' (the softest Hessian mode of the flat leaf
    at eps0 = seed_eps0, 0: the first step), of amplitude seed_amplitude (mm, max |w|);
    seed_as: 'state' (a perturbation of the initial state) or 'geometry' (an imperfection of
    the stress-free reference surface, z = amplitude * shape; koiter and naghdi only).
    """

    W: float = 10.0
    L: float = 20.0
    h: float = 0.075
    R: float = 0.25
    E_l: float = 30.0
    E_v: float = 1000.0
    nu: float = 0.48
    shape: str = "rectangle"
    outline: list = field(default_factory=list)
    taper_tip: float = -1.0  # R at the tip; negative: no taper
    midvein: str = "cylinder"
    strip_thickness: float = 0.0
    strip_modulus: float = 0.0
    rod_band: float = 0.0
    profile: str = "step"
    zeta0: float = 0.0
    model: str = "koiter"
    penalty: float = 0.0
    h_lamina: float = 1.0
    cells_across_vein: int = 4
    mesh_grading: float = 0.2
    vein_cell_aspect: float = 4.0
    eps0_start: float = 0.0
    eps0_max: float = 0.1
    continuation: str = "natural"
    step: float = 0.002
    max_step: float = 0.01
    bisect_rtol: float = 1e-3
    newton_step_limit: float = 0.025
    newton_max_it: int = 25
    newton_divergence: float = 100.0
    descent_step: float = 0.0
    seed: str = "none"
    seed_amplitude: float = 0.0
    seed_as: str = "state"
    seed_eps0: float = 0.0
    eps0_stations: list = field(default_factory=list)
    sample_nx: int = 81
    sample_ny: int = 41
    surfaces_every: int = 1

    def as_dict(self) -> dict:
        return asdict(self)


def _fail(key, msg):
    raise ValueError(f"config: {key}: {msg}")


def validate(c: LeafConfig) -> LeafConfig:
    """Raise ValueError for any bad value; returns c."""
    for k in ("W", "L", "h", "R", "E_l", "E_v", "h_lamina", "mesh_grading", "step", "max_step", "bisect_rtol"):
        v = getattr(c, k)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            _fail(k, f"must be a positive number, got {v!r}")
    if not (isinstance(c.vein_cell_aspect, (int, float)) and math.isfinite(c.vein_cell_aspect)
            and c.vein_cell_aspect >= 1):
        _fail("vein_cell_aspect", f"must be a number >= 1, got {c.vein_cell_aspect!r}")
    if c.R >= c.W / 2:
        _fail("R", f"midvein half-width R = {c.R} must be below W/2 = {c.W / 2}")
    if not -1.0 < c.nu < 0.5:
        _fail("nu", f"Poisson ratio must lie in (-1, 0.5), got {c.nu}")
    if not 0.0 <= c.eps0_max < 1.0:
        _fail("eps0_max", f"shrinkage must lie in [0, 1), got {c.eps0_max}")
    for key, choices in (("model", MODELS), ("shape", SHAPES), ("midvein", MIDVEINS), ("profile", PROFILES),
                         ("seed", SEEDS), ("seed_as", SEED_AS), ("continuation", CONTINUATIONS)):
        if getattr(c, key) not in choices:
            _fail(key, f"unknown value {getattr(c, key)!r}; choose one of {', '.join(choices)}")
    if not (math.isfinite(c.penalty) and c.penalty >= 0):
        _fail("penalty", f"must be >= 0 (0: the model's default), got {c.penalty}")
    if c.penalty > 0 and c.model == "naghdi":
        _fail("penalty", "naghdi has no interior penalty (koiter and fvk do)")
    if c.midvein == "strip" and not (c.strip_thickness > 0 and c.strip_modulus > 0):
        _fail("strip_thickness", "an explicit midvein strip needs strip_thickness > 0 and strip_modulus > 0")
    if c.midvein == "rod":
        _check_rod(c)
    if c.profile == "tanh" and not c.zeta0 > 0:
        _fail("zeta0", "the tanh profile needs zeta0 > 0")
    if c.shape == "outline" and len(c.outline) < 3:
        _fail("outline", "shape 'outline' needs at least 3 points [[x, y], ...]")
    if not (math.isfinite(c.descent_step) and c.descent_step >= 0):
        _fail("descent_step", f"must be >= 0 (0: descent on any failed step), got {c.descent_step}")
    if c.newton_max_it < 2:
        _fail("newton_max_it", f"must be at least 2, got {c.newton_max_it}")
    if not (math.isfinite(c.newton_divergence) and (c.newton_divergence == 0 or c.newton_divergence > 1)):
        _fail("newton_divergence", f"must be > 1 (or 0: off), got {c.newton_divergence}")
    if c.cells_across_vein < 4:
        _fail("cells_across_vein", f"need at least 4 elements across the midvein, got {c.cells_across_vein}")
    if c.seed != "none" and not c.seed_amplitude > 0:
        _fail("seed_amplitude", "a seed needs seed_amplitude > 0")
    if c.seed != "none" and c.seed_as == "geometry" and c.model == "fvk":
        _fail("seed_as", "a geometric imperfection needs a curved reference: use model koiter or naghdi")
    if not (c.eps0_start == 0.0 or 0.0 < c.eps0_start < c.eps0_max):
        _fail("eps0_start", f"must lie in [0, eps0_max = {c.eps0_max}), got {c.eps0_start}")
    if c.seed != "none" and c.seed_as == "state" and c.eps0_start == 0.0:
        _fail("seed_as", "a state seed relaxes back to the flat leaf at eps0 = 0: give eps0_start > 0 "
                         "(the seed then picks the branch) or seed_as = 'geometry'")
    if not (math.isfinite(c.newton_step_limit) and c.newton_step_limit >= 0):
        _fail("newton_step_limit", f"must be >= 0 (0: no limit), got {c.newton_step_limit}")
    bad = [v for v in c.eps0_stations if not (isinstance(v, (int, float)) and 0.0 < v <= c.eps0_max)]
    if bad:
        _fail("eps0_stations", f"each must lie in (0, eps0_max = {c.eps0_max}], got {bad}")
    if not 0.0 <= c.seed_eps0 < 1.0:
        _fail("seed_eps0", f"must lie in [0, 1), got {c.seed_eps0}")
    return c


def _check_rod(c: LeafConfig) -> None:
    """A rod midvein: a model with a rod, a uniformly shrinking lamina, a band that fits."""
    if c.model == "naghdi":
        _fail("midvein", "a rod midvein needs model koiter or fvk (naghdi has no rod coupling)")
    if c.profile != "step":
        _fail("profile", "a rod midvein has a uniformly shrinking lamina: profile must be 'step'")
    if c.shape not in ("rectangle", "ellipse"):
        _fail("shape", "a rod midvein needs a rectangle or an ellipse")
    if not (math.isfinite(c.rod_band) and 0 <= c.rod_band < c.W / 2):
        _fail("rod_band", f"must lie in [0, W/2) (0: W/40), got {c.rod_band!r}")


def _coerce(key, value, default):
    if isinstance(default, bool):
        return value if isinstance(value, bool) else str(value).lower() in ("1", "true", "yes")
    if isinstance(default, int) and not isinstance(default, bool):
        return int(value)
    if isinstance(default, float):
        return float(value)
    if isinstance(default, list):
        return list(value)
    return str(value)


def from_dict(d: dict) -> LeafConfig:
    """A checked LeafConfig from a flat dict; unknown keys are an error."""
    names = {f.name: f for f in fields(LeafConfig)}
    base = LeafConfig()
    unknown = sorted(set(d) - set(names))
    if unknown:
        raise ValueError(f"config: unknown option(s) {', '.join(unknown)}; known: {', '.join(names)}")
    kwargs = {}
    for k, v in d.items():
        try:
            kwargs[k] = _coerce(k, v, getattr(base, k))
        except (TypeError, ValueError):
            _fail(k, f"cannot read {v!r} as {type(getattr(base, k)).__name__}")
    return validate(LeafConfig(**{**base.as_dict(), **kwargs}))


def load(path=None, overrides=()) -> LeafConfig:
    """Config from a TOML file (optional) and 'key=value' overrides (applied last)."""
    d = {}
    if path is not None:
        with open(path, "rb") as f:
            d = tomllib.load(f)
        d = d.get("leaf", d)
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"--set expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        v = v.strip()
        if v.startswith("["):
            v = tomllib.loads(f"v = {v}")["v"]
        d[k] = v
    return from_dict(d)
