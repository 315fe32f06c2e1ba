"""Strict pydantic base model and TOML loading with one-line, field-naming errors."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError, model_serializer

from slabtrack.errors import SlabtrackInputError

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every config section: unknown keys are rejected, values are validated on creation.

    All quantities are SI (N, m, s, Pa, kg) unless a field name carries another unit.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class KeyNeutralModel(StrictModel):
    """A section whose later-added options leave its dump unchanged while they hold the value that
    reproduces the earlier behaviour, so that run and modal-cache keys (hashes of the dumped config)
    of existing results stay valid.  ``NEUTRAL`` maps such a field to that value."""

    NEUTRAL: ClassVar[dict[str, Any]] = {}

    @model_serializer(mode="wrap")
    def _drop_neutral(self, handler):
        data = handler(self)
        for key, value in self.NEUTRAL.items():
            if key in data and data[key] == value:
                del data[key]
        return data


def validation_error_to_input_error(err: ValidationError, prefix: str = "") -> SlabtrackInputError:
    """Turn the first pydantic error into a :class:`SlabtrackInputError` naming the dotted field."""
    first = err.errors()[0]
    loc = ".".join(str(p) for p in first.get("loc", ()) if p != "__root__")
    field = ".".join(p for p in (prefix, loc) if p) or "config"
    kind = first.get("type", "")
    if kind == "extra_forbidden":
        msg = "unknown key"
    else:
        msg = first.get("msg", "invalid value")
        if "input" in first and kind not in ("missing",):
            msg = f"{msg} (got {first['input']!r})"
    return SlabtrackInputError(field, msg)


def validate_model(cls: type[M], data: dict[str, Any], prefix: str = "") -> M:
    """``cls.model_validate(data)`` with errors converted to :class:`SlabtrackInputError`."""
    try:
        return cls.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_input_error(err, prefix) from None


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing or malformed file raises :class:`SlabtrackInputError` (field ``config``)."""
    p = Path(path)
    if not p.is_file():
        raise SlabtrackInputError("config", f"file not found: {p}")
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise SlabtrackInputError("config", f"malformed TOML in {p}: {err}") from None
