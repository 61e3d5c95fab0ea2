"""The drying leaf: a shrinking lamina on a non-shrinking midvein (the paper's model).

``LeafConfig`` holds a run's options (docs/options.md), ``load_config`` reads them from TOML
and ``--set`` values, ``run_leaf(config, out_dir)`` runs the leaf and returns its summary,
``run_sweep`` runs a grid of leaves. The leaf's meshes are in :mod:`leafshell.leaf.geometry`,
studies beyond one run in :mod:`leafshell.leaf.studies`. Names are loaded on first use, so
that reading a configuration does not import dolfinx.
"""

from leafshell.runtime.lazy import lazy_exports

_EXPORTS = {
    # options
    "LeafConfig": "leafshell.leaf.config", "load_config": "leafshell.leaf.config:load",
    "validate": "leafshell.leaf.config", "from_dict": "leafshell.leaf.config",
    "apply_overrides": "leafshell.leaf.config", "override_keys": "leafshell.leaf.config",
    "continuation_options": "leafshell.leaf.options",
    # the scene and its physics
    "build_leaf": "leafshell.leaf.scenario", "equivalent_strip": "leafshell.leaf.physics",
    "stiffness_ratio": "leafshell.leaf.physics", "edge_wavelength": "leafshell.leaf.resolution",
    # a state carried onto another mesh of the same leaf, and the discretisation error
    "CarriedState": "leafshell.leaf.remesh", "carry": "leafshell.leaf.remesh", "carry_onto": "leafshell.leaf.remesh",
    "relax_onto": "leafshell.leaf.remesh", "finished_leaf": "leafshell.leaf.remesh",
    "refined_config": "leafshell.leaf.error_estimate", "estimate_errors": "leafshell.leaf.error_estimate",
    # runs
    "run_leaf": "leafshell.leaf.run", "Sweep": "leafshell.leaf.sweep", "load_sweep": "leafshell.leaf.sweep:load",
    "run_sweep": "leafshell.leaf.sweep", "run_leaves": "leafshell.leaf.sweep",
    "finished_rows": "leafshell.leaf.sweep",
    # modules
    "config": "leafshell.leaf.config", "sweep": "leafshell.leaf.sweep", "geometry": "leafshell.leaf.geometry",
    "studies": "leafshell.leaf.studies",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
