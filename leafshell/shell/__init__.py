"""The incompatible thin shell on a 2D parameter domain (models, fields, loads, conditions)."""

from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.loads import EdgeForce, EdgeMoment, PointForce, Pressure, SurfaceForce
from leafshell.shell.material import Material
from leafshell.shell.problem import ShellProblem
from leafshell.shell.reference import ReferenceSurface

__all__ = [
    "Clamped",
    "EdgeForce",
    "EdgeMoment",
    "FixedComponents",
    "FreeFloating",
    "Material",
    "PointForce",
    "Pressure",
    "ReferenceSurface",
    "ShellProblem",
    "SimplySupported",
    "SurfaceForce",
    "Symmetry",
]
