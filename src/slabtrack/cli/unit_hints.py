"""Units in the error and warning lines of the command line (docs/user_guide.md, Units).

A range error names the unit of the field and, where the value would be plausible in a neighbouring
unit (km/h for m/s, cm or mm for m, t for kg, kNm/m for N·m/m), asks "did you mean …?".  Config fields
are validated by the schema (``slabtrack.config``), whose messages already name the unit and the
neighbouring one (:func:`slabtrack.config.messages.neighbour_hint`); this module completes the errors the
schema does not word itself and the options that are no config field.
"""

from __future__ import annotations

import re
from typing import Any

from pydantic import BaseModel

from slabtrack.config.messages import FIELD_UNITS, neighbour_hint
from slabtrack.errors import SlabtrackInputError

#: Unit names as the schema's field descriptions write them ("target shell element size, m").
DESCRIPTION_UNITS = frozenset({
    "m", "s", "Hz", "Pa", "N", "kg", "t", "m/s", "km/h", "N/m", "N/m²", "N/m³", "N·m/m", "N·m²", "kg·m²",
    "kg/m³", "K", "K/m", "rad", "rad/m", "m²", "m³", "N·s/m", "days",
})

_BOUND = re.compile(r"^Input should be (greater|less) than( or equal to)? (\S+) \(got (.+)\)$")
#: A range error as the schema words it (slabtrack.config.messages): unit already named, hint missing.
_SCHEMA_BOUND = re.compile(r"^must be [≥>≤<] \S+(?: [^,]+)?, got (\S+)(?: [^;]+)?$")


def _field(path: str) -> Any:
    """The pydantic FieldInfo of a dotted config path (None if it is not one)."""
    from slabtrack.config import SlabtrackConfig

    cls: Any = SlabtrackConfig
    info = None
    for part in path.split("."):
        info = cls.model_fields.get(part) if cls is not None else None
        if info is None:
            return None
        ann = info.annotation
        cls = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return info


def description_unit(info: Any) -> str | None:
    """The unit a field's description names (a comma- or semicolon-separated part that is a unit)."""
    for part in re.split(r"[,;]", info.description or ""):
        token = re.split(r" \[| \(", part.strip(), maxsplit=1)[0].strip()
        if token in DESCRIPTION_UNITS:
            return token
    return None


def _schema_path(field: str) -> str | None:
    """The config path of an error field (a sweep parameter ``study.sweeps.<name>.<path>`` included)."""
    parts = field.split(".")
    for i in range(len(parts)):
        candidate = ".".join(parts[i:])
        if _field(candidate) is not None:
            return candidate
    return None


def field_unit(field: str) -> tuple[str, str, dict[str, float]] | None:
    """(config path, SI unit, neighbours) of a field of :data:`FIELD_UNITS` (by its end), else None."""
    for path, (unit, neighbours) in FIELD_UNITS.items():
        if field == path or field.endswith("." + path):
            return path, unit, neighbours
    return None


def config_value_hint(path: str, value: float, unit: str, neighbours: dict[str, float]) -> str:
    """``"; did you mean 69.4444 m/s (250 km/h)?"`` for the config field ``path``
    (:func:`slabtrack.config.messages.neighbour_hint`), ``""`` for an unknown path.

    Parameters
    ----------
    path : str
        Dotted config path (``"simulation.speed"``).
    value : float
        The value given, in the field's SI unit.
    unit : str
        The field's SI unit as printed.
    neighbours : dict of str to float
        Neighbouring units and how many SI units one of them is.

    Returns
    -------
    str
        The hint or ``""``."""
    info = _field(path)
    return "" if info is None else neighbour_hint(info, value, unit, neighbours)


def explain(err: SlabtrackInputError) -> SlabtrackInputError:
    """A config range error with the field's unit and, where it helps, "did you mean …?"; any other
    error unchanged."""
    schema = _SCHEMA_BOUND.match(err.message)
    if schema is not None:  # worded by the schema, which adds the neighbouring unit where it knows one
        known = field_unit(err.field)
        if "did you mean" in err.message:
            return err
        try:
            value = float(schema.group(1))
        except ValueError:
            return err
        if known is None:
            return err
        path, unit, neighbours = known
        return SlabtrackInputError(err.field, err.message + config_value_hint(path, value, unit, neighbours))
    match = _BOUND.match(err.message)
    if match is None:
        return err
    known = field_unit(err.field)
    if known is None:  # any other field: its unit from the schema's description, no neighbours
        path = _schema_path(err.field)
        unit = description_unit(_field(path)) if path is not None else None
        if unit is None:
            return err
        known = (path, unit, {})
    path, unit, neighbours = known
    side, inclusive, bound, got = match.groups()
    op = ("≥" if inclusive else ">") if side == "greater" else ("≤" if inclusive else "<")
    try:
        value = float(got)
    except ValueError:
        return err
    message = f"must be {op} {bound} {unit}, got {value:g}" + config_value_hint(path, value, unit, neighbours)
    return SlabtrackInputError(err.field, message)
