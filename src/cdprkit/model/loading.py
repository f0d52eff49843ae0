"""Load robot files and the built-in library, with clear errors.

``load_robot("planar4")`` takes a library name; ``load_robot("my_robot.yaml")`` a path. A
pydantic validation error becomes a :class:`~cdprkit.errors.ConfigError` that names the
file, the field path (``cables[2].t_min``) and what was expected.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import ConfigError, UnknownNameError
from .robot import Robot, compile_robot
from .spec import RobotSpec

if TYPE_CHECKING:  # pragma: no cover
    from .linkage import LinkageRobot, LinkageSpec

_LIBRARY = "cdprkit.model.library"
T = TypeVar("T", bound=BaseModel)


def _family_of(path: Any) -> str:
    head = path.read_text()[:4000]
    for line in head.splitlines():
        if line.startswith("family:"):
            return line.split(":", 1)[1].split("#")[0].strip().strip("'\"") or "cable"
    return "cable"


def library_names(family: str | None = "cable") -> list[str]:
    """Names of the robots shipped with cdprkit, sorted.

    ``family="cable"`` (the default, what every cable-robot routine iterates over) lists the
    cable robots; ``family="p2us3"`` the linkage robots; ``None`` every robot.
    """
    files = [f for f in resources.files(_LIBRARY).iterdir() if f.name.endswith(".yaml")]
    return sorted(f.name[:-5] for f in files if family is None or _family_of(f) == family)


def library_path(name: str) -> Path:
    """Path of a library robot's YAML file (raises :class:`UnknownNameError`)."""
    names = library_names(None)
    if name not in names:
        raise UnknownNameError(f"unknown robot {name!r}; known robots: "
                               f"{', '.join(names)} (or give a path to a .yaml file)")
    return Path(str(resources.files(_LIBRARY).joinpath(f"{name}.yaml")))


def format_validation_error(err: ValidationError, source: str) -> str:
    """One readable message per problem: ``source: field.path: what was expected``."""
    lines = []
    for e in err.errors():
        loc = ""
        parts = tuple(e["loc"])
        if e["type"] == "spec_field":  # a model-level check that names the field below it
            parts += tuple(e.get("ctx", {}).get("field_loc", ()))
        for part in parts:
            loc += f"[{part}]" if isinstance(part, int) else (f".{part}" if loc else str(part))
        msg = e["msg"].removeprefix("Value error, ")
        got = e.get("input")
        if e["type"] == "extra_forbidden":
            msg = "unknown field (check the spelling; see the schema in the docs)"
        elif e["type"] == "missing":
            msg = "missing value (this field is required)"
        elif e["type"] != "spec_field" and not isinstance(got, dict | list) and got is not None:
            msg += f" (got {got!r})"
        lines.append(f"{source}: {loc or '<top level>'}: {msg}")
    return "\n".join(lines)


def not_utf8_message(path: str | Path, err: UnicodeDecodeError) -> str:
    """``path: not UTF-8 text (byte 0xe9 at offset 12, line 3); save it as UTF-8``."""
    line = err.object[:err.start].count(b"\n") + 1
    return (f"{path}: not UTF-8 text (byte 0x{err.object[err.start]:02x} at offset "
            f"{err.start}, line {line}); save the file with UTF-8 encoding")


def read_yaml(path: Path) -> Any:
    """Parse a YAML file; a missing file, text that is not UTF-8 or a syntax error becomes a
    :class:`ConfigError`."""
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError as e:
        raise ConfigError(f"{path}: file not found") from e
    except OSError as e:
        raise ConfigError(f"{path}: cannot read ({e.strerror})") from e
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ConfigError(not_utf8_message(path, e)) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML: {e}") from e


def validate_model(cls: type[T], data: Any, source: str) -> T:
    """Validate ``data`` as ``cls``; errors become a :class:`ConfigError` naming ``source``."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping of fields at the top level, "
                          f"got {type(data).__name__}")
    try:
        return cls.model_validate(data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, source)) from None


#: robot families selected by a file's ``family:`` key (no key: a cable robot)
FAMILIES = ("cable", "p2us3")


def _linkage_module() -> Any:
    """:mod:`cdprkit.model.linkage`, imported when a linkage robot is first met (building its
    pydantic schema costs as much as the cable robot's: a cable-robot run skips it)."""
    from . import linkage

    return linkage


def is_linkage(robot: Any) -> bool:
    """True for a compiled linkage-family robot (a
    :class:`~cdprkit.model.linkage.LinkageRobot`).

    Does not import the linkage module: before it is imported no linkage robot exists.
    """
    linkage = sys.modules.get(f"{__package__}.linkage")
    return linkage is not None and isinstance(robot, linkage.LinkageRobot)


def load_spec(name_or_path: str | Path) -> RobotSpec | LinkageSpec:
    """The validated spec of a library name or a YAML path.

    A file with ``family: p2us3`` is a :class:`~cdprkit.model.linkage.LinkageSpec`; a file
    without ``family`` (or ``family: cable``) a cable :class:`RobotSpec`.
    """
    s = str(name_or_path)
    if s.endswith((".yaml", ".yml")) or "/" in s or Path(s).is_file():
        path = Path(s)
    else:
        path = library_path(s)
    data = read_yaml(path)
    if isinstance(data, dict) and "family" in data:
        fam = data["family"]
        if fam == "cable":
            data = {k: v for k, v in data.items() if k != "family"}
        elif fam == "p2us3":
            return validate_model(_linkage_module().LinkageSpec, data, str(path))
        else:
            raise ConfigError(f"{path}: family: unknown robot family {fam!r}; known families: "
                              f"{', '.join(FAMILIES)}")
    return validate_model(RobotSpec, data, str(path))


def load_robot(name_or_path: str | Path | RobotSpec | Robot | LinkageSpec | LinkageRobot
               ) -> Robot | LinkageRobot:
    """A compiled robot from a library name, a YAML path, a spec or a robot.

    Cable robots compile to :class:`Robot`, ``family: p2us3`` files to
    :class:`~cdprkit.model.linkage.LinkageRobot`.
    """
    if isinstance(name_or_path, Robot):
        return name_or_path
    if isinstance(name_or_path, RobotSpec):
        return compile_robot(name_or_path)
    if not isinstance(name_or_path, str | Path):  # a linkage robot or spec (or a mistake)
        linkage = _linkage_module()
        if isinstance(name_or_path, linkage.LinkageRobot):
            return name_or_path
        if isinstance(name_or_path, linkage.LinkageSpec):
            return linkage.compile_linkage(name_or_path)
    spec = load_spec(name_or_path)
    if isinstance(spec, RobotSpec):
        return compile_robot(spec)
    return _linkage_module().compile_linkage(spec)
