"""Building blocks of the reproduction report: tables, figures, sections, and the paper comparison row."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from slabtrack.io.figures import png_bytes
from slabtrack.paper import Tol


class SectionUnavailable(Exception):
    """Raised by a section's ``plan`` or ``build`` when its analysis area is missing or failed."""


@dataclass
class Table:
    """A table of the report; cells are numbers or strings (formatted by the renderers)."""

    title: str
    columns: list[str]
    rows: list[list[Any]]
    notes: str = ""

    def column(self, name: str) -> list[Any]:
        i = self.columns.index(name)
        return [r[i] for r in self.rows]


@dataclass
class Figure:
    """A figure as PNG bytes; ``name`` is the file stem used by the Markdown output."""

    name: str
    title: str
    png: bytes
    caption: str = ""


@dataclass
class Section:
    key: str
    title: str
    paper_ref: str
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    available: bool = True
    reason: str = ""
    wall_time_s: float = 0.0
    seeds: list[int] = field(default_factory=list)

    @classmethod
    def unavailable(cls, key: str, title: str, paper_ref: str, reason: str) -> Section:
        return cls(key=key, title=title, paper_ref=paper_ref, available=False, reason=reason)


COMPARISON_COLUMNS = ["quantity", "unit", "ours", "paper", "deviation", "target", "within target"]


def comparison_row(
    quantity: str, ours: float | None, paper: float, tol: Tol, unit: str = "", scale: float = 1.0
) -> list[Any]:
    """``[quantity, unit, ours, paper, deviation, target, within]``; values are shown × ``scale``.

    The deviation is relative (%) for relative/factor targets and absolute (in the shown unit) for
    absolute ones; ``ours = None`` (not computed) gives "n/a"."""
    if ours is None or (isinstance(ours, float) and math.isnan(ours)):
        return [quantity, unit, "n/a", paper * scale, "n/a", tol.describe(scale, unit), "n/a"]
    if tol.abs is not None:
        dev = f"{(ours - paper) * scale:+.3g}"
    else:
        dev = f"{(ours / paper - 1.0) * 100:+.1f} %" if paper != 0 else "n/a"
    return [quantity, unit, ours * scale, paper * scale, dev, tol.describe(scale, unit),
            "yes" if tol.accepts(ours, paper) else "NO"]


def statement_row(statement: str, holds: bool | None, evidence: str = "") -> list[Any]:
    """A qualitative paper statement and whether our results show it."""
    return [statement, "n/a" if holds is None else ("yes" if holds else "NO"), evidence]


STATEMENT_COLUMNS = ["paper statement", "holds in ours", "evidence"]


def figure_from_matplotlib(fig: Any, name: str, title: str, caption: str = "", dpi: int = 110) -> Figure:
    """Render a matplotlib figure to PNG and close it."""
    return Figure(name=re.sub(r"[^A-Za-z0-9_.-]+", "_", name), title=title, png=png_bytes(fig, dpi), caption=caption)


def new_figure(ncols: int = 1, nrows: int = 1, width: float = 6.4, height: float = 4.0) -> tuple[Any, Any]:
    """A matplotlib figure on the non-interactive Agg backend."""
    from slabtrack.io.figures import subplots

    return subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False)
