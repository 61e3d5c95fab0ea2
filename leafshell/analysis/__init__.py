"""Shape analysis of dried leaves on sampled surfaces (pure numpy, independent of FEM).

The FEM side samples the deformed mid-surface on a structured parameter grid into a
:class:`SurfaceSample`; :func:`measure_all` gives the shape measures in the canonical
frame of :func:`rigid_align`, and :func:`classify` names the mode
(flat, C-curl, S-curl, folded, folded-wavy; rules in :func:`mode_table`);
:func:`self_intersection` tells whether the surface passes through itself.
"""

from .boundary import CURLS, FOLDS, Boundary, contradicts, phase_boundary
from .classify import MODES, Thresholds, classify, mode_table
from .measures import (CentrelineFit, SurfaceSample, Waviness, centreline_curvature,
                       curl_angle, curvature_sign_changes, edge_profile, edge_waviness, fold_angle,
                       measure_all, rigid_align, w_max_cross_section, w_max_overall)
from .self_intersection import SelfIntersection, self_intersection
from .strain import MembraneFields, membrane_fields

__all__ = [
    "SurfaceSample", "CentrelineFit", "Waviness", "Thresholds", "MODES", "rigid_align",
    "w_max_cross_section", "w_max_overall", "centreline_curvature", "curvature_sign_changes",
    "edge_profile", "fold_angle", "curl_angle", "edge_waviness", "measure_all", "classify", "mode_table",
    "Boundary", "phase_boundary", "CURLS", "FOLDS",
    "contradicts", "MembraneFields", "membrane_fields", "SelfIntersection", "self_intersection",
]
