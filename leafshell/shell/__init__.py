"""The incompatible thin shell on a 2D parameter domain: the problem, its models, conditions, loads, probes.

:class:`ShellProblem` holds the state and the compiled energy of one shell; ``model`` is one
of :data:`MODEL_NAMES`; conditions and loads are the classes below; :func:`evaluate` samples
a field at points and :func:`transfer_state` carries a state onto another mesh.
"""

from leafshell.shell.conditions import Clamped, FixedComponents, FreeFloating, SimplySupported, Symmetry
from leafshell.shell.loads import EdgeForce, EdgeMoment, PointForce, Pressure, SurfaceForce
from leafshell.shell.material import Material
from leafshell.shell.models import MODEL_NAMES, get_model
from leafshell.shell.models.interior_penalty import default_penalty
from leafshell.shell.probe import evaluate, interpolate_vector
from leafshell.shell.problem import ShellProblem
from leafshell.shell.reference import ReferenceSurface
from leafshell.shell.transfer import transfer_state

__all__ = [
    "ShellProblem", "Material", "ReferenceSurface", "MODEL_NAMES", "get_model", "default_penalty",
    "Clamped", "FixedComponents", "FreeFloating", "SimplySupported", "Symmetry",
    "EdgeForce", "EdgeMoment", "PointForce", "Pressure", "SurfaceForce",
    "evaluate", "interpolate_vector", "transfer_state",
]
