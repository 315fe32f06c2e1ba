"""Generate docs/config_reference.md from the pydantic schema of the whole TOML config.

    .venv/bin/python docs/gen_config_reference.py          # writes docs/config_reference.md
    .venv/bin/python docs/gen_config_reference.py --check  # exit 1 if the file is out of date

One table per config section (nested models get their own heading), with type, default, the hard
limits and typical range declared on the field, and its description (units and [assumption] tags come
from the descriptions).
"""

from __future__ import annotations

import sys
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from slabtrack.config import SlabtrackConfig

OUT = Path(__file__).with_name("config_reference.md")


def _type_name(annotation: Any) -> str:
    text = getattr(annotation, "__name__", None) if not typing.get_args(annotation) else None
    if text is None:
        text = str(annotation).replace("typing.", "")
    for mod in ("slabtrack.config.", "slabtrack.", "study.", "track.", "dynamics.", "modal.", "rc.", "static.",
                "stress.", "materials.", "design."):
        text = text.replace(mod, "")
    return text.replace("|", "\\|")


def _submodel(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _default(field: Any, instance: BaseModel | None, name: str) -> str:
    if instance is not None:
        value = getattr(instance, name)
    elif field.default_factory is not None:
        try:
            value = field.default_factory()
        except TypeError:
            return "(computed)"
    elif field.default is PydanticUndefined:
        return "**required**"
    else:
        value = field.default
    if isinstance(value, BaseModel):
        return "(table)"
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"`{text}`".replace("|", "\\|")


def _kind(annotation: Any) -> Any:
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, __import__("types").UnionType) and len(args) == 1:
        return args[0]
    return annotation


def _hard(field: Any) -> str:
    """The hard limits of a field (outside them: an error): numeric bounds, the choices of a choice
    field, and what a text or a flag must be."""
    parts = []
    for m in field.metadata:
        for attr, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
            if hasattr(m, attr) and getattr(m, attr) is not None:
                parts.append(f"{sym} {getattr(m, attr):g}")
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    for key, sym in (("items_gt", "entries >"), ("items_ge", "entries ≥")):
        if key in extra:
            parts.append(f"{sym} {extra[key]:g}")
    kind = _kind(field.annotation)
    if typing.get_origin(kind) is typing.Literal:
        parts.append("one of " + ", ".join(f"`{c}`" for c in typing.get_args(kind)))
    elif kind is bool:
        parts.append("true or false")
    elif kind is str:
        parts.append("text, no control characters")
    elif kind in (int, float) and not parts:
        parts.append("any finite number" if kind is float else "any integer")
    elif kind in (int, float):
        parts.append("finite")
    return ", ".join(parts)


def _typical(field: Any) -> str:
    """The typical range (outside it: a warning line), or — if the field warns for no value."""
    extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
    if "typical" in extra:
        lo, hi = extra["typical"]
        return f"{lo:g}–{hi:g}"
    return "—"


def section_docs(model: type[BaseModel], path: str, out: list[str], instance: BaseModel | None = None) -> None:
    """One table for ``model``; defaults are read from ``instance`` (the default config) when given."""
    doc = (model.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
    rows = []
    nested = []
    for name, field in model.model_fields.items():
        sub = _submodel(field.annotation)
        if sub is not None:
            nested.append((name, sub))
            continue
        desc = (field.description or "").replace("|", "\\|").replace("\n", " ")
        rows.append(f"| `{name}` | {_type_name(field.annotation)} | {_default(field, instance, name)} | "
                    f"{_hard(field)} | {_typical(field)} | {desc} |")
    out.append(f"\n## `[{path}]`\n")
    if doc:
        out.append(doc + "\n")
    if rows:
        out += ["| key | type | default | hard limits (error) | typical (warning) | description |",
                "|---|---|---|---|---|---|", *rows]
    for name, sub in nested:
        section_docs(sub, f"{path}.{name}", out, getattr(instance, name) if instance is not None else None)


def render() -> str:
    out = [
        "# Configuration reference",
        "",
        "Generated from the pydantic schema by `docs/gen_config_reference.py` — do not edit by hand.",
        "All quantities are SI (N, m, s, Pa, kg) unless the key or description says otherwise; unknown keys",
        "are rejected and every value is range-checked (errors name the dotted field).",
        "Load a file with `--config FILE`; any key not given keeps its default.",
        "",
        "**Validation.** Every number must be finite (`nan`, `inf` are rejected; a field meaning \"no limit\"",
        "takes no value instead), a number is never given as a string or `true`/`false`, and no text holds a",
        "control character. Two columns per field: the *hard limits* bound what is physically possible for a",
        "slab track (outside them: `error: <field>: …`, exit code 2, before any work), the *typical* range the",
        "usual designs (outside it: one line `warning: <field>: …` on stderr, silenced by `slabtrack --quiet`;",
        "— : no warning). An unknown key is an error that names the closest known key (`did you mean …?`).",
        "A config file may be at most 10 MiB, UTF-8 (a byte-order mark is accepted) and nested at most 32 levels.",
        "",
        "**Fields added later** declare the value that reproduces the earlier behaviour",
        "(`json_schema_extra={\"key_neutral\": value}` in the schema): while a field has that value (and it is",
        "its default) it is left out of the keys of stored runs and cached modal bases, which stay valid.",
    ]
    defaults = SlabtrackConfig()
    for name, field in SlabtrackConfig.model_fields.items():
        sub = _submodel(field.annotation)
        if sub is not None:
            section_docs(sub, name, out, getattr(defaults, name))
    from slabtrack.config.study import SweepConfig

    out.append("\n## `[[study.sweeps]]` (array of tables)\n")
    sub: list[str] = []
    section_docs(SweepConfig, "study.sweeps", sub)
    out += sub[1:]
    from slabtrack.config.output import ReceiverConfig

    out.append("\n## `[[output.receivers]]` (array of tables)\n")
    sub = []
    section_docs(ReceiverConfig, "output.receivers", sub)
    out += sub[1:]
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = render()
    if "--check" in argv:
        current = OUT.read_text(encoding="utf-8") if OUT.exists() else ""
        if current != text:
            print(f"{OUT} is out of date; run docs/gen_config_reference.py", file=sys.stderr)
            return 1
        return 0
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
