"""Form fields generated from a pydantic model's JSON schema, and their validation.

The GUI never hard-codes a controller's gains: :func:`form_fields` reads the config model's
JSON schema (``model_json_schema()``) and returns one :class:`FormField` per field (nested
models flattened to dotted names), with its default, unit and kind. :func:`parse_text`
turns what a user typed into a value, and :func:`validate_form` validates the values with the
model itself, returning the error message of each field (by dotted name) so the page can show
it next to the input. Nothing here knows about NiceGUI.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

#: what :func:`parse_text` returns for an empty input: the field is left out (its default)
MISSING = object()
#: how a label shows the unit of a dimensionless quantity (schema unit "1")
DIMENSIONLESS = "–"
#: the form kinds that hold numbers (each shows a unit, or is declared dimensionless)
NUMERIC = ("number", "integer", "numbers")



@dataclass(frozen=True)
class FormField:
    """One input of a generated form.

    Attributes
    ----------
    name : dotted field name (``noise.pose`` for a nested model).
    label : what the page shows (title and unit).
    kind : ``number``, ``integer``, ``numbers`` (one number or a list), ``bool``, ``choice``
        or ``text`` (a YAML value).
    default : the schema default (``None`` when optional without default, MISSING if
        required).
    unit : the unit: the schema's ``unit`` key (``Field(json_schema_extra={"unit": ..})``),
        else read from the field's ``description`` or the model's docstring; ``"1"`` for a
        quantity declared dimensionless (a ratio, a count, a seed); "" when none is known.
    help : the field's description.
    choices : allowed values of a ``choice``.
    optional : ``None`` is allowed (an empty input means the default).
    """

    name: str
    label: str
    kind: str
    default: Any
    unit: str = ""
    help: str = ""
    choices: tuple[Any, ...] = ()
    optional: bool = False


def _resolve(schema: dict[str, Any], node: dict[str, Any]) -> dict[str, Any]:
    """Follow a ``$ref`` (or a single-item ``allOf``) into ``schema['$defs']``."""
    while True:
        if "$ref" in node:
            node = {**schema["$defs"][node["$ref"].split("/")[-1]],
                    **{k: v for k, v in node.items() if k != "$ref"}}
        elif "allOf" in node and len(node["allOf"]) == 1:
            node = {**_resolve(schema, node["allOf"][0]),
                    **{k: v for k, v in node.items() if k != "allOf"}}
        else:
            return node


_UNIT_WORDS = {"N", "m", "s", "rad", "Hz", "kg", "W", "V", "A", "deg"}


def _is_unit(text: str) -> bool:
    """Whether ``text`` reads as a unit (``1/s^2``, ``N m/(rad s)``, ``m``, ``1``), or one
    unit per kind of coordinate (``m, rad``; ``N/m, N m/rad``)."""
    t = text.strip()
    if not t or len(t) > 40:
        return False
    parts = [p.strip() for p in t.split(",")]
    return all(_is_one_unit(p) for p in parts)


def _is_one_unit(t: str) -> bool:
    if not t or len(t) > 24:
        return False
    words = re.findall(r"[A-Za-z]+", t)
    if not words:
        return t == "1" or t.startswith("1/")
    return all(w in _UNIT_WORDS for w in words) and len(t.split()) <= 4


def _doc_unit(doc: str, name: str) -> str:
    """The unit a model's docstring gives for ``name``: ``name (unit)`` or ``name : unit,``."""
    pats = (rf"(?<![\w.]){re.escape(name)}`*\s*\(([^()]*(?:\([^()]*\)[^()]*)*)\)",
            rf"(?<![\w.`]){re.escape(name)}\s*:\s*([^,;\n]+)")
    for pat in pats:
        for m in re.finditer(pat, doc):
            c = m.group(1).strip().rstrip(".")
            if _is_unit(c):
                return c
    return ""


def _desc_unit(desc: str) -> str:
    """The unit of a field description: at its head (``"N m/rad"``, ``"s; .inf: never"``,
    ``"m or rad, per pose component"``) or in parentheses at its end (``"Constant wrench,
    one value per DOF (N, N m)."``)."""
    head = desc.split(";")[0].strip().rstrip(".")
    alt = re.match(r"^(\S+) or (\S+?)(,|$)", head)  # "m/s or rad/s, per twist component"
    if alt and _is_one_unit(alt.group(1)) and _is_one_unit(alt.group(2)):
        return f"{alt.group(1)}, {alt.group(2)}"
    head = re.split(r"[;,]", desc, maxsplit=1)[0].strip().rstrip(".")
    if _is_unit(head):
        return head
    end = re.search(r"\s\(([^()]*(?:\([^()]*\)[^()]*)*)\)\.?$", desc.strip())
    if end and _is_unit(end.group(1)):
        return end.group(1)
    tail = re.search(r"\s\(([^()]*(?:\([^()]*\)[^()]*)*)\)$", head)
    if tail and _is_unit(tail.group(1)):  # "In-plane rotation about the normal (rad)"
        return tail.group(1)
    head = re.sub(r"\s+\([^()]*\)\s*$", "", head).strip()
    return head if _is_unit(head) else ""


def _kind(node: dict[str, Any]) -> tuple[str, bool, tuple[Any, ...]]:
    """(kind, optional, choices) of a resolved schema node."""
    options = node.get("anyOf", [node])
    types = []
    optional = False
    choices: list[Any] = []
    for o in options:
        t = o.get("type")
        if t == "null":
            optional = True
        elif "enum" in o:
            choices += o["enum"]
            types.append("choice")
        elif "const" in o:
            choices.append(o["const"])
            types.append("const")
        elif t == "array" and o.get("items", {}).get("type") in ("number", "integer"):
            types.append("array")
        elif t == "array":  # of names: typed as a YAML list
            types.append("list")
        else:
            types.append(t)
    ts = set(types)
    if ts <= {"choice", "const"} and ts:
        return "choice", optional, tuple(choices)
    if ts == {"number"}:
        return "number", optional, ()
    if ts == {"integer"}:
        return "integer", optional, ()
    if ts == {"boolean"}:
        return "bool", optional, ()
    if ts <= {"number", "integer", "array"} and "array" in ts:
        return "numbers", optional, ()
    return "text", optional, ()


def form_fields(model: type[BaseModel], skip: tuple[str, ...] = ("type",),
                prefix: str = "", units: dict[str, str] | None = None) -> list[FormField]:
    """The form of ``model``: one field per schema property (nested models flattened).

    Parameters
    ----------
    model : pydantic model class
        E.g. a controller's ``config_cls``; its ``model_json_schema()`` drives the form.
    skip : tuple of str
        Property names left out (the ``type`` selector).
    prefix : str
        Prefix of the dotted names (for nested models).
    units : dict, optional
        Units by dotted name, overriding the schema (for a model one cannot annotate).

    Returns
    -------
    list of FormField
    """
    schema = model.model_json_schema()
    doc = model.__doc__ or ""
    return _fields(schema, schema, doc, skip, prefix, units or {})


def _fields(schema: dict[str, Any], node: dict[str, Any], doc: str, skip: tuple[str, ...],
            prefix: str, units: dict[str, str]) -> list[FormField]:
    out: list[FormField] = []
    required = set(node.get("required", ()))
    for name, raw in node.get("properties", {}).items():
        if name in skip:
            continue
        prop = _resolve(schema, raw)
        if prop.get("type") == "object" and "properties" in prop:
            out += _fields(schema, prop, prop.get("description", ""), (), f"{prefix}{name}.",
                           units)
            continue
        kind, optional, choices = _kind(prop)
        desc = prop.get("description", "")
        unit = (prop.get("unit") or raw.get("unit") or units.get(prefix + name)
                or _desc_unit(desc) or _doc_unit(doc, name) or "")
        title = name.replace("_", " ")
        default = prop.get("default", None if optional else MISSING)
        if name not in required and "default" not in prop and default is MISSING:
            default = None
        label = f"{title} ({DIMENSIONLESS if unit == '1' else unit})" if unit else title
        out.append(FormField(prefix + name, label, kind, default, unit, desc, choices,
                             optional or default is None))
    return out


def to_text(field: FormField, value: Any) -> str:
    """The text an input shows for ``value`` (``""`` for None / missing)."""
    if value is None or value is MISSING:
        return ""
    if isinstance(value, list | tuple):
        return ", ".join(_num(v) for v in value)
    if isinstance(value, float):
        return _num(value)
    return str(value)


def _num(v: Any) -> str:
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return f"{v:.12g}"
    return str(v)


def parse_text(field: FormField, text: str | None) -> Any:
    """The value typed into ``field``'s input.

    ``""`` gives :data:`MISSING` (the default is used); numbers accept ``1.5``, ``1e-5``,
    ``inf``; ``numbers`` accept one number or several separated by commas or spaces (a
    list), with or without brackets; text that does not parse is returned as it is, so that
    the model's own validation names the problem.
    """
    s = (text or "").strip()
    if s == "":
        return MISSING
    if field.kind in ("number", "integer", "numbers"):
        parts = [p for p in re.split(r"[,\s]+", s.strip("[]")) if p]
        try:
            vals: list[Any] = [int(p) if field.kind == "integer" else float(p) for p in parts]
        except ValueError:
            return s
        if field.kind == "numbers" and (len(vals) > 1 or s.startswith("[")):
            return vals
        return vals[0] if len(vals) == 1 else s
    if field.kind == "text":
        import yaml

        try:
            return yaml.safe_load(s)
        except yaml.YAMLError:
            return s
    return s


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    d = data
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    d[parts[-1]] = value


def form_data(fields: list[FormField], texts: dict[str, Any],
              fixed: dict[str, Any] | None = None) -> dict[str, Any]:
    """The mapping of a filled form: ``fixed`` (e.g. ``{"type": "smc"}``) plus every field
    whose input is not empty (bools and choices are taken as they are)."""
    data: dict[str, Any] = dict(fixed or {})
    for f in fields:
        raw = texts.get(f.name)
        v = raw if f.kind in ("bool", "choice") else parse_text(f, raw)
        if v is MISSING or (f.kind == "choice" and v is None):
            continue
        _set(data, f.name, v)
    return data


def validate_form(model: type[BaseModel], data: dict[str, Any]
                  ) -> tuple[BaseModel | None, dict[str, str]]:
    """Validate a form's mapping with ``model``.

    Returns
    -------
    (instance or None, errors)
        ``errors`` maps dotted field names (``"kp"``, ``"noise.pose"``; ``""`` for a
        model-level problem) to the message; empty when the data is valid.
    """
    try:
        return model.model_validate(data), {}
    except ValidationError as e:
        errors: dict[str, str] = {}
        for err in e.errors():
            loc = [p for p in err["loc"] if isinstance(p, str)]
            # a union reports one error per member ("kp.float", "kp.list[float]")
            keys = [".".join(loc[:i]) for i in range(len(loc), 0, -1)]
            name = next((k for k in keys if _known(data, k)), loc[0] if loc else "")
            if err["type"] == "spec_field":
                name = ".".join([*loc, *map(str, err.get("ctx", {}).get("field_loc", ()))])
            msg = err["msg"].removeprefix("Value error, ")
            if err["type"] == "extra_forbidden":
                msg = "unknown field"
            errors.setdefault(name, msg)
        return None, errors


def _known(data: dict[str, Any], dotted: str) -> bool:
    d: Any = data
    for p in dotted.split("."):
        if not isinstance(d, dict) or p not in d:
            return False
        d = d[p]
    return True
