"""Report section: stress fields in the concrete panel (paper §5.2: Figs 9–11, Table 8).

One run per realisation (class C, 250 km/h, uncracked, the config's design) through
``slabtrack.stress.analysis.stress_analysis`` on the 3D model; the runs share one modal basis with
the per-mode stress resultants, computed first by :func:`basis_stress`.  The largest panel moment is
handed to the RC section (its moment input).
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from slabtrack import paper as pv
from slabtrack import statistics as stats
from slabtrack.codes import ec2
from slabtrack.config import SlabtrackConfig
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, Table
from slabtrack.stress import analysis as stress_api
from slabtrack.stress.maps import MapGeometry, stacked_map_figure
from slabtrack.study.tasks import Task

KEY = "stress"
TITLE = "Stresses in the concrete panel"
PAPER_REF = "§5.2, Figs 9–11, Table 8"

SPEED_KMH = 250.0
TRACK_CLASS = "C"
QUANTITIES = (
    ("max_moment_longitudinal_Nm_per_m", "max_Mxx", "Fig. 9 — max longitudinal bending moment", "kNm/m", 1e-3,
     pv.FIG9_MAX_MOMENT_LONGITUDINAL_NM_PER_M, "moment_longitudinal"),
    ("max_moment_lateral_Nm_per_m", "max_Myy", "Fig. 10 — max lateral bending moment", "kNm/m", 1e-3,
     pv.FIG10_MAX_MOMENT_LATERAL_NM_PER_M, "moment_lateral"),
    ("max_principal_stress_Pa", "max_sigma1", "Fig. 11 — max principal stress", "MPa", 1e-6,
     pv.FIG11_MAX_PRINCIPAL_STRESS_PA, "principal_stress"),
)


def _basis_stress(config: SlabtrackConfig, panel_state: str = "uncracked") -> str:
    """Track, shell recovery and modal basis with per-mode resultants, once per design (disk cache)."""
    _, _, basis = stress_api.stress_setup(config, panel_state)
    return str(basis.meta.get("cache_key", ""))


def _stress(config: SlabtrackConfig, seed: int, track_class: str = TRACK_CLASS, speed_kmh: float = SPEED_KMH,
                panel_state: str = "uncracked") -> xr.Dataset:
    """Per-point maxima of one passage (no VTK frames) plus the summary scalars as 0-d variables."""
    f = stress_api.stress_analysis(config, track_class=track_class, speed=speed_kmh / 3.6, seed=int(seed),
                               panel_state=panel_state, frames=0)
    ds = f.to_dataset()  # the summary scalars are 0-d variables of it (io.results.summary_variables)
    ds.attrs["stress_summary_json"] = json.dumps(f.summary(), default=str)
    ds.attrs.pop("meta_json", None)
    return ds


basis_stress = Task(run=_basis_stress)
task_stress = Task(run=_stress, basis="slabtrack.report.stress:basis_stress", basis_options=("panel_state",),
                   uses_seed=True)


def plan(ctx: ReportContext) -> list:
    cfg = ctx.stress_config()
    n = cfg.stress.realisations
    return [ctx.run("stress", "slabtrack.report.stress:task_stress", base=cfg,
                    options={"seed": ctx.plan.first_seed + i, "track_class": TRACK_CLASS, "speed_kmh": SPEED_KMH,
                             "panel_state": "uncracked"}) for i in range(n)]


def build(ctx: ReportContext, results: RunResults) -> Section:
    runs = plan(ctx)
    data = results.require(runs)
    sec = Section(KEY, TITLE, PAPER_REF)
    sec.seeds = [int(r.options["seed"]) for r in runs]
    cfg = ctx.stress_config()
    first = data[0]
    sec.notes.append(
        f"{cfg.design.panel_class}, t1 = {cfg.design.t1:g} m, t2 = {cfg.design.t2:g} m, class {TRACK_CLASS}, "
        f"{SPEED_KMH:g} km/h, uncracked; 3D model with {cfg.track.mesh.element_size:g} m shells, "
        f"{cfg.track.layout.n_seats} rail seats, modes below {cfg.modal.fmax:g} Hz; Figs 9–11 from realisation 1 "
        f"(seed {sec.seeds[0]}).")

    rows = []
    for key, _, title, unit, scale, paper, _ in QUANTITIES:
        rows.append(rm.comparison_row(title.split(" — ")[1] + f" ({title.split(' — ')[0]})",
                                   float(first[key]), paper, pv.STRESS_TOL, unit, scale))
    sec.tables.append(Table("Figs 9–11 — maxima, ours vs paper", rm.COMPARISON_COLUMNS, rows,
                            notes="Reproduction target (docs/verification.md, Reproduction targets): ±25 % "
                                  "(docs/verification.md T1–T3 give ±15 %)."))

    # Table 8, and the mean maxima of Figs 9-11, with their 90 % sampling intervals
    if len(data) >= 2:
        lo_r, hi_r = stats.ratio_of_two_estimates_range(len(data))
        t8, means, why = [], [], {}
        for key, _, title, unit, scale, paper_max, t8key in QUANTITIES:
            v = np.array([float(d[key]) for d in data])
            cv = stats.std_over_mean(v)
            c_lo, c_hi = stats.std_over_mean_interval(v)
            ratio = cv / pv.TABLE8[t8key]
            if not lo_r <= ratio <= hi_r:
                why[len(t8)] = (f"ours/paper = {ratio:.2f} lies outside {lo_r:.2f}–{hi_r:.2f}, more than the "
                                f"sampling of {len(data)} realisations explains (docs/stress.md, Status of the paper "
                                "targets)")
            t8.append([title.split(" — ")[1], cv, f"{c_lo:.4f}–{c_hi:.4f}", pv.TABLE8[t8key], ratio,
                       f"{lo_r:.2f}–{hi_r:.2f} (Gumbel pivot)", "yes" if lo_r <= ratio <= hi_r else "NO"])
            m_lo, m_hi = stats.mean_interval(v)
            means.append([title, unit, float(v.mean()) * scale, f"{m_lo * scale:.3f}–{m_hi * scale:.3f}",
                          paper_max * scale])
        sec.tables.append(Table(
            f"Table 8 — std/mean over {len(data)} realisations, ours vs paper",
            ["quantity", "ours", "ours 90 % interval", "paper", "ours/paper",
             "target: 90 % range of ours/paper", "within target"], t8,
            notes=f"Sample std (ddof = 1) / mean, as Tables 6–7; target: {pv.SPREAD_CRITERION}. No large stress "
                  "sample is run (3D, expensive): the range is the Gumbel pivot's (docs/dynamics.md, 'Sampling "
                  "intervals'), which the contact-force large samples reproduce.", reasons=why))
        sec.tables.append(Table(f"Figs 9–11 — mean of the maxima over {len(data)} realisations with its 90 % "
                                "interval (the paper's values are one realisation)",
                                ["quantity", "unit", "ours, mean", "ours 90 % interval", "paper (one realisation)"],
                                means))
    per = [[int(r.options["seed"])] + [float(d[k]) * s for k, _, _, _, s, _, _ in QUANTITIES]
           for r, d in zip(runs, data, strict=True)]
    sec.tables.append(Table("Maxima per realisation (ours)", ["seed", "M_xx [kNm/m]", "M_yy [kNm/m]", "σ_I [MPa]"],
                            per))

    # maps (Figs 9-11)
    geom = MapGeometry(
        xy=np.column_stack([first["x"].values, first["y"].values]),
        cells=first["cells"].values if "cells" in first else None,
        point_panel=first["panel_id"].values,
        seat_x=first["seat_x"].values if "seat_x" in first else None,
        rail_y=first["rail_y"].values if "rail_y" in first else None,
    )
    fig = stacked_map_figure(geom, {var: first[var].values for _, var, *_ in QUANTITIES})
    for ax, (key, _, _, unit, scale, paper, _) in zip(fig.axes, QUANTITIES, strict=False):  # the map axes come first
        ax.text(0.005, 0.985, f"max: ours {float(first[key]) * scale:.3g}, paper {paper * scale:.3g} {unit}",
                transform=ax.transAxes, ha="left", va="top", fontsize=8,
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.5", "alpha": 0.9})
    sec.figures.append(rm.figure_from_matplotlib(
        fig, "fig9_11_stress_maps", "Figs 9–11 — maxima over the passage",
        "Filled contours (viridis) on the panel shells of the shell zone, realisation 1 (ours); black outlines: "
        "panels (joints between them), dashed: rails, squares: rail seats, star: the maximum. Paper maxima "
        f"(Figs 9–11): M_xx {pv.FIG9_MAX_MOMENT_LONGITUDINAL_NM_PER_M / 1e3:g} kNm/m, M_yy "
        f"{pv.FIG10_MAX_MOMENT_LATERAL_NM_PER_M / 1e3:g} kNm/m, σ_I {pv.FIG11_MAX_PRINCIPAL_STRESS_PA / 1e6:g} MPa; "
        "ours beside them in the table above.", ctx.dpi))

    # statements
    mxx, myy = float(first["max_moment_longitudinal_Nm_per_m"]), float(first["max_moment_lateral_Nm_per_m"])
    st = [rm.statement_row("the lateral moment is the largest (M_yy > M_xx)", myy > mxx,
                        f"{myy / 1e3:.2f} vs {mxx / 1e3:.2f} kNm/m")]
    summ = json.loads(first.attrs.get("stress_summary_json", "{}"))
    seat = cfg.track.layout.seat_spacing
    for key, _, title, *_ in QUANTITIES:
        d = summ.get(key.replace("max_", "distance_to_rail_seat_", 1).rsplit("_", 1)[0] + "_m")
        if d is not None:
            st.append(rm.statement_row(f"{title.split(' — ')[1]} located under a rail seat",
                                    bool(d[0] <= 0.25 * seat and d[1] <= 0.3),
                                    f"distance to the nearest seat dx = {d[0]:.3f} m, dy = {d[1]:.3f} m"))
    fl = ec2.f_ctm_fl
    f_fl = float(fl(cfg.materials.concrete_class(cfg.design.panel_class).f_ctm, cfg.design.t1))
    s1 = float(first["max_principal_stress_Pa"])
    st.append(rm.statement_row("max principal stress well below f_ctm,fl (no crack initiation)", s1 < f_fl,
                            f"{s1 / 1e6:.2f} MPa vs f_ctm,fl = {f_fl / 1e6:.2f} MPa"))
    sec.tables.append(Table("Paper statements (§5.2, Figs 9–11)", rm.STATEMENT_COLUMNS, st))
    ctx.extra["moment_lateral_max_Nm_per_m"] = max(mxx, myy)
    return sec
