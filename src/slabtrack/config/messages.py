"""Error messages of the config schema in the user's terms: the dotted field, what was expected and
what was got (with the unit read from the field's description), never pydantic's own wording nor a
truncated dump of the input; an unknown key names the closest known key (``did you mean``)."""

from __future__ import annotations

import math
import re
import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from slabtrack.errors import SlabtrackInputError
from slabtrack.units import KMH_PER_MS, cm, g_n, kNm, mm, plausible_in, tonne

#: Config fields that users give in the wrong unit most often: SI unit and neighbouring units (how
#: many of the SI unit one neighbour is).  Matched on the end of the dotted field name, so a sweep
#: parameter (``study.sweeps.<name>.design.t1``) is explained as well.
FIELD_UNITS: dict[str, tuple[str, dict[str, float]]] = {
    "simulation.speed": ("m/s", {"km/h": 1 / KMH_PER_MS}),
    "design.t1": ("m", {"cm": cm, "mm": mm}),
    "design.t2": ("m", {"cm": cm, "mm": mm}),
    "design.w1": ("m", {"cm": cm, "mm": mm}),
    "design.w2": ("m", {"cm": cm, "mm": mm}),
    "track.mesh.element_size": ("m", {"cm": cm, "mm": mm}),
    "static.load.axle_load": ("kg", {"t": tonne, "kN": 1e3 / g_n}),
    "rc.moment_per_m": ("N·m/m", {"kNm/m": kNm}),
}


def _limits(info: Any) -> tuple[float, float]:
    """(low, high) of a field's hard limits (±inf where it has none)."""
    lo, hi = float("-inf"), float("inf")
    for m in info.metadata:
        for name in ("ge", "gt"):
            if getattr(m, name, None) is not None:
                lo = float(getattr(m, name))
        for name in ("le", "lt"):
            if getattr(m, name, None) is not None:
                hi = float(getattr(m, name))
    return lo, hi


def neighbour_hint(info: Any, value: float, unit: str, neighbours: dict[str, float]) -> str:
    """``"; did you mean 69.4444 m/s (250 km/h)?"`` if ``value`` is plausible in a neighbouring unit of
    the field ``info`` (inside its typical range, or its limits without one), else ``""``.

    Parameters
    ----------
    info : pydantic.fields.FieldInfo
        The config field (its hard limits and ``typical`` range, SI).
    value : float
        The value given, read in the field's SI unit.
    unit : str
        The field's SI unit as printed (``"m/s"``).
    neighbours : dict of str to float
        Neighbouring units and how many SI units one of them is (``{"km/h": 1 / 3.6}``).

    Returns
    -------
    str
        The hint, starting with ``"; "``, or ``""``."""
    lo, hi = _limits(info)
    extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
    t_lo, t_hi = extra.get("typical", (lo, hi))
    hit = plausible_in(value, neighbours, lambda v: t_lo <= v <= t_hi and lo <= v <= hi and v != value)
    if hit is None:
        return ""
    other, si = hit
    return f"; did you mean {si:.6g} {unit} ({value:g} {other})?"


def _neighbours(field: str) -> tuple[str, dict[str, float]] | None:
    for path, known in FIELD_UNITS.items():
        if field == path or field.endswith("." + path):
            return known
    return None


def describe_input(value: Any) -> str:
    """A short rendering of a value the user gave: a scalar as written, a table or list by its size
    (never a truncated dump)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, dict):
        return f"a table of {len(value)} key(s)"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} value(s)"
    text = repr(value)
    return text if len(text) <= 60 else f"a text of {len(text)} characters"


def _unwrap_optional(annotation: Any) -> Any:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def _field_at(cls: type[BaseModel], loc: tuple[Any, ...]) -> tuple[type[BaseModel] | None, Any]:
    """(the model holding the last key of ``loc``, that key's FieldInfo or ``None``), following nested
    models, lists of models and dicts of models."""
    model: Any = cls
    field = None
    for part in loc:
        if field is not None:
            ann = _unwrap_optional(field.annotation)
            origin = typing.get_origin(ann)
            if origin in (list, tuple, dict) and isinstance(part, (int, str)):
                args = typing.get_args(ann)
                inner = _unwrap_optional(args[-1]) if args else None
                if isinstance(inner, type) and issubclass(inner, BaseModel):
                    model, field = inner, None
                    continue
                return None, None
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                model = ann
            else:
                return None, None
        if not (isinstance(model, type) and issubclass(model, BaseModel)) or not isinstance(part, str):
            return None, None
        field = model.model_fields.get(part)
        if field is None:
            return model, None
    return (model if field is not None else None), field


def field_unit(field: Any) -> str:
    """The unit of a field, read from its description (``"panel thickness, m"`` → ``m``); ``""`` if it
    names none."""
    desc = re.sub(r"\([^)]*\)", "", (getattr(field, "description", None) or "").split("[")[0]).strip()
    desc = desc.split(";")[0].strip()
    tail = desc.rsplit(", ", 1)[-1].strip() if desc else ""
    return tail if _UNIT.match(tail) else ""


#: What a unit looks like in a description: short symbols joined by ·, / or ^ (m, N·s/m³, m/s², days).
_UNIT = re.compile(r"^(?:[A-Za-z]{1,3}|days|1)(?:[·/^](?:[A-Za-z]{1,3}|[0-9.]+))*[²³]?$")


def _limit_message(kind: str, ctx: dict[str, Any], got: Any, unit: str) -> str | None:
    u = f" {unit}" if unit else ""
    symbols = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", "≥"), "less_than": ("lt", "<"),
               "less_than_equal": ("le", "≤")}
    if kind not in symbols:
        return None
    key, sym = symbols[kind]
    limit = ctx.get(key)
    lim = f"{limit:g}" if isinstance(limit, (int, float)) else str(limit)
    value = f"{got:g}" if isinstance(got, (int, float)) and not isinstance(got, bool) else describe_input(got)
    return f"must be {sym} {lim}{u}, got {value}{u}"


#: Messages of pydantic's type errors, in the user's terms (what was expected); the value got is appended.
_TYPE_MESSAGES = {
    "float_type": "must be a number", "float_parsing": "must be a number", "int_type": "must be an integer",
    "int_parsing": "must be an integer", "int_from_float": "must be a whole number", "string_type": "must be a string "
    "in quotes", "bool_type": "must be true or false", "bool_parsing": "must be true or false",
    "list_type": "must be a list [ … ]", "dict_type": "must be a table", "model_type": "must be a table",
    "model_attributes_type": "must be a table", "tuple_type": "must be a list [ … ]",
}


def _suggestion(model: type[BaseModel] | None, key: str) -> str:
    """``; did you mean 'x'?`` for a key close to one of ``model``'s keys (difflib), else ``""``."""
    if model is None:
        return ""
    import difflib

    close = difflib.get_close_matches(key, list(model.model_fields), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def validation_error_to_input_error(err: ValidationError, prefix: str = "", model: type[BaseModel] | None = None
                                    ) -> SlabtrackInputError:
    """Turn the first pydantic error into a :class:`SlabtrackInputError` naming the dotted field, saying
    what was expected and what was got (with the unit), never pydantic's own wording; an unknown key
    close to a known one gets ``did you mean``.  ``model``: the class validated (for units and
    suggestions)."""
    first = err.errors()[0]
    raw_loc = tuple(p for p in first.get("loc", ()) if p != "__root__")
    loc = ".".join(str(p) for p in raw_loc)
    field = ".".join(p for p in (prefix, loc) if p) or "config"
    kind = first.get("type", "")
    ctx = first.get("ctx") or {}
    got = first.get("input")
    parent, info = _field_at(model, raw_loc) if model is not None else (None, None)
    if kind == "extra_forbidden":
        key = str(raw_loc[-1]) if raw_loc else ""
        msg = "unknown key" + _suggestion(parent, key)
    elif kind == "finite_number":
        msg = f"must be a finite number, got {describe_input(got)}"
    elif kind == "missing":
        msg = "required key is missing"
    elif kind == "literal_error":
        msg = f"must be one of {ctx.get('expected', '?')}, got {describe_input(got)}"
    elif (limit := _limit_message(kind, ctx, got, field_unit(info) if info is not None else "")) is not None:
        msg = limit
        known = _neighbours(field)
        if known is not None and info is not None and isinstance(got, (int, float)) and not isinstance(got, bool):
            msg += neighbour_hint(info, float(got), *known)
    elif kind in _TYPE_MESSAGES:
        msg = f"{_TYPE_MESSAGES[kind]}, got {describe_input(got)}"
    elif kind in ("too_short", "too_long"):
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        word = "at least" if kind == "too_short" else "at most"
        msg = f"must have {word} {bound} entries, got {ctx.get('actual_length', '?')}"
    else:
        msg = first.get("msg", "invalid value")
        error = ctx.get("error")
        if isinstance(error, ValueError) and str(error):
            msg = str(error)
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if "input" in first and not isinstance(got, (dict, list, tuple)):  # a table is named, not dumped
            msg = f"{msg} (got {describe_input(got)})"
    return SlabtrackInputError(field, msg)


__all__ = ["FIELD_UNITS", "describe_input", "field_unit", "neighbour_hint", "validation_error_to_input_error"]
