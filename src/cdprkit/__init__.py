"""cdprkit: a toolkit for cable-driven parallel robots.

Describe a robot in a validated YAML file (or pick one of the built-in library), compute
its kinematics, cable tensions and workspace, simulate it in closed loop with the
controllers of the literature, and score runs with the error metrics the papers report.

>>> import cdprkit as ck
>>> robot = ck.load_robot("planar4")
>>> ck.ik(robot, [0.05, 0.0]).lengths.shape
(4,)
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from .errors import CdprError, ConfigError, InputError, KinematicsError, PoseError
from .kinematics import fk, ik, structure_matrix
from .model import Robot, RobotSpec, library_names, load_robot, load_spec

try:
    __version__ = version("cdprkit")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = ["CdprError", "ConfigError", "InputError", "KinematicsError", "PoseError", "Robot",
           "RobotSpec", "__version__", "fk", "ik", "library_names", "load_robot", "load_spec",
           "structure_matrix"]
