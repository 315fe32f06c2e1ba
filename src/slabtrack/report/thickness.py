"""Report section: dynamic thickness study and CO2 saving (paper §5.2 Fig. 12, §6)."""

from __future__ import annotations

from slabtrack.report._common import require
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section

KEY = "thickness"
TITLE = "Thickness study: crack-free panel thickness and CO2 saving"
PAPER_REF = "§5.2, Fig. 12, §6"


def plan(ctx: ReportContext) -> list:
    require("slabtrack.stress")
    return []


def build(ctx: ReportContext, results: RunResults) -> Section:
    require("slabtrack.stress")
    return Section(KEY, TITLE, PAPER_REF)
