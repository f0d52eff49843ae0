"""Robot descriptions: the editable spec, the compiled model and the built-in library."""

from .loading import library_names, load_robot, load_spec
from .robot import Robot, compile_robot
from .spec import Motion, RobotSpec

__all__ = ["Motion", "Robot", "RobotSpec", "compile_robot", "library_names", "load_robot",
           "load_spec"]
