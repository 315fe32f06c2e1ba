"""Strict pydantic base model, the validation boundary of every input, and safe TOML reading.

Conventions every config field follows (they live with the field definition, in one place):

* hard limits with ``Field(ge=/gt=/le=/lt=)`` → an error naming the dotted field;
* floats must be finite (NaN and ±inf are rejected everywhere; a field that means "no limit" uses
  ``None``); a bool is not accepted where a number is expected (``seed = true`` is an error);
* an unusual-but-possible range as ``json_schema_extra={"typical": [lo, hi]}`` → one warning line on
  stderr (``warning: <field>: …``), once per field and value, silenced by ``slabtrack --quiet``;
* a field added later whose default reproduces the earlier behaviour declares that value as
  ``json_schema_extra={"key_neutral": value}``: while it holds that value (and it is the default) the
  field is left out of ``model_dump``, so run keys and modal-cache keys, which hash dumps, stay valid.

TOML files are limited to :data:`MAX_CONFIG_BYTES`, read as UTF-8 with or without a byte-order mark,
and nested at most :data:`MAX_CONFIG_DEPTH` levels; every failure is one :class:`SlabtrackInputError`.
"""

from __future__ import annotations

import sys
import tomllib
import types
import typing
import unicodedata
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError, model_serializer

from slabtrack.config.messages import describe_input, validation_error_to_input_error
from slabtrack.errors import SlabtrackInputError

M = TypeVar("M", bound=BaseModel)

#: Largest config file read (bytes); a real config is a few kB.
MAX_CONFIG_BYTES = 10 * 2**20
#: Deepest nesting of tables/arrays in a config file (a real config needs 5).
MAX_CONFIG_DEPTH = 32

_UNSET = object()


def _extra(field: Any) -> dict[str, Any]:
    extra = field.json_schema_extra
    return extra if isinstance(extra, dict) else {}


class StrictModel(BaseModel):
    """Base of every config section: unknown keys are rejected, values are validated on creation,
    non-finite floats are rejected (see the module docstring for the range conventions).

    All quantities are SI (N, m, s, Pa, kg) unless a field name carries another unit.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False)

    #: Options added to a section later, mapped to the value that reproduces the earlier behaviour: while
    #: a field holds that value, and that value is its default, it is left out of the dump, so the run and
    #: modal-cache keys (hashes of the dumped config) of existing results stay valid and a reload restores
    #: it.  A field can declare it inline instead, ``json_schema_extra={"key_neutral": value}``.  A default
    #: moved away from the neutral value is dumped (and so changes the keys), as a changed result must.
    NEUTRAL: ClassVar[dict[str, Any]] = {}
    #: field name → key-neutral value, per class (both declarations merged).
    _key_neutral: ClassVar[dict[str, Any]] = {}

    @classmethod
    def __pydantic_init_subclass__(cls, **kwargs: Any) -> None:
        super().__pydantic_init_subclass__(**kwargs)
        neutral = {}
        for name, field in cls.model_fields.items():
            extra = _extra(field)
            if "key_neutral" in extra and field.default == extra["key_neutral"]:
                neutral[name] = extra["key_neutral"]
        neutral.update({k: v for k, v in cls.NEUTRAL.items()
                        if k in cls.model_fields and cls.model_fields[k].get_default(call_default_factory=True) == v})
        cls._key_neutral = neutral

    def cross_check(self) -> None:
        """Rules between the fields of this section (e.g. an ordered pair of bounds), checked once the
        whole config is validated; raise :class:`SlabtrackInputError` naming the field relative to this
        section (``wavelength_min``), the caller prefixes the section's path.  Default: none."""

    @model_serializer(mode="wrap")
    def _drop_key_neutral(self, handler: Any) -> Any:
        data = handler(self)
        if self._key_neutral and isinstance(data, dict):
            for name, value in self._key_neutral.items():
                if name in data and getattr(self, name) == value:
                    del data[name]
        return data


# ------------------------------------------------------------------------------------ warnings
_warned: set[str] = set()
_quiet = False
_pending: list[str] | None = None  # buffered warnings (the CLI prints them once the input is accepted)


def set_quiet(quiet: bool) -> None:
    """Silence (or re-enable) the one-line warnings of unusual values (``slabtrack --quiet``)."""
    global _quiet
    _quiet = bool(quiet)


def warn_input(field: str, message: str) -> None:
    """One line ``warning: <field>: <message>`` on stderr, once per process and text."""
    text = f"{field}: {' '.join(message.split())}"
    if _quiet or text in _warned:
        return
    _warned.add(text)
    if _pending is not None:
        _pending.append(text)
    else:
        sys.stderr.write(f"warning: {text}\n")


def buffer_warnings(on: bool) -> None:
    """Hold warnings back until :func:`flush_warnings` (``on``), or print them at once (off, the
    default).  The CLI holds them while it validates, so bad input gives only its error line."""
    global _pending
    if on:
        _pending = []
        _warned.clear()
    else:
        flush_warnings()
        _pending = None


def flush_warnings(discard: bool = False) -> None:
    """Print (or with ``discard`` drop) the buffered warnings."""
    if _pending is None:
        return
    if not discard:
        for text in _pending:
            sys.stderr.write(f"warning: {text}\n")
        sys.stderr.flush()
    _pending.clear()


def warn_if_unusual(field: str, value: Any, typical: tuple[float, float] | list[float] | None, unit: str = "") -> None:
    """The one-line warning of a value outside its typical range (numbers only)."""
    if typical is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    lo, hi = typical
    if not lo <= value <= hi:
        u = f" {unit}" if unit else ""
        warn_input(field, f"{value:g}{u} is outside the usual range {lo:g}–{hi:g}{u}; check the value and unit")


def _check_items(path: str, value: Any, extra: dict[str, Any]) -> None:
    """Hard limits on the entries of a list/dict field (``items_gt``, ``items_ge``)."""
    if not isinstance(value, (list, tuple, dict)) or not ("items_gt" in extra or "items_ge" in extra):
        return
    items = value.items() if isinstance(value, dict) else enumerate(value)
    for k, v in items:
        if "items_gt" in extra and not v > extra["items_gt"]:
            raise SlabtrackInputError(f"{path}.{k}", f"must be > {extra['items_gt']:g}, got {v!r}")
        if "items_ge" in extra and not v >= extra["items_ge"]:
            raise SlabtrackInputError(f"{path}.{k}", f"must be ≥ {extra['items_ge']:g}, got {v!r}")


def _cross_check(model: BaseModel, prefix: str) -> None:
    """``model.cross_check()`` with the field named by its full dotted path."""
    check = getattr(model, "cross_check", None)
    if check is None:
        return
    try:
        check()
    except SlabtrackInputError as err:
        raise SlabtrackInputError(f"{prefix}.{err.field}" if prefix else err.field, err.message) from None


def _check_typical(model: BaseModel, prefix: str, warn: bool = True) -> None:
    _cross_check(model, prefix)
    for name, field in type(model).model_fields.items():
        value = getattr(model, name, None)
        path = f"{prefix}.{name}" if prefix else name
        extra = _extra(field)
        _check_items(path, value, extra)
        typical = extra.get("typical") if warn else None
        if typical is not None:
            if isinstance(value, (list, tuple)):
                for v in value:
                    warn_if_unusual(path, v, typical)
            elif isinstance(value, dict):
                for k, v in value.items():
                    warn_if_unusual(f"{path}.{k}", v, typical)
            else:
                warn_if_unusual(path, value, typical)
        if isinstance(value, BaseModel):
            _check_typical(value, path, warn)
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                if isinstance(v, BaseModel):
                    _check_typical(v, f"{path}.{i}", warn)
        elif isinstance(value, dict):
            for k, v in value.items():
                if isinstance(v, BaseModel):
                    _check_typical(v, f"{path}.{k}", warn)


# ------------------------------------------------------------------------------------ validation
def _number_kind(annotation: Any) -> str | None:
    """'number' if the annotation is int/float (optionally | None), 'bool', 'model' for a StrictModel."""
    if annotation in (int, float):
        return "number"
    if annotation is bool:
        return "bool"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return "model"
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return _number_kind(args[0])
    return None


def _prescan(cls: type[BaseModel], data: Any, prefix: str) -> None:
    """Reject what pydantic's lax mode would coerce silently: a bool or a string given for a number,
    anything but true/false for a bool."""
    if not isinstance(data, dict):
        return
    for key, value in data.items():
        field = cls.model_fields.get(key) if isinstance(key, str) else None
        if field is None:
            continue
        kind = _number_kind(field.annotation)
        path = f"{prefix}.{key}" if prefix else key
        if kind == "number" and isinstance(value, bool):
            raise SlabtrackInputError(path, f"must be a number, got {str(value).lower()}")
        if kind == "number" and isinstance(value, str):
            raise SlabtrackInputError(path, f"must be a number, got the string {describe_input(value)}")
        if kind == "bool" and value is not None and not isinstance(value, bool):
            raise SlabtrackInputError(path, f"must be true or false, got {describe_input(value)}")
        if kind == "model":
            sub = field.annotation
            if typing.get_origin(sub) in (typing.Union, types.UnionType):
                sub = next(a for a in typing.get_args(sub) if a is not type(None))
            _prescan(sub, value, path)


def _control_character(text: str) -> str | None:
    """The first control character of ``text`` (Unicode category Cc: NUL, escape, newline, …) as
    its code point (``U+0000`` for NUL), else ``None``."""
    for ch in text:
        if unicodedata.category(ch) == "Cc":
            return f"U+{ord(ch):04X}"
    return None


def check_text(data: Any, prefix: str = "") -> None:
    """Reject a control character in any text of ``data`` (values and table keys, at any depth): a
    name, a path or a title never holds one, and it would be echoed into files and the terminal."""
    stack: list[tuple[str, Any]] = [(prefix, data)]
    while stack:
        path, node = stack.pop()
        if isinstance(node, str):
            bad = _control_character(node)
            if bad is not None:
                raise SlabtrackInputError(path or "config", f"must not contain control characters, got {bad}")
        elif isinstance(node, dict):
            for k, v in node.items():
                sub = f"{path}.{k}" if path else str(k)
                if isinstance(k, str) and (bad := _control_character(k)) is not None:
                    raise SlabtrackInputError(path or "config", f"a key contains a control character ({bad})")
                stack.append((sub, v))
        elif isinstance(node, (list, tuple)):
            stack.extend((f"{path}.{i}" if path else str(i), v) for i, v in enumerate(node))


def validate_model(cls: type[M], data: dict[str, Any], prefix: str = "", warn: bool = True) -> M:
    """``cls.model_validate(data)`` with errors converted to :class:`SlabtrackInputError`; values
    outside a field's typical range give one warning line (``warn``); texts holding control characters
    are refused (:func:`check_text`)."""
    check_text(data, prefix)
    _prescan(cls, data, prefix)
    try:
        model = cls.model_validate(data)
    except ValidationError as err:
        raise validation_error_to_input_error(err, prefix, cls) from None
    except RecursionError:
        raise SlabtrackInputError(prefix or "config", "nested too deeply") from None
    _check_typical(model, prefix, warn)
    return model


def _depth(obj: Any, limit: int) -> int:
    """Nesting depth of tables/arrays, iteratively (a deep file must not exhaust the Python stack)."""
    deepest = 0
    stack = [(obj, 0)]
    while stack:
        node, d = stack.pop()
        if isinstance(node, dict):
            children = node.values()
        elif isinstance(node, list):
            children = node
        else:
            continue
        deepest = max(deepest, d + 1)
        if deepest > limit:
            return deepest
        stack.extend((c, d + 1) for c in children)
    return deepest


def _bracket_depth(text: str) -> int:
    """An upper bound of the inline nesting depth, before parsing (tomllib recurses per level)."""
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    return deepest


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML config; any problem raises :class:`SlabtrackInputError` with field ``config``:
    missing file, a folder or device, more than :data:`MAX_CONFIG_BYTES`, not UTF-8 (a byte-order mark
    is allowed), malformed TOML, nesting deeper than :data:`MAX_CONFIG_DEPTH`."""
    field = "config"
    p = Path(path)
    try:
        if not p.exists():
            raise SlabtrackInputError(field, f"file not found: {p}")
        if p.is_dir():
            raise SlabtrackInputError(field, f"{p} is a folder, not a TOML file")
        if not p.is_file():
            raise SlabtrackInputError(field, f"{p} is not a regular file")
        size = p.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise SlabtrackInputError(
                field, f"{p} is {size / 2**20:.1f} MiB; a config file may be at most {MAX_CONFIG_BYTES // 2**20} MiB"
            )
        with p.open("rb") as fh:
            raw = fh.read(MAX_CONFIG_BYTES + 1)
    except OSError as err:
        raise SlabtrackInputError(field, f"cannot read {p}: {err.strerror or err}") from None
    if len(raw) > MAX_CONFIG_BYTES:
        raise SlabtrackInputError(field, f"{p} is larger than {MAX_CONFIG_BYTES // 2**20} MiB")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise SlabtrackInputError(field, f"{p} is not UTF-8 text (byte {err.start}: {err.reason})") from None
    if "\x00" in text:
        raise SlabtrackInputError(field, f"{p} is not a text file (contains NUL bytes)")
    if _bracket_depth(text) > MAX_CONFIG_DEPTH:
        raise SlabtrackInputError(field, f"{p} nests tables/arrays deeper than {MAX_CONFIG_DEPTH} levels")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SlabtrackInputError(field, f"malformed TOML in {p}: {err}") from None
    except RecursionError:
        raise SlabtrackInputError(field, f"{p} nests tables/arrays too deeply") from None
    if _depth(data, MAX_CONFIG_DEPTH) > MAX_CONFIG_DEPTH:
        raise SlabtrackInputError(field, f"{p} nests tables/arrays deeper than {MAX_CONFIG_DEPTH} levels")
    return data


__all__ = [
    "MAX_CONFIG_BYTES", "MAX_CONFIG_DEPTH", "StrictModel", "check_text", "read_toml", "set_quiet", "validate_model",
    "validation_error_to_input_error", "warn_if_unusual", "warn_input",
]
