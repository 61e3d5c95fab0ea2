"""Pictures of a run: rendered shapes (pyvista), curves and edge profiles (matplotlib).

All functions here are serial: call them on one rank only.
"""

from .curves import plot_curves, plot_edge_profiles
from .render import can_render, render_surface
from .run_plots import plot_run

__all__ = ["render_surface", "can_render", "plot_curves", "plot_edge_profiles", "plot_run"]
