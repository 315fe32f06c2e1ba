"""Report section: dynamic thickness study and CO2 saving (paper §5.2 Fig. 12, §6).

One run per (panel thickness, bed modulus) of ``[stress]`` through
``slabtrack.stress.thickness.thickness_point`` (one modal basis each, cached on disk); the study is
assembled by the stress area's ``assemble_study``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from slabtrack import paper as pv
from slabtrack.config import SlabtrackConfig
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, Table
from slabtrack.stress import thickness as thickness_api
from slabtrack.study.tasks import Task

KEY = "thickness"
TITLE = "Thickness study: crack-free panel thickness and CO2 saving"
PAPER_REF = "§5.2, Fig. 12, §6"


def _point(config: SlabtrackConfig, t1: float, k_f: float) -> dict[str, Any]:
    """One Fig. 12 point: maxima of one passage for panel thickness t1 on bed modulus k_f."""
    return thickness_api.thickness_point(config, t1, k_f)


task_point = Task(run=_point, uses_seed=True)


def plan(ctx: ReportContext) -> list:
    cfg = ctx.stress_config()
    sc = cfg.stress
    return [ctx.run("thickness", "slabtrack.report.thickness:task_point", base=cfg,
                    options={"t1": float(t), "k_f": float(k)}) for k in sc.bed_moduli for t in sc.thicknesses]


def build(ctx: ReportContext, results: RunResults) -> Section:
    runs = plan(ctx)
    data = results.require(runs)
    records = [{k: float(d[k]) for k in d.data_vars if d[k].ndim == 0} for d in data]
    cfg = ctx.stress_config()
    study = thickness_api.assemble_study(cfg, records)
    sec = Section(KEY, TITLE, PAPER_REF)
    sec.seeds = [int(ctx.config.simulation.seed)]
    sc = cfg.stress
    sec.notes.append(f"One passage per point: class {sc.study_track_class}, "
                     f"{cfg.simulation.speed * 3.6:g} km/h, seed {cfg.simulation.seed}, "
                     f"shell size {study.element_size_m or cfg.track.mesh.element_size:g} m, "
                     f"{cfg.track.layout.n_seats} rail seats, modes below {cfg.modal.fmax:g} Hz, "
                     f"t2 = {cfg.design.t2:g} m; bed moduli {', '.join(f'{k / 1e6:g}' for k in sc.bed_moduli)} MN/m³.")
    rows = []
    for j, t in enumerate(study.thicknesses):
        rows.append([t * 100, study.f_ctm_fl[j] / 1e6] + [study.sigma1[i, j] / 1e6 for i in range(study.bed_moduli.size)])
    sec.tables.append(Table("Fig. 12 — max principal stress vs panel thickness (ours)",
                            ["t1 [cm]", "f_ctm,fl [MPa]"] + [f"σ_I, k_f = {k / 1e6:g} MN/m³ [MPa]"
                                                              for k in study.bed_moduli], rows))
    t_init = study.crack_initiation_t1_m
    comp = [
        rm.comparison_row("crack-initiation thickness (interpolated)", t_init, pv.FIG12_CRACK_THICKNESS_M,
                       pv.FIG12_TOL, "cm", 100),
        rm.comparison_row("smallest crack-free thickness of the grid", study.crack_free_min_t1_m,
                       pv.FIG12_CRACK_THICKNESS_M, pv.FIG12_TOL, "cm", 100),
        rm.comparison_row(f"CO2 saving {study.t1_static * 100:g} cm → crack-free thickness",
                       study.co2_reduction_fraction, pv.CO2_SAVING_FRACTION, pv.CO2_SAVING_TOL, "%", 100),
        rm.comparison_row(f"CO2 saving {study.t1_static * 100:g} cm → crack initiation",
                       study.co2_reduction_fraction_initiation, pv.CO2_SAVING_FRACTION, pv.CO2_SAVING_TOL, "%", 100),
    ]
    co2_10 = thickness_api.co2_per_m(cfg, 0.10)
    eq1 = 1.0 - co2_10 / study.co2_static
    comp.append(rm.comparison_row("Eq. 1 check: CO2 saving 19 → 10 cm", eq1, pv.CO2_SAVING_EQ1_FRACTION,
                               pv.Tol(abs=0.001, label="±0.1 point"), "%", 100))
    sec.tables.append(Table("Fig. 12 and §6 — ours vs paper", rm.COMPARISON_COLUMNS, comp,
                            notes="Paper: cracks for t1 ≤ 10 cm; 19 → 10 cm saves 35 % of the concrete CO2 "
                                  "(Eq. 1 gives 33.4 %, docs/verification.md T9)."))
    fig, axes = rm.new_figure(1, 1, 6.0, 4.2)
    ax = axes[0][0]
    for i, k in enumerate(study.bed_moduli):
        ax.plot(study.thicknesses * 100, study.sigma1[i] / 1e6, "o-", label=f"k_f = {k / 1e6:g} MN/m³")
    ax.plot(study.thicknesses * 100, study.f_ctm_fl / 1e6, "k-", lw=2, label="f_ctm,fl (Eq. 24)")
    if t_init is not None:
        ax.axvline(t_init * 100, color="r", ls="--", lw=1, label=f"crack initiation {t_init * 100:.1f} cm")
    ax.axvline(pv.FIG12_CRACK_THICKNESS_M * 100, color="grey", ls=":", lw=1, label="paper: 10 cm")
    ax.set_xlabel("panel thickness t1 [cm]")
    ax.set_ylabel("max principal stress [MPa]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    sec.figures.append(rm.figure_from_matplotlib(fig, "fig12_thickness", "Fig. 12 — max principal stress vs thickness",
                                              "Ours; the panel cracks where σ_I ≥ f_ctm,fl.", ctx.dpi))
    if study.bed_moduli.size > 1:
        spread = np.nanmax(study.sigma1, axis=0) / np.nanmin(study.sigma1, axis=0) - 1
        sec.notes.append(f"Bed-modulus effect on σ_I: at most {np.nanmax(spread) * 100:.0f} % between the moduli "
                         "(paper: small).")
    return sec
