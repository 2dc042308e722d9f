"""symgen: symbolic code generation for the extended-Jacobian adaptive operational-space controller."""

from .description import Robot, load_robot
from .errors import RobotFileError
from .model import Model, derive

__version__ = "0.1.0"
__all__ = ["Model", "Robot", "RobotFileError", "derive", "load_robot", "__version__"]
