"""Reproduction report: comparison arithmetic, rendering, graceful degradation, and a real report on a
small configuration (tables with our values beside the paper's, figures embedded).

References: the paper values of ``slabtrack.paper`` are checked against the paper's
printed tables (Table 5, 6, 7, 8, 9 as transcribed in slabtrack/paper.py, IDs of docs/verification.md); the deviation column is
checked by hand arithmetic; the report content against docs/verification.md R15/R16/T5 through the RC engine.
"""

from __future__ import annotations

import base64
import re

import pytest

from slabtrack import paper as pv
from slabtrack.config import load_config
from slabtrack.report import reproduce
from slabtrack.report.model import Section, Table, comparison_row
from slabtrack.report.render import to_html, to_markdown


def test_paper_values_transcription():
    """Spot checks against docs/verification.md S6–S8, V17, V18, T1–T4, T7, T9 and R15–R16."""
    assert pv.TABLE5["C25/30"] == {"co2_kg_per_m": 137.0, "t1_m": 0.19, "w1_m": 2.6, "t2_m": 0.26, "w2_m": 3.2}
    assert pv.TABLE5["C50/60"]["t2_m"] == 0.09 and pv.TABLE5["C40/50"]["co2_kg_per_m"] == 147.0
    assert pv.TABLE6["C"] == (0.050, 0.049, 0.051) and pv.TABLE7["E"] == (0.050, 0.041, 0.054)
    assert (pv.FIG9_MAX_MOMENT_LONGITUDINAL_NM_PER_M, pv.FIG10_MAX_MOMENT_LATERAL_NM_PER_M,
            pv.FIG11_MAX_PRINCIPAL_STRESS_PA) == (8540.0, 9720.0, 1.63e6)
    assert pv.TABLE8 == {"moment_lateral": 0.072, "moment_longitudinal": 0.059, "principal_stress": 0.071}
    assert pv.TABLE9_RATIO_SHORT["C40/50"] == 0.318 and pv.TABLE9_RATIO_LONG["C50/60"] == 0.261
    assert pv.FIG12_CRACK_THICKNESS_M == 0.10 and pv.CO2_SAVING_FRACTION == 0.35


def test_comparison_row_deviation_and_targets():
    """Hand arithmetic: 140 vs 137 is +2.2 % (inside ±3 %); 0.215 m vs 0.19 m is +2.5 cm (outside ±1 cm)."""
    r = comparison_row("CO2", 140.0, 137.0, pv.Tol(rel=0.03), "kg/m")
    assert r[4] == "+2.2 %" and r[6] == "yes"
    r = comparison_row("t1", 0.215, 0.19, pv.Tol(abs=0.01), "cm", 100)
    assert r[2] == pytest.approx(21.5) and r[3] == pytest.approx(19.0) and r[4] == "+2.5" and r[6] == "NO"
    r = comparison_row("spread", 0.09, 0.05, pv.Tol(factor=2.0))
    assert r[6] == "yes" and comparison_row("spread", 0.11, 0.05, pv.Tol(factor=2.0))[6] == "NO"
    assert comparison_row("x", None, 1.0, pv.Tol(rel=0.1))[2] == "n/a"


def test_render_html_markdown_and_unavailable():
    png = base64.b64decode("iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==")
    from slabtrack.report.model import Figure

    ok = Section("a", "Part A", "§1", tables=[Table("T", ["q", "ours"], [["x", 1.23456]])],
                 figures=[Figure("f1", "Figure one", png, "cap")])
    missing = Section.unavailable("b", "Part B", "§2", "module slabtrack.nothing is not available")
    meta = {"slabtrack_version": "0", "seeds": {"a": [1, 2]}, "config": {"design": {"t1": 0.19}}}
    html = to_html("Title", [ok, missing], meta)
    assert "data:image/png;base64," in html and "1.235" in html
    assert "not available: module slabtrack.nothing is not available" in html
    md = to_markdown("Title", [ok, missing], meta, "figures")
    assert "| x | 1.235 |" in md and "![Figure one](figures/f1.png)" in md
    assert "**not available:** module slabtrack.nothing" in md


def _tiny_config():
    """Smaller than --quick: static (one axle load, 12 × 12 map) and RC, plus the dynamics section made
    absent (degradation)."""
    return load_config(None, {"study": {
        "executor": "serial",
        "report": {"sections": ["static", "rc", "dynamics"], "figure_dpi": 50},
        "quick": {"rc_points": 5, "axle_loads_t": [17.0], "map_axle_loads_t": [17.0], "map_points": 12},
    }})


def test_report_on_small_configuration(tmp_path, monkeypatch):
    """A real report.  Static: Table 5 ours beside the paper's (137 kg/m, 19 cm, 26 cm …), our CO2
    consistent with paper Eq. 1 at our thicknesses (docs/verification.md S5 arithmetic), Figs 6–7 embedded.
    RC: Table 9 ratios (R15/R16 targets met by the RC engine), f_ctm,fl = 3.67 MPa (T5), Figs 13–17.
    A section whose area fails says 'not available: <reason>' and is listed in the metadata."""
    import slabtrack.report.dynamics as dynamics_section
    from slabtrack.report.model import SectionUnavailable

    def absent(ctx):
        raise SectionUnavailable("module slabtrack.dynamics.passage cannot be imported (test)")

    monkeypatch.setattr(dynamics_section, "plan", absent)
    rep = reproduce(_tiny_config(), tmp_path, quick=True)
    html = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    secs = {s.key: s for s in rep.sections}
    assert not secs["dynamics"].available and "not available: module slabtrack.dynamics.passage" in html
    assert rep.metadata["sections_unavailable"]["dynamics"].startswith("module slabtrack.dynamics.passage")

    st = secs["static"]
    assert st.available, st.reason
    t5 = next(t for t in st.tables if t.title == "Table 5 — ours vs paper")
    rows = {r[0]: r for r in t5.rows}
    assert rows["C25/30: CO2"][3] == 137.0 and rows["C25/30: t1"][3] == pytest.approx(19.0)
    assert rows["C50/60: t2"][3] == pytest.approx(9.0) and rows["C40/50: CO2"][3] == 147.0
    ours = {r[0]: r for r in next(t for t in st.tables if t.title.startswith("Table 5 — optimum")).rows}
    for cls, c in (("C25/30", 290.0), ("C40/50", 390.0), ("C50/60", 430.0)):  # Eq. 1, S1, S2
        _, co2, t1_cm, w1, t2_cm, w2, _ = ours[cls]
        assert co2 == pytest.approx(0.678 * (c * w1 * t1_cm / 100 + 72.0 * w2 * t2_cm / 100), rel=1e-6)
        assert rows[f"{cls}: CO2"][2] == pytest.approx(co2)
    assert {f.name for f in st.figures} == {"fig7_axle_load_study", "fig6_pass_fail_17t"}

    rc = secs["rc"]
    assert rc.available, rc.reason
    comp = next(t for t in rc.tables if t.title.startswith("Table 9 and Eq. 24"))
    rows = {r[0]: r for r in comp.rows}
    # ours beside the paper's, with the deviation and the target verdict
    assert rows["C25/30: EI_II,short / EI_I"][3] == pytest.approx(33.9)
    assert rows["C25/30: EI_II,short / EI_I"][2] == pytest.approx(33.9, abs=0.5)
    assert rows["C40/50: EI_II,long / EI_I"][3] == pytest.approx(26.6)
    assert rows["f_ctm,fl (C25/30, t1 = 0.19 m, Eq. 24)"][2] == pytest.approx(3.67, abs=0.005)
    assert all(r[6] == "yes" for r in comp.rows)
    names = {f.name for f in rc.figures}
    assert {"fig13_steel_stress_vs_cover", "fig14_crack_width_vs_cover", "fig17_min_steel"} <= names
    assert html.count("data:image/png;base64,") == len(rc.figures) + len(st.figures)
    assert "| C25/30: EI_II,short / EI_I | % | 33.8" in md and "| C25/30: CO2 | kg/m |" in md
    for f in rc.figures + st.figures:
        assert (tmp_path / "figures" / f"{f.name}.png").read_bytes()[:4] == b"\x89PNG"
    # the scorecard first, every NO explained where it appears, no Python reprs in the text
    assert html.index("Scorecard") < html.index("Contents") and "| [Static design check" in md
    for sec in (st, rc):
        for t in sec.tables:
            assert set(t.nos()) == set(t.reasons), t.title
            for text in [t.notes, *t.reasons.values()]:
                assert not re.search(r"\[['\d]", text), text
        for n in sec.notes:
            assert not re.search(r"\[['\d]", n), n
    t5_nos = [t5.rows[k][0] for k in t5.nos()]
    assert all("docs/static_method.md" in t5.reasons[k] for k in t5.nos()), t5_nos
    meta = rep.metadata
    assert meta["mode"] == "quick" and meta["slabtrack_version"] and meta["n_runs"] == 2
    assert set(meta["section_times_s"]) == {"static", "rc", "dynamics"}
    assert "total_wall_time_s" in html and (tmp_path / "runs").is_dir()


def test_scorecard_counts_and_every_no_has_a_reason():
    """The scorecard counts the verdict column of each table (hand count: 2 of 3 within target, 1 of 2
    statements); every NO, also one a section forgot, gets a one-line reason with its docs page below
    its table, in HTML and Markdown."""
    from slabtrack.report.model import COMPARISON_COLUMNS, STATEMENT_COLUMNS, statement_row
    from slabtrack.report.render import scorecard

    comp = Table("T5", COMPARISON_COLUMNS, [comparison_row("a", 1.0, 1.0, pv.Tol(rel=0.1)),
                                           comparison_row("b", 2.0, 1.0, pv.Tol(rel=0.1)),
                                           comparison_row("c", 1.05, 1.0, pv.Tol(rel=0.1)),
                                           comparison_row("d", None, 1.0, pv.Tol(rel=0.1))],
                 reasons={1: "b is twice the paper value (docs/x.md)"})
    stmt = Table("S", STATEMENT_COLUMNS, [statement_row("holds", True), statement_row("fails", False, "3 > 2")])
    sec = Section("static", "Static", "§5.1", tables=[comp, stmt])
    sec.explain_nos()
    assert sec.score("comparison") == (2, 3) and sec.score("statement") == (1, 2)
    assert comp.reasons == {1: "b is twice the paper value (docs/x.md)"}
    assert "3 > 2" in stmt.reasons[1] and "docs/static_method.md" in stmt.reasons[1]
    card = scorecard([sec, Section.unavailable("rc", "RC", "§5.3", "no module")])
    assert card.rows[0][1:] == ["2 of 3", "1 of 2", "2 (reasons beside them)"]
    assert card.rows[1][1] == "not available"
    html = to_html("R", [sec], {})
    assert html.index("Scorecard") < html.index("Contents") and "<a href='#static'>Static</a>" in html
    assert "<b>NO</b> — b: b is twice the paper value (docs/x.md)" in html
    md = to_markdown("R", [sec], {}, "figures")
    assert "| [Static](#static) | 2 of 3 | 1 of 2 |" in md and '<a id="static"></a>' in md
    assert "* **NO** — fails: not shown by ours (3 > 2)" in md


def test_spread_tables_have_one_criterion():
    """Tables 6–7 (and 8): one verdict, ours/paper inside the 90 % range of two 5-realisation estimates
    (the Gumbel pivot's 0.34–2.94 without a large sample, slabtrack.statistics); a cell outside it says
    why. Paper Table 6, class C uncracked: 0.050."""
    from slabtrack.report.dynamics import SPREAD_COLUMNS, _spread_rows

    g = {"std_over_mean": 0.05 * 3.2, "std_over_mean_ci90": (0.1, 0.2)}
    ok = {"std_over_mean": 0.05 * 1.1, "std_over_mean_ci90": (0.04, 0.07)}
    small = {(250.0, "uncracked", "C"): g, (250.0, "uncracked", "B"): ok}
    rows, count, reasons = _spread_rows(250.0, ["uncracked"], ["B", "C"], small, {}, pv.TABLE6, "2d", 5)
    assert [c for c in SPREAD_COLUMNS if "within" in c or "±" in c] == ["within target"]
    assert [r[-1] for r in rows] == ["yes", "NO"] and count == {"cells": 2, "inside_range": 1}
    assert list(reasons) == [1] and "3.20" in reasons[1] and "docs/dynamics.md" in reasons[1]
    assert "factor" not in pv.SPREAD_CRITERION


def test_docs_state_the_report_criterion_for_tables_6_to_8():
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    for name in ("verification.md", "user_guide.md"):
        text = (docs / name).read_text(encoding="utf-8")
        assert not re.search(r"(within a|band:) factor[ -]2|factor-2 band", text), name
        assert "5-realisation estimates" in text, name
