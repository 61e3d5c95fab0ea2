"""Pictures of a run: rendered shapes (pyvista), curves and edge profiles, phase diagrams and shape galleries (matplotlib).

All functions here are serial: call them on one rank only.
"""

from . import figure_panels
from .curves import plot_curves, plot_edge_profiles, save_figure
from .phase_diagram import STYLE as MODE_STYLE
from .phase_diagram import fold_over_curl, plot_phase_diagram
from .render import can_render, render_surface
from .run_plots import plot_run
from .shape_gallery import plot_shape_gallery

__all__ = ["render_surface", "can_render", "plot_curves", "plot_edge_profiles", "plot_run", "save_figure",
           "plot_phase_diagram", "plot_shape_gallery", "fold_over_curl", "MODE_STYLE", "figure_panels"]
