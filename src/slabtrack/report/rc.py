"""Report section: reinforced-concrete panel (paper §5.3: Table 9, Figs 13–17).

Computed in-process (the whole section takes well under a second) with the RC engine's vectorised
kernel ``slabtrack.rc.evaluate``.  The bending moment is the maximum lateral moment of our own stress
section when it ran, otherwise the paper's 9.72 kNm/m (labelled as such).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from slabtrack import paper as pv
from slabtrack import rc
from slabtrack.codes import ec2
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, Table

KEY = "rc"
TITLE = "Reinforced-concrete panel: cracked stiffness, steel stress, crack widths, minimum steel"
PAPER_REF = "§5.3, Table 9, Figs 13–17"

#: Fig. 13 cases (a)–(d) and Fig. 14 cases (a)–(c): (label, state, term, restraint).
FIG13_CASES = (("(a) State I, short term, no restraint", "I", "short", "none"),
               ("(b) State II, short term, no restraint", "II", "short", "none"),
               ("(c) State II, long term, no restraint", "II", "long", "none"),
               ("(d) State II, long term, full restraint", "II", "long", "full"))
FIG14_CASES = (("(a) short term, no restraint", "II", "short", "none"),
               ("(b) long term, no restraint", "II", "long", "none"),
               ("(c) long term, full restraint", "II", "long", "full"))


def plan(ctx: ReportContext) -> list:
    return []


def _grid(start: float, stop: float, step: float, n_max: int) -> np.ndarray:
    g = np.arange(start, stop + 0.5 * step, step)
    if g.size > n_max:
        g = np.linspace(start, stop, n_max)
    return g


def build(ctx: ReportContext, results: RunResults) -> Section:
    cfg = ctx.config
    sec = Section(KEY, TITLE, PAPER_REF)
    moment = ctx.extra.get("moment_lateral_max_Nm_per_m")
    if moment is None:
        moment = float(cfg.rc.moment_per_m)
        sec.notes.append(f"Bending moment: {moment / 1e3:.2f} kNm/m — the paper's maximum lateral moment "
                         "(Fig. 10); our stress section did not provide one.")
    else:
        sec.notes.append(f"Bending moment: {moment / 1e3:.2f} kNm/m — the maximum lateral moment of OUR stress "
                         f"section (paper: {pv.RC_MOMENT_NM_PER_M / 1e3:.2f} kNm/m).")

    _table9(cfg, sec)
    curves13, curves14 = _cover_figures(ctx, moment, sec)
    _ratio_figures(ctx, moment, sec)
    ms_rows, governs, ref = _min_steel(ctx, moment, sec)
    _statements(cfg, sec, curves13, curves14, ms_rows, governs, ref)
    return sec


def _table9(cfg, sec: Section) -> None:
    # --- Table 9 ---------------------------------------------------------------------------------
    rows = []
    table9_rows = []
    for cls in pv.PANEL_CLASSES:
        t1 = pv.TABLE9_T1_M[cls]
        s = rc.section_stiffness(cfg, panel_class=cls, t1=t1)
        table9_rows.append([cls, t1 * 100, s.EI_state1 / 1e6, s.EI_state2_short / 1e6, s.ratio_short * 100,
                            s.EI_state2_long / 1e6, s.ratio_long * 100, s.phi_creep, s.eps_cs * 1e4])
        rows.append(rm.comparison_row(f"{cls}: EI_II,short / EI_I", s.ratio_short, pv.TABLE9_RATIO_SHORT[cls],
                                   pv.TABLE9_RATIO_SHORT_TOL, "%", 100))
        rows.append(rm.comparison_row(f"{cls}: EI_II,long / EI_I", s.ratio_long, pv.TABLE9_RATIO_LONG[cls],
                                   pv.TABLE9_RATIO_LONG_TOL, "%", 100))
        if cls == "C25/30":
            rows.append(rm.comparison_row("C25/30: EI_II,short", s.EI_state2_short,
                                       pv.TABLE9_EI_C2530_MNm2["state2_short"] * 1e6, pv.TABLE9_EI_TOL,
                                       "MN·m²/m", 1e-6))
            rows.append(rm.comparison_row("C25/30: EI_II,long", s.EI_state2_long,
                                       pv.TABLE9_EI_C2530_MNm2["state2_long"] * 1e6, pv.TABLE9_EI_TOL,
                                       "MN·m²/m", 1e-6))
    c2530 = cfg.materials.concrete_class("C25/30")
    fl = float(ec2.f_ctm_fl(c2530.f_ctm, 0.19))
    rows.append(rm.comparison_row("f_ctm,fl (C25/30, t1 = 0.19 m, Eq. 24)", fl, pv.F_CTM_FL_C2530_019_PA,
                               pv.F_CTM_FL_TOL, "MPa", 1e-6))
    sec.tables.append(Table("Table 9 — bending stiffness per metre (ours)",
                            ["class", "t1 [cm]", "EI_I [MN·m²/m]", "EI_II,st [MN·m²/m]", "st / I [%]",
                             "EI_II,lt [MN·m²/m]", "lt / I [%]", "φ(∞,t0)", "ε_cs [1e-4]"], table9_rows,
                            notes="c = 20 mm, φ20/140; creep and shrinkage inputs from [rc] (RH, t0, h0, cement "
                                  "class are documented assumptions)."))
    sec.tables.append(Table("Table 9 and Eq. 24 — ours vs paper", rm.COMPARISON_COLUMNS, rows,
                            notes="Only the percentages of Table 9 are legible for all classes; its EI values "
                                  "are compared for C25/30 only."))



def _cover_figures(ctx: ReportContext, moment: float, sec: Section) -> tuple[dict, dict]:
    cfg = ctx.config
    # --- Figs 13–14: vs cover ---------------------------------------------------------------------
    n = max(ctx.plan.rc_points, 3)
    covers = _grid(*cfg.rc.cover_range, n_max=n)
    fy = cfg.materials.steel.f_yk
    curves13: dict[str, dict[str, np.ndarray]] = {}
    curves14: dict[str, dict[str, np.ndarray]] = {}
    for cls in pv.PANEL_CLASSES:
        t1 = float(cfg.rc.study_classes.get(cls, pv.TABLE9_T1_M[cls]))
        d = cfg.design.with_(panel_class=cls, t1=t1)
        r0 = d.reinforcement
        mat = rc.panel_materials(cfg, cls, t1)
        ok_c = covers[covers + 1.5 * r0.bar_diameter < t1 / 2]
        geom = rc.PanelGeometry(t1, ok_c, r0.bar_diameter, r0.spacing, cfg.rc.bar_layer)
        for label, state, term, restraint in FIG13_CASES:
            r = rc.evaluate(geom, mat, cfg.rc, moment, restraint, term, state)
            curves13.setdefault(label, {})[cls] = (ok_c, np.asarray(r.sigma_s_max, float))
        for label, state, term, restraint in FIG14_CASES:
            r = rc.evaluate(geom, mat, cfg.rc, moment, restraint, term, state)
            curves14.setdefault(label, {})[cls] = (ok_c, np.asarray(r.w, float))
    for name, title, curves, ylabel, scale, hline in (
        ("fig13_steel_stress_vs_cover", "Fig. 13 — maximum steel stress vs concrete cover", curves13, "σ_s [MPa]",
         1e-6, (fy * 1e-6, "f_yk")),
        ("fig14_crack_width_vs_cover", "Fig. 14 — crack width vs concrete cover", curves14, "w [mm]", 1e3,
         (pv.CRACK_WIDTH_LIMIT_M * 1e3, "limit 0.3 mm")),
    ):
        sec.figures.append(_panel_figure(name, title, curves, "cover [mm]", ylabel, 1e3, scale, ctx.dpi, hline=hline))

    return curves13, curves14


def _ratio_figures(ctx: ReportContext, moment: float, sec: Section) -> None:
    cfg = ctx.config
    n = max(ctx.plan.rc_points, 3)
    # --- Figs 15–16: vs steel ratio, C25/30, long term -------------------------------------------
    cls = "C25/30"
    t1 = float(cfg.rc.study_classes.get(cls, 0.19))
    mat = rc.panel_materials(cfg, cls, t1)
    phis = _grid(*cfg.rc.fig15_bar_diameters, n_max=max(n, 5))
    c = cfg.design.reinforcement.cover
    curves15: dict[str, dict[str, Any]] = {}
    curves16: dict[str, dict[str, Any]] = {}
    for restraint, label in (("none", "(a) no restraint"), ("full", "(b) full restraint")):
        for s in cfg.rc.fig15_spacings:
            ph = phis[(phis < s) & (c + 1.5 * phis < t1 / 2)]
            geom = rc.PanelGeometry(t1, c, ph, s, cfg.rc.bar_layer)
            r = rc.evaluate(geom, mat, cfg.rc, moment, restraint, "long", "II")
            ratio = np.asarray(rc.steel_ratio(ph, s, t1, cfg.rc.steel_ratio_layers), float)
            curves15.setdefault(label, {})[f"s = {s * 1e3:.0f} mm"] = (ratio, np.asarray(r.sigma_s_max, float))
            curves16.setdefault(label, {})[f"s = {s * 1e3:.0f} mm"] = (ratio, np.asarray(r.w, float))
    from slabtrack.rc.fatigue import swt_max_stress_limit

    smax = swt_max_stress_limit(cfg.materials.steel.f_u, cfg.rc.fatigue_k_tot, cfg.rc.fatigue_limit_ratio)
    sec.figures.append(_panel_figure("fig15_steel_stress_vs_ratio", "Fig. 15 — steel stress vs steel ratio (C25/30, long term)",
                                     curves15, "steel ratio [%]", "σ_s [MPa]", 100, 1e-6, ctx.dpi,
                                     hline=(smax * 1e-6, "σ_max at the reduced fatigue limit")))
    sec.figures.append(_panel_figure("fig16_crack_width_vs_ratio", "Fig. 16 — crack width vs steel ratio (C25/30, long term)",
                                     curves16, "steel ratio [%]", "w [mm]", 100, 1e3, ctx.dpi,
                                     hline=(pv.CRACK_WIDTH_LIMIT_M * 1e3, "limit 0.3 mm")))



def _min_steel(ctx: ReportContext, moment: float, sec: Section) -> tuple[list, dict, float | None]:
    cfg = ctx.config
    # --- Fig. 17: minimum steel ------------------------------------------------------------------
    ms_rows = []
    fig, axes = rm.new_figure(2, 1, 5.2, 3.8)
    ref = None
    governs: dict[str, list[str]] = {}
    for k, restraint in enumerate(("none", "full")):
        res = rc.min_steel_search(cfg, moment, restraint)
        ax = axes[0][k]
        x = [r.bar_diameter_m * 1e3 for r in res]
        y = [np.nan if r.steel_kg_per_panel is None else r.steel_kg_per_panel for r in res]
        ax.plot(x, y, "o-", label="minimum steel")
        ref = res[0].reference_steel_kg_per_panel
        ax.axhline(ref, color="k", ls="--", label="φ20/140 (standard's example)")
        ax.set_xlabel("bar diameter [mm]")
        ax.set_ylabel("steel per panel [kg]")
        ax.set_title(f"({'ab'[k]}) {restraint} restraint")
        ax.legend(fontsize=8)
        for r in res:
            governs.setdefault(restraint, []).append(r.governing)
            ms_rows.append([restraint, r.bar_diameter_m * 1e3,
                            "none passes" if r.max_spacing_m is None else r.max_spacing_m * 1e3,
                            r.steel_kg_per_panel, r.co2_kg_per_panel, r.governing])
    sec.figures.append(rm.figure_from_matplotlib(fig, "fig17_min_steel", "Fig. 17 — minimum steel per panel vs bar diameter",
                                              "Steel per 5.2 × 2.6 m panel just meeting fatigue, crack-width and "
                                              "yield limits; CO2 = 0.548 kg/kg × mass.", ctx.dpi))
    sec.tables.append(Table("Fig. 17 — minimum steel per panel (ours)",
                            ["restraint", "φ [mm]", "max spacing [mm]", "steel [kg/panel]", "CO2 [kg/panel]",
                             "governing"], ms_rows))
    rows = [rm.comparison_row("steel of φ20/140 per panel", ref, pv.STANDARD_STEEL_KG_PER_PANEL,
                           pv.Tol(rel=1e-3), "kg")]
    sec.tables.append(Table("Fig. 17 reference line — ours vs derived value (docs/verification.md R25)",
                            rm.COMPARISON_COLUMNS, rows))

    return ms_rows, governs, ref


def _statements(cfg, sec: Section, curves13: dict, curves14: dict, ms_rows: list, governs: dict,
                ref: float | None) -> None:
    fy = cfg.materials.steel.f_yk
    # --- statements (docs/verification.md R29–R31) ---------------------------------------------------
    st = []
    all_s = np.concatenate([v[1] for d in curves13.values() for v in d.values()])
    st.append(rm.statement_row("σ_s < 500 MPa in all four Fig. 13 cases", bool(np.nanmax(all_s) < fy),
                            f"max {np.nanmax(all_s) / 1e6:.1f} MPa"))
    a = curves13[FIG13_CASES[0][0]]["C25/30"][1]
    b = curves13[FIG13_CASES[1][0]]["C25/30"][1]
    st.append(rm.statement_row("State I steel stress falls and State II rises with the cover (C25/30)",
                            bool(a[-1] < a[0] and b[-1] > b[0]),
                            f"I: {a[0] / 1e6:.1f}→{a[-1] / 1e6:.1f}; II: {b[0] / 1e6:.1f}→{b[-1] / 1e6:.1f} MPa"))
    peak = {lab: max(np.nanmax(v[1]) for v in d.values()) for lab, d in curves13.items()}
    st.append(rm.statement_row("full restraint + long term gives the highest steel stress",
                            max(peak, key=peak.get) == FIG13_CASES[3][0],
                            ", ".join(f"{k[:3]} {v / 1e6:.0f}" for k, v in peak.items()) + " MPa"))
    w = np.concatenate([v[1] for d in curves14.values() for v in d.values()])
    wr = curves14[FIG14_CASES[0][0]]["C25/30"][1]
    st.append(rm.statement_row("crack width rises with the cover and stays < 0.3 mm (Fig. 14)",
                            bool(wr[-1] >= wr[0] and np.nanmax(w) < pv.CRACK_WIDTH_LIMIT_M),
                            f"max {np.nanmax(w) * 1e3:.3f} mm"))
    fat_share = np.mean([g == "fatigue" for gs in governs.values() for g in gs]) if governs else 0.0
    st.append(rm.statement_row("fatigue (steel stress) governs most minimum-steel configurations (Fig. 17)",
                            bool(fat_share > 0.5), f"{fat_share * 100:.0f} % of configurations"))
    none_mass = [r[3] for r in ms_rows if r[0] == "none" and r[3] is not None]
    st.append(rm.statement_row("without restraint far less steel than φ20/140 is needed",
                            bool(none_mass and max(none_mass) < 0.5 * (ref or np.inf)),
                            f"max {max(none_mass):.0f} kg vs {ref:.0f} kg" if none_mass else "no passing configuration"))
    sec.tables.append(Table("Paper statements (§5.3)", rm.STATEMENT_COLUMNS, st))




def _panel_figure(name, title, curves, xlabel, ylabel, xs, ys, dpi, hline=None):
    """One subplot per case, one line per class/spacing."""
    fig, axes = rm.new_figure(len(curves), 1, 4.2, 3.4)
    for ax, (label, lines) in zip(axes[0], curves.items(), strict=True):
        for k, (lname, (x, y)) in enumerate(lines.items()):
            # curves of the classes often coincide: line style and marker as well as colour tell them apart
            ax.plot(np.asarray(x) * xs, np.asarray(y) * ys, ls=("-", "--", ":", "-.")[k % 4],
                    marker="osD^v"[k % 5], ms=4, markevery=max(1, len(x) // 6), label=lname)
        if hline is not None:
            ax.axhline(hline[0], color="k", ls="--", lw=1, label=hline[1])
        ax.set_title(label, fontsize=9)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
    return rm.figure_from_matplotlib(fig, name, title, "Ours; compare the trends with the paper's figure.", dpi)
