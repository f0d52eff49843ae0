"""Generate ``docs/reference.md``: every scenario, controller and trajectory field.

The page is built from the pydantic schemas themselves (field name, type, default, unit and
meaning from each field's ``description``, the section text from each model's docstring), so
it cannot drift from the code: ``tests/test_issue12_docs.py`` fails when the committed page
differs from what this module generates.

Usage::

    python -m cdprkit.cli._reference            # rewrite docs/reference.md
    python -m cdprkit.cli._reference --check    # exit 1 if the page is stale
    python -m cdprkit.cli._reference --stdout   # print the page
"""

from __future__ import annotations

import inspect
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any, get_args, get_origin

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

#: the page, relative to the repository root
PAGE = Path("docs") / "reference.md"

#: words a unit is made of (SI and the few others the schemas use)
_UNIT_WORDS = {"m", "s", "N", "rad", "kg", "Hz", "A", "V", "deg", "rpm", "W", "J", "mm",
               "cm", "ms", "Pa"}
_UNIT_PART = re.compile(r"[A-Za-z]+|\d+")


def _is_unit(text: str) -> bool:
    """``N m/(rad s)``, ``m/s^2``, ``kg m^2`` are units; ``integration steps`` is not."""
    text = text.strip()
    if text == "1":  # dimensionless
        return True
    if not text or len(text) > 24 or not re.fullmatch(r"[A-Za-z0-9 ,/^().*-]+", text):
        return False
    words = [w for w in _UNIT_PART.findall(text) if not w.isdigit()]
    return bool(words) and all(w in _UNIT_WORDS for w in words)


def split_unit(description: str | None) -> tuple[str, str]:
    """(unit, meaning) of a field description.

    The unit is a leading unit (``"N m/rad"``, ``"m, Gaussian per anchor coordinate"``,
    ``"s; .inf: never stops"``) or a trailing parenthesised one (``"Winch drum radius
    (m)."``); otherwise it is empty and the description is the meaning.
    """
    d = (description or "").strip()
    if _is_unit(d):
        return d, ""
    for sep in (r"[,;]", r" \("):
        head = re.split(sep, d, maxsplit=1)[0]
        if head != d and _is_unit(head):
            rest = d[len(head):].lstrip(",; ").strip()
            return head.strip(), rest
    m = re.search(r"(?:^|\s)\(([^()]*(?:\([^()]*\))?[^()]*)\)\.?\s*$", d)
    if m and _is_unit(m.group(1)):
        return m.group(1).strip(), d[:m.start()].strip().rstrip(",;")
    head, _, tail = d.rpartition(",")
    if head and _is_unit(tail):
        return tail.strip(), head.strip()
    return "", d


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is None:
        return getattr(tp, "__name__", str(tp)).replace("NoneType", "null")
    args = get_args(tp)
    if str(origin) in ("typing.Literal",) or getattr(origin, "__name__", "") == "Literal":
        return " | ".join(repr(a) for a in args)
    if origin is list:
        return f"list[{', '.join(_type_name(a) for a in args)}]"
    if origin is dict:
        return "mapping"
    if str(origin) in ("typing.Union", "<class 'types.UnionType'>") or \
            getattr(origin, "__name__", "") in ("Union", "UnionType"):
        return " or ".join(_type_name(a) for a in args)
    if getattr(origin, "__name__", "") == "Annotated":
        return _type_name(args[0])
    return str(tp)


def _default(info: Any) -> str:
    if info.default_factory is not None:
        try:
            value = info.default_factory()
        except TypeError:
            return "(computed)"
        if isinstance(value, BaseModel):
            return "(section defaults)"
        return f"`{value!r}`"
    if info.default is PydanticUndefined:
        return "**required**"
    return f"`{info.default!r}`"


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _doc(cls: type) -> str:
    return inspect.cleandoc(cls.__doc__ or "").strip()


def doc_field(cls: type, name: str) -> tuple[str, str]:
    """(unit, meaning) of field ``name`` from the model's docstring, for fields without a
    ``description``: a line such as ``kp : 1/s^2, one value or one per DOF.`` or
    ``kp (1/s^2), ki (1/s^3), kd (1/s): one value or one per DOF.``"""
    unit, meaning = "", ""
    lines = _doc(cls).splitlines()
    for i, line in enumerate(lines):
        m = re.match(r"\s*((?:\w+(?:\s*\([^()]*(?:\([^()]*\))?[^()]*\))?\s*,\s*)*"
                     r"\w+(?:\s*\([^()]*(?:\([^()]*\))?[^()]*\))?)\s*:\s+(.*)$", line)
        if not m:
            continue
        names = re.findall(r"(\w+)(?:\s*\(([^()]*(?:\([^()]*\))?[^()]*)\))?", m.group(1))
        for n, u in names:
            if n == name:
                body = m.group(2)
                for more in lines[i + 1:]:  # continuation lines are indented
                    if not more.startswith((" ", "\t")) or not more.strip():
                        break
                    body += " " + more.strip()
                unit = u if _is_unit(u) else ""
                lead, text = split_unit(body)
                return unit or lead, text if (unit or lead) else body
    return unit, meaning


def model_table(cls: type[BaseModel], skip: tuple[str, ...] = ()) -> list[str]:
    """Markdown rows ``| field | type | default | unit | meaning |`` of a model."""
    rows = ["| field | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for name, info in cls.model_fields.items():
        if name in skip:
            continue
        unit, meaning = split_unit(info.description)
        if not info.description:
            unit, meaning = doc_field(cls, name)
        rows.append(f"| `{info.alias or name}` | {_cell(_type_name(info.annotation))} | "
                    f"{_cell(_default(info))} | {_cell(unit) or '-'} | {_cell(meaning)} |")
    return rows


def _section(title: str, cls: type[BaseModel], level: str = "###",
             skip: tuple[str, ...] = ()) -> Iterator[str]:
    yield f"{level} {title}"
    yield ""
    doc = _doc(cls)
    if doc:
        yield doc
        yield ""
    yield from model_table(cls, skip)
    yield ""


def _nested(cls: type[BaseModel]) -> list[tuple[str, type[BaseModel]]]:
    """The sub-sections (field name, model) of a model, in field order."""
    out = []
    for name, info in cls.model_fields.items():
        for tp in (info.annotation, *get_args(info.annotation)):
            if isinstance(tp, type) and issubclass(tp, BaseModel):
                out.append((name, tp))
                break
    return out


def generate() -> str:
    """The Markdown text of ``docs/reference.md``."""
    from ..control.base import controller_class, known_controllers
    from ..sim.scenario import Scenario
    from ..trajectory.spec import SHAPES, Orientation, TrajectorySpec

    lines = ["# Reference: scenario, controller and trajectory fields", "",
             "<!-- generated by `python -m cdprkit.cli._reference` from the pydantic schemas; "
             "do not edit by hand (a test fails when this page is stale) -->", "",
             "Every field of a scenario file (`cdpr simulate SCENARIO.yaml`), with its type, "
             "default, unit and meaning as the schemas define them. Units are SI (m, s, N, "
             "rad, kg) unless a field says otherwise; a `-` in the unit column means the "
             "field is a count, a name or a switch, or that the section text gives the unit. "
             "A list field that takes one value per axis or cable also takes one number "
             "(broadcast).", "",
             "## Scenario", ""]
    lines += [_doc(Scenario), ""]
    lines += model_table(Scenario)
    lines.append("")
    for name, cls in _nested(Scenario):
        lines += list(_section(f"`{name}:`", cls))
        for sub, subcls in _nested(cls):
            lines += list(_section(f"`{name}.{sub}:`", subcls, level="####"))
    # the built-in controllers only (a user's registered controller is not cdprkit's)
    builtin = [c for c in known_controllers()
               if controller_class(c).__module__.startswith("cdprkit.")]
    lines += ["## Controllers", "",
              "The `controller:` section: `type` selects one of the controllers below "
              f"({', '.join(f'`{c}`' for c in builtin)}, or `python` for a controller "
              "written in Python, see `cdprkit.control.python_object`); the other fields are "
              "that controller's. Gains must be >= 0 (the one validator "
              "`cdprkit.control.base.expand_gain`); limits named `*_min` / `*_max` may be "
              "negative.", ""]
    for name in builtin:
        cls = controller_class(name).config_cls
        lines += list(_section(f"`type: {name}`", cls, skip=("type",)))
    lines += ["## Trajectories", "",
              "The `trajectory:` section: `type` selects one of "
              f"{', '.join(f'`{s}`' for s in SHAPES)}. Positions in m in the robot's "
              "position coordinates, angles in rad, times in s.", ""]
    for model in get_args(get_args(TrajectorySpec)[0]):
        names = get_args(model.model_fields["type"].annotation)
        title = " / ".join(f"`type: {n}`" for n in names)
        lines += list(_section(title, model, skip=("type",)))
    lines += list(_section("`orientation:` (inside a geometric trajectory)", Orientation))
    return "\n".join(lines).rstrip() + "\n"


def _root() -> Path:
    return Path(__file__).resolve().parents[3]


def main(argv: list[str] | None = None) -> int:
    """Write (default), ``--check`` or ``--stdout`` the page; returns the exit code."""
    args = sys.argv[1:] if argv is None else argv
    text = generate()
    if "--stdout" in args:
        sys.stdout.write(text)
        return 0
    page = _root() / PAGE
    if "--check" in args:
        current = page.read_text(encoding="utf-8") if page.is_file() else ""
        if current != text:
            sys.stderr.write(f"{PAGE} is stale: run `python -m cdprkit.cli._reference`\n")
            return 1
        return 0
    from ..io.files import write_atomic

    write_atomic(page, text)
    sys.stdout.write(f"wrote {page}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
