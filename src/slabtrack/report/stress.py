"""Report section: stress fields in the panel (paper §5.2: Figs 9–11, Table 8)."""

from __future__ import annotations

from slabtrack.report._common import require
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section

KEY = "stress"
TITLE = "Stresses in the concrete panel"
PAPER_REF = "§5.2, Figs 9–11, Table 8"


def plan(ctx: ReportContext) -> list:
    require("slabtrack.stress")
    return []


def build(ctx: ReportContext, results: RunResults) -> Section:
    require("slabtrack.stress")
    return Section(KEY, TITLE, PAPER_REF)
