"""Robot descriptions: the editable spec, the compiled model and the built-in library.

The names load on first use (PEP 562): loading a cable robot does not import the schema of
the linkage family.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

#: each public name and the submodule that defines it
_LAZY = {"LinkageRobot": "linkage", "LinkageSpec": "linkage", "is_linkage": "loading",
         "library_names": "loading", "load_robot": "loading", "load_spec": "loading",
         "Robot": "robot", "compile_robot": "robot", "Motion": "spec", "RobotSpec": "spec"}

__all__ = ["LinkageRobot", "LinkageSpec", "Motion", "Robot", "RobotSpec", "compile_robot",
           "is_linkage", "library_names", "load_robot", "load_spec"]

if TYPE_CHECKING:  # pragma: no cover
    from .linkage import LinkageRobot, LinkageSpec
    from .loading import is_linkage, library_names, load_robot, load_spec
    from .robot import Robot, compile_robot
    from .spec import Motion, RobotSpec


__getattr__, __dir__ = attach(__name__, _LAZY, globals())
