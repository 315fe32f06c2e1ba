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
    #: row index → one-line reason (with the docs page that explains it) for a row whose verdict is NO
    reasons: dict[int, str] = field(default_factory=dict)

    def column(self, name: str) -> list[Any]:
        i = self.columns.index(name)
        return [r[i] for r in self.rows]

    @property
    def verdict_column(self) -> int | None:
        """Index of the column that says whether a row agrees with the paper (one criterion per table)."""
        for name in VERDICT_COLUMNS:
            if name in self.columns:
                return self.columns.index(name)
        return None

    def verdicts(self) -> list[str]:
        """The verdict of each row ("yes", "NO" or "n/a"); empty if the table has no verdict column."""
        i = self.verdict_column
        return [] if i is None else [str(r[i]) for r in self.rows]

    def nos(self) -> list[int]:
        return [k for k, v in enumerate(self.verdicts()) if v == "NO"]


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

    def score(self, kind: str) -> tuple[int, int]:
        """(rows that agree, rows judged) over the section's tables: ``kind`` "comparison" (the
        ``within target`` column) or "statement" (``holds in ours``); "n/a" rows are not judged."""
        col = "within target" if kind == "comparison" else "holds in ours"
        got = [v for t in self.tables if t.verdict_column is not None and t.columns[t.verdict_column] == col
               for v in t.verdicts() if v in ("yes", "NO")]
        return sum(v == "yes" for v in got), len(got)

    def explain_nos(self) -> None:
        """Give every NO row without a reason the section's default one (:data:`SECTION_NO_REASONS`);
        a NO statement also names its evidence."""
        default = SECTION_NO_REASONS.get(self.key, "see the section's notes")
        for t in self.tables:
            for k in t.nos():
                if k in t.reasons:
                    continue
                if "evidence" in t.columns and t.columns[t.verdict_column] == "holds in ours":
                    ev = t.rows[k][t.columns.index("evidence")]
                    t.reasons[k] = f"not shown by ours{f' ({ev})' if ev else ''}; {default}"
                else:
                    t.reasons[k] = default

    @classmethod
    def unavailable(cls, key: str, title: str, paper_ref: str, reason: str) -> Section:
        return cls(key=key, title=title, paper_ref=paper_ref, available=False, reason=reason)


COMPARISON_COLUMNS = ["quantity", "unit", "ours", "paper", "deviation", "target", "within target"]
#: The verdict columns: a comparison with the paper's number, or a qualitative statement of the paper.
VERDICT_COLUMNS = ("within target", "holds in ours")

#: The one-line reason (and the docs page explaining it) of a NO that has no reason of its own.
SECTION_NO_REASONS = {
    "static": "the paper does not publish its rule set; the reconstructed one meets t1 but not t2/CO2 "
              "(docs/static_method.md, §4 Table 5 reproduction and §5 Q1–Q2)",
    "rc": "reconstructed RC inputs the paper does not give (h0, bar layer, creep; docs/rc_model.md, "
          "Assumptions and their defaults)",
    "dynamics": "random irregularities with unpublished phases and seeds "
                "(docs/dynamics.md, Sampling intervals and Fig. 8 and Tables 6–7)",
    "stress": "one realisation of random irregularities with unpublished phases and seeds "
              "(docs/stress.md, Status of the paper targets)",
    "thickness": "a coarser study model than the paper's (docs/stress.md, Status of the paper targets)",
    "design": "beyond the paper (docs/design.md)",
}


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
