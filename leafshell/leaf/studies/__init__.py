"""Studies of the leaf beyond one run: the critical strain, shapes at chosen strains, the
paper's parameters (midveins matched to its cylinder) and modes.

Used by demos and benchmarks; a run (:func:`leafshell.leaf.run_leaf`) does not need them.
Names are loaded on first use.
"""

from leafshell.runtime.lazy import lazy_exports

_EXPORTS = {
    "CriticalStrain": "leafshell.leaf.studies.critical", "critical_strain": "leafshell.leaf.studies.critical",
    "ShapeAt": "leafshell.leaf.studies.stations", "shape_at": "leafshell.leaf.studies.stations",
    "E_L": "leafshell.leaf.studies.paper", "coarse_leaf": "leafshell.leaf.studies.paper",
    "cylinder_ratios": "leafshell.leaf.studies.paper", "matched_strip": "leafshell.leaf.studies.paper",
    "paper_midvein": "leafshell.leaf.studies.paper", "paper_rod": "leafshell.leaf.studies.paper",
    "with_ratio": "leafshell.leaf.studies.paper", "paper_mode": "leafshell.leaf.studies.paper",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
