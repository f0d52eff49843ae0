"""Robot descriptions: the editable spec, the compiled model and the built-in library.

The names load on first use (PEP 562): loading a cable robot does not import the schema of
the linkage family.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
