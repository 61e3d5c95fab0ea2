"""The drying leaf: a shrinking lamina on a non-shrinking midvein (the paper's model).

``LeafConfig`` holds a run's options (docs/options.md), ``load`` reads them from TOML and
``--set`` values, ``run_leaf(config, out_dir)`` runs the leaf and returns its summary. The
names are loaded on first use, so that reading a configuration does not import dolfinx.
"""

__all__ = ["LeafConfig", "load", "run_leaf", "validate"]


def __getattr__(name):
    if name in ("LeafConfig", "load", "validate"):
        from leafshell.leaf import config

        return getattr(config, name)
    if name == "run_leaf":
        from leafshell.leaf.run import run_leaf

        return run_leaf
    raise AttributeError(f"module 'leafshell.leaf' has no attribute {name!r}")
