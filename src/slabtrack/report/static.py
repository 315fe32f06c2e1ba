"""Report section: static EN 16432-2-style check and CO2 optimisation (paper §5.1: Table 5, Figs 6–7).

Runs (one study task each, resumable): the optimum of every panel class at each axle load of Fig. 7
(which includes Table 5's 17 t), and one pass/fail map per axle load of Fig. 6.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from slabtrack import paper as pv
from slabtrack.config import SlabtrackConfig
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, Table
from slabtrack.static import feasibility as studies
from slabtrack.static import optimise as opt

KEY = "static"
TITLE = "Static design check and CO2-optimal dimensions"
PAPER_REF = "§5.1, Table 5, Figs 6–7"

# ------------------------------------------------------------------------------------------ tasks
def task_optimum(config: SlabtrackConfig, axle_load_t: float) -> xr.Dataset:
    """The CO2 optimum of every paper panel class at one axle load (paper Eqs. 1–3)."""
    recs = opt.optimise_classes(config, axle_load_t * 1000.0, classes=pv.PANEL_CLASSES)
    g = lambda name: np.array([float(getattr(r, name)) for r in recs])  # noqa: E731
    return xr.Dataset(
        {
            "co2_kg_per_m": (("panel_class",), g("co2_kg_per_m")),
            "t1_m": (("panel_class",), g("t1_m")),
            "t2_m": (("panel_class",), g("t2_m")),
            "w1_m": (("panel_class",), g("w1_m")),
            "w2_m": (("panel_class",), g("w2_m")),
            "feasible": (("panel_class",), np.array([int(r.feasible) for r in recs])),
            "limiting": (("panel_class",), np.array([str(r.limiting) for r in recs])),
        },
        coords={"panel_class": [r.concrete_class for r in recs], "axle_load_t": axle_load_t},
        attrs={"method_name": str(recs[0].method_name)},
    )


def task_map(config: SlabtrackConfig, axle_load_t: float, points: int) -> xr.Dataset:
    """Fig. 6: the smallest safety factor on a (t1, t2) grid per panel class, widths at the lower bounds."""
    fm = studies.feasibility_map(config, axle_load_t * 1000.0, classes=pv.PANEL_CLASSES, n_t1=points,
                                 n_t2=points, with_optima=False)
    return xr.Dataset(
        {"min_sf": (("panel_class", "t1", "t2"), np.asarray(fm.min_sf)),
         "limiting_index": (("panel_class", "t1", "t2"), np.asarray(fm.limiting_index))},
        coords={"panel_class": list(fm.classes), "t1": np.asarray(fm.t1), "t2": np.asarray(fm.t2),
                "axle_load_t": axle_load_t},
        attrs={"check_names": ",".join(fm.check_names)},
    )


# ------------------------------------------------------------------------------------------- plan
def _loads(ctx: ReportContext) -> list[float]:
    return sorted({*ctx.plan.axle_loads_t, ctx.plan.axle_load_t})


def plan(ctx: ReportContext) -> list:
    p = ctx.plan
    runs = [ctx.run("static_optimum", "slabtrack.report.static:task_optimum", options={"axle_load_t": a})
            for a in _loads(ctx)]
    runs += [ctx.run("static_map", "slabtrack.report.static:task_map",
                     options={"axle_load_t": a, "points": p.map_points}) for a in p.map_axle_loads_t]
    return runs


# ------------------------------------------------------------------------------------------ build
def build(ctx: ReportContext, results: RunResults) -> Section:
    runs = plan(ctx)
    n_opt = len(_loads(ctx))
    opts = results.require(runs[:n_opt])
    maps = results.require(runs[n_opt:])
    sec = Section(KEY, TITLE, PAPER_REF)
    by_load = {float(ds.axle_load_t): ds for ds in opts}
    t5 = by_load[float(ctx.plan.axle_load_t)]

    rows, ours = [], []
    for cls in pv.PANEL_CLASSES:
        d = t5.sel(panel_class=cls)
        ours.append([cls, float(d.co2_kg_per_m), float(d.t1_m) * 100, float(d.w1_m), float(d.t2_m) * 100,
                     float(d.w2_m), str(d.limiting.values)])
        ref = pv.TABLE5[cls]
        rows.append(rm.comparison_row(f"{cls}: CO2", float(d.co2_kg_per_m), ref["co2_kg_per_m"],
                                   pv.TABLE5_TOL["co2_kg_per_m"], "kg/m"))
        rows.append(rm.comparison_row(f"{cls}: t1", float(d.t1_m), ref["t1_m"], pv.TABLE5_TOL["t1_m"], "cm", 100))
        rows.append(rm.comparison_row(f"{cls}: t2", float(d.t2_m), ref["t2_m"], pv.TABLE5_TOL["t2_m"], "cm", 100))
        rows.append(rm.comparison_row(f"{cls}: w1", float(d.w1_m), ref["w1_m"], pv.TABLE5_TOL["w1_m"], "m"))
        rows.append(rm.comparison_row(f"{cls}: w2", float(d.w2_m), ref["w2_m"], pv.TABLE5_TOL["w2_m"], "m"))
    sec.tables.append(Table(f"Table 5 — optimum per panel class at {ctx.plan.axle_load_t:g} t (ours)",
                            ["class", "CO2 [kg/m]", "t1 [cm]", "w1 [m]", "t2 [cm]", "w2 [m]", "limiting check"],
                            ours))
    sec.tables.append(Table("Table 5 — ours vs paper", rm.COMPARISON_COLUMNS, rows,
                            notes="Reproduction targets (docs/verification.md, Reproduction targets): t1 ±1 cm, t2 ±2 cm, CO2 ±3 %, "
                                  "widths at the lower bounds."))

    # Fig. 7
    loads = sorted(by_load)
    fig, axes = rm.new_figure(2, 1, 5.0, 3.6)
    trend_rows = []
    for k, cls in enumerate(pv.PANEL_CLASSES):
        t1 = np.array([float(by_load[a].sel(panel_class=cls).t1_m) for a in loads])
        t2 = np.array([float(by_load[a].sel(panel_class=cls).t2_m) for a in loads])
        co2 = np.array([float(by_load[a].sel(panel_class=cls).co2_kg_per_m) for a in loads])
        # t1 is often the same for every class: nested line widths and own markers keep each visible
        (line,) = axes[0][0].plot(loads, t1 * 100, "-", marker="o^v"[k % 3], lw=3.2 - 1.1 * (k % 3), ms=7 - 1.5 * (k % 3),
                                  label=f"t1 {cls}")
        axes[0][0].plot(loads, t2 * 100, "s--", color=line.get_color(), label=f"t2 {cls}")
        axes[0][1].plot(loads, co2, "o-", color=line.get_color(), label=cls)
        # the paper's optimum at 17 t (Table 5), open markers of the same colour
        ref = pv.TABLE5[cls]
        axes[0][0].plot([pv.TABLE5_AXLE_LOAD_T] * 2, [ref["t1_m"] * 100, ref["t2_m"] * 100], "D", mfc="none",
                        mec=line.get_color(), ms=8, mew=1.4)
        axes[0][1].plot(pv.TABLE5_AXLE_LOAD_T, ref["co2_kg_per_m"], "D", mfc="none", mec=line.get_color(), ms=8,
                        mew=1.4)
        trend_rows.append([cls, (t1.max() - t1.min()) * 100, bool(np.all(np.diff(t2) >= -1e-9)),
                           t2[0] * 100, t2[-1] * 100])
    axes[0][0].set_xlabel("axle load [t]")
    axes[0][0].set_ylabel("thickness [cm]")
    axes[0][0].set_title("(a) optimal thicknesses")
    axes[0][0].legend(fontsize=7, ncol=2)
    axes[0][1].set_xlabel("axle load [t]")
    axes[0][1].set_ylabel("CO2 [kg/m]")
    axes[0][1].set_title("(b) CO2 per metre of track")
    from matplotlib.lines import Line2D

    paper_marker = Line2D([], [], ls="none", marker="D", mfc="none", mec="k", label="paper, Table 5 (17 t)")
    axes[0][1].legend(handles=[*axes[0][1].get_legend_handles_labels()[0], paper_marker], fontsize=8)
    sec.figures.append(rm.figure_from_matplotlib(fig, "fig7_axle_load_study", "Fig. 7 — optimum against axle load",
                                              "Lines: ours; open diamonds: the paper's optimum at 17 t (Table 5). "
                                              "Paper: t1 nearly constant, t2 rising, C25/30 lowest CO2.",
                                              ctx.dpi))
    sec.tables.append(Table("Fig. 7 trends (ours)", ["class", "t1 variation [cm]", "t2 non-decreasing",
                                                     f"t2 at {loads[0]:g} t [cm]", f"t2 at {loads[-1]:g} t [cm]"],
                            trend_rows))

    # Fig. 6
    for ds in maps:
        a = float(ds.axle_load_t)
        fig, axes = rm.new_figure(1, 1, 5.6, 4.4)
        ax = axes[0][0]
        handles = []
        styles = ("-", "--", ":")  # the boundaries often run together: colour and line style per class
        for k, cls in enumerate(pv.PANEL_CLASSES):
            sf = ds.min_sf.sel(panel_class=cls).values
            ls = styles[k % len(styles)]
            ax.contour(ds.t1.values * 100, ds.t2.values * 100, sf.T, levels=[1.0], colors=f"C{k}",
                       linestyles=ls, linewidths=1.6)
            handles.append(Line2D([], [], color=f"C{k}", ls=ls, marker="o", label=f"{cls} (boundary, optimum)"))
            if a in by_load:
                o = by_load[a].sel(panel_class=cls)
                ax.plot(float(o.t1_m) * 100, float(o.t2_m) * 100, "o", color=f"C{k}", ms=7)
            if a == pv.TABLE5_AXLE_LOAD_T:
                ref = pv.TABLE5[cls]
                ax.plot(ref["t1_m"] * 100, ref["t2_m"] * 100, "D", mfc="none", mec=f"C{k}", ms=9, mew=1.5)
        if a == pv.TABLE5_AXLE_LOAD_T:
            handles.append(Line2D([], [], ls="none", marker="D", mfc="none", mec="k", label="paper optimum (Table 5)"))
        ax.set_xlabel("t1 [cm]")
        ax.set_ylabel("t2 [cm]")
        ax.set_title(f"min SF = 1 boundaries, {a:g} t (pass: upper right)")
        ax.legend(handles=handles, fontsize=8)
        sec.figures.append(rm.figure_from_matplotlib(
            fig, f"fig6_pass_fail_{a:g}t", f"Fig. 6 — pass/fail boundary at {a:g} t",
            f"{ds.sizes['t1']} × {ds.sizes['t2']} grid; filled markers: optima (ours)"
            + ("; open diamonds: the paper's optima (Table 5)." if a == pv.TABLE5_AXLE_LOAD_T else "."), ctx.dpi))

    # statements
    co2_17 = {cls: float(t5.sel(panel_class=cls).co2_kg_per_m) for cls in pv.PANEL_CLASSES}
    widths_ok = all(abs(float(t5.sel(panel_class=c).w1_m) - 2.6) < 1e-3 and
                    abs(float(t5.sel(panel_class=c).w2_m) - 3.2) < 1e-3 for c in pv.PANEL_CLASSES)
    lowest_all = all(min(pv.PANEL_CLASSES, key=lambda c, a=a: float(by_load[a].sel(panel_class=c).co2_kg_per_m))
                     == "C25/30" for a in loads)
    st = [
        rm.statement_row("widths converge to their lower bounds 2.6 / 3.2 m", widths_ok),
        rm.statement_row("C25/30 gives the lowest CO2 at 17 t", min(co2_17, key=co2_17.get) == "C25/30",
                      ", ".join(f"{c} {v:.1f}" for c, v in co2_17.items())),
        rm.statement_row("C25/30 lowest CO2 over the whole axle-load range (Fig. 7b)", lowest_all),
        rm.statement_row(f"t1 varies ≤ {pv.FIG7_MAX_T1_VARIATION_M * 100:g} cm over the axle loads (Fig. 7a)",
                      all(r[1] <= pv.FIG7_MAX_T1_VARIATION_M * 100 + 1e-9 for r in trend_rows),
                      ", ".join(f"{r[0]} {r[1]:.2f} cm" for r in trend_rows)),
        rm.statement_row("t2 increases monotonically with the axle load (Fig. 7a)", all(r[2] for r in trend_rows)),
    ]
    sec.tables.append(Table("Paper statements (§5.1)", rm.STATEMENT_COLUMNS, st))
    return sec
