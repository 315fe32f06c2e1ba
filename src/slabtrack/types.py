"""Shared ``Literal`` types of the names that appear in configs, studies, results and the report,
with the tuples of their values (in the paper's order)."""

from __future__ import annotations

from typing import Literal, get_args

#: The paper's three panel concrete classes (Eq. 1: l, m, h).
PanelClass = Literal["C25/30", "C40/50", "C50/60"]
#: Track irregularity classes A (best) to E (worst), paper Section 4.2.
TrackClass = Literal["A", "B", "C", "D", "E"]
#: Panel states of the dynamic and stress analyses (paper Section 5.2): (i) uncracked, (ii) cracked
#: with short-term, (iii) with long-term properties.
PanelState = Literal["uncracked", "cracked_short", "cracked_long"]

PANEL_CLASSES: tuple[str, ...] = get_args(PanelClass)
TRACK_CLASSES: tuple[str, ...] = get_args(TrackClass)
PANEL_STATES: tuple[str, ...] = get_args(PanelState)
