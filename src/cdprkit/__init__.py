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

from typing import TYPE_CHECKING, Any

from ._lazy import attach

#: the top-level names and their modules, imported on first use (PEP 562): ``import cdprkit``
#: stays cheap, so that the ``cdpr`` entry point (:mod:`cdprkit._console`) can catch a Ctrl-C
#: while numba and the kernels load
_LAZY = {"CdprError": "errors", "ConfigError": "errors", "InputError": "errors",
         "KinematicsError": "errors", "PoseError": "errors", "fk": "kinematics",
         "ik": "kinematics", "structure_matrix": "kinematics", "Robot": "model",
         "RobotSpec": "model", "library_names": "model", "load_robot": "model",
         "load_spec": "model"}

__all__ = ["CdprError", "ConfigError", "InputError", "KinematicsError", "PoseError", "Robot",
           "RobotSpec", "__version__", "fk", "ik", "library_names", "load_robot", "load_spec",
           "structure_matrix"]

if TYPE_CHECKING:  # pragma: no cover
    from .errors import CdprError, ConfigError, InputError, KinematicsError, PoseError
    from .kinematics import fk, ik, structure_matrix
    from .model import Robot, RobotSpec, library_names, load_robot, load_spec


def _version() -> str:
    """The installed distribution's version (``importlib.metadata`` costs more to import than
    the rest of ``import cdprkit``, so it loads on first use of ``__version__`` only)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cdprkit")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0+unknown"


_getattr, _ = attach(__name__, _LAZY, globals())


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
        globals()[name] = value
        return value
    return _getattr(name)


def __dir__() -> list[str]:
    return list(__all__)
