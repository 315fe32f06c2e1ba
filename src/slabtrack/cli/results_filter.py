"""``slabtrack results`` filters and parameter columns: ``--where key=value`` keeps the runs whose
``key`` (a column of the summary: ``task``, ``sweep``, a swept parameter such as ``design.t1``, an option
``option.panel_state``, a scalar result) equals ``value``; numbers compare as numbers (``0.19`` matches
``0.190``), anything else as text."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from slabtrack.errors import SlabtrackInputError

#: Columns every run row has (shown in the table already); a dotted key is a swept parameter or option.
BASE_COLUMNS = ("name", "task", "seed", "wall_time_s", "status")


def parse_where(terms: Sequence[str] | None, flag: str = "--where") -> list[tuple[str, str]]:
    """``["design.t1=0.19", "task=simulate"]`` → ``[("design.t1", "0.19"), ("task", "simulate")]``."""
    out = []
    for term in terms or []:
        key, sep, value = term.partition("=")
        if not sep or not key.strip():
            raise SlabtrackInputError(flag, f"must be KEY=VALUE (e.g. design.t1=0.19), got {term!r}")
        out.append((key.strip(), value.strip()))
    return out


def _equal(stored: Any, wanted: str) -> bool:
    if stored is None:
        return wanted.lower() in ("", "none", "null")
    if isinstance(stored, bool):
        return wanted.lower() == str(stored).lower()
    if isinstance(stored, (int, float)):
        try:
            w = float(wanted)
        except ValueError:
            return False
        return math.isclose(float(stored), w, rel_tol=1e-9, abs_tol=0.0) or float(stored) == w
    return str(stored) == wanted


def filter_rows(rows: Sequence[dict[str, Any]], where: Sequence[tuple[str, str]], flag: str = "--where"
                ) -> list[dict[str, Any]]:
    """The rows matching every ``(key, value)``; a key no run has is an error naming the keys there are."""
    if not where:
        return list(rows)
    keys = {k for r in rows for k in r}
    for key, _ in where:
        if rows and key not in keys:
            near = sorted(k for k in keys if key.split(".")[-1] in k)[:5] or sorted(keys)[:8]
            raise SlabtrackInputError(flag, f"no run has the key {key!r}; keys include {', '.join(near)}")
    return [r for r in rows if all(key in r and _equal(r[key], value) for key, value in where)]


def parameter_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The swept parameters and options of the rows (dotted keys, first-seen order) that vary or are set."""
    cols: list[str] = []
    for r in rows:
        for k in r:
            if "." in k and k not in cols:
                cols.append(k)
    return cols


def cell(value: Any) -> str:
    """A table cell: floats with 6 significant digits, None empty."""
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
