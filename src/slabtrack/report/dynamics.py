"""Report section: wheel–rail contact forces (paper §5.2: Fig. 8, Tables 6–7).

One study run per passage (panel state × speed × track class × realisation) through
``slabtrack.dynamics.passage.run_passage``; runs of one panel state share one modal basis, computed
first by :func:`basis_passage`.  Aggregation (Fig. 8 mean F_max/P0, Tables 6–7 std/mean of the maxima)
is the dynamics area's ``aggregate_contact_study``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from slabtrack import paper as pv
from slabtrack.config import SlabtrackConfig
from slabtrack.dynamics import contact_study as study_api
from slabtrack.dynamics import passage as passage_api
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, Table
from slabtrack.study.tasks import Task

KEY = "dynamics"
TITLE = "Dynamic wheel–rail contact forces"
PAPER_REF = "§5.2, Fig. 8, Tables 6–7"



def _basis_passage(config: SlabtrackConfig, panel_state: str = "uncracked", model: str = "2d") -> str:
    """Build the track and its modal basis once (disk cache ``modal.cache_dir``); returns its key."""
    _, basis = passage_api.track_and_basis(config, panel_state, model)
    return str(basis.meta.get("cache_key", ""))


def _passage(config: SlabtrackConfig, track_class: str, speed: float, seed: int, panel_state: str,
                 model: str, realisation: int = 0) -> dict[str, Any]:
    """One passage reduced to the study row (max/min/std of F/P0 over the evaluation zone)."""
    task = {"track_class": track_class, "speed": speed, "seed": seed, "panel_state": panel_state,
            "model": model, "realisation": realisation}
    p = passage_api.run_passage(config, track_class, speed, seed, panel_state, model, n_chunks=1)
    rec = study_api.contact_study_record(p, task)
    per_wheel = p.summary()["max_contact_force_ratio_per_wheel"]
    out = {k: v for k, v in rec.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
    out["max_ratio_per_wheel"] = np.asarray(per_wheel, dtype=float)
    return out


basis_passage = Task(run=_basis_passage)
task_passage = Task(run=_passage, basis="slabtrack.report.dynamics:basis_passage",
                    basis_options=("panel_state", "model"), uses_seed=True)


def _tasks(ctx: ReportContext) -> list[dict[str, Any]]:
    p = ctx.plan
    return study_api.contact_study_tasks(speeds_kmh=p.speeds_kmh, classes=p.track_classes, panel_states=p.panel_states,
                                  realisations=p.n_realisations, base_seed=p.first_seed, model=p.dynamics_model)


def plan(ctx: ReportContext) -> list:
    runs = []
    for t in _tasks(ctx):
        opts = {"track_class": t["track_class"], "speed": t["speed"], "seed": t["seed"],
                "panel_state": t["panel_state"], "model": t["model"], "realisation": t["realisation"]}
        runs.append(ctx.run("contact", "slabtrack.report.dynamics:task_passage", options=opts))
    return runs


def build(ctx: ReportContext, results: RunResults) -> Section:
    runs = plan(ctx)
    datasets = results.require(runs)
    records = []
    for r, d in zip(runs, datasets, strict=True):
        rec = {k: (d[k].values.item() if d[k].ndim == 0 else None) for k in d.data_vars}
        rec = {k: v for k, v in rec.items() if v is not None}
        rec.update({"model": r.options["model"], "panel_state": r.options["panel_state"],
                    "track_class": r.options["track_class"], "speed_kmh": round(r.options["speed"] * 3.6, 6)})
        records.append(rec)
    study = study_api.aggregate_contact_study(records)
    groups = study.groups()
    sec = Section(KEY, TITLE, PAPER_REF)
    sec.seeds = sorted({int(r.options["seed"]) for r in runs})
    model = ctx.plan.dynamics_model
    n_modes = sorted({int(rec.get("n_modes", 0)) for rec in records})
    sec.notes.append(f"Track model: {model.upper()}; {len(runs)} passages; {ctx.plan.n_realisations} realisations "
                     f"per case (seeds {sec.seeds}); modes below {ctx.config.modal.fmax:g} Hz: {n_modes}.")
    if model == "2d":
        sec.notes.append("Quick mode: the 2D beam track (the paper's predecessor model) replaces the 3D shell "
                         "model; levels are indicative, the trends are what is compared.")

    # Fig. 8 table
    states = [s for s in pv.PANEL_STATES if s in ctx.plan.panel_states]
    speeds = sorted({g["speed_kmh"] for g in groups})
    cols = ["track class"] + [f"{v:g} km/h {pv.PANEL_STATE_LABELS[s]}" for v in speeds for s in states]
    mean = {(g["speed_kmh"], g["panel_state"], g["track_class"]): g for g in groups}
    rows = []
    for cls in ctx.plan.track_classes:
        rows.append([cls] + [mean[(v, s, cls)]["mean_max_ratio"] if (v, s, cls) in mean else float("nan")
                             for v in speeds for s in states])
    sec.tables.append(Table("Fig. 8 — mean of the maximum contact force / static wheel load (ours)", cols, rows,
                            notes=f"The paper gives Fig. 8 only as a plot; compare with the DAF {pv.DAF} line."))

    # Tables 6-7
    for v in speeds:
        paper = pv.SPREAD_TABLES.get(float(round(v)))
        if paper is None:
            continue
        trows = []
        for cls in ctx.plan.track_classes:
            for s in states:
                g = mean.get((v, s, cls))
                if g is None:
                    continue
                ours = g["std_over_mean"]
                ref = paper[cls][pv.PANEL_STATES.index(s)]
                trows.append(rm.comparison_row(f"class {cls}, {pv.PANEL_STATE_LABELS[s]}",
                                            None if math.isnan(ours) else ours, ref, pv.SPREAD_TOL))
        num = "6" if round(v) == 250 else "7"
        sec.tables.append(Table(f"Table {num} — std/mean of the maximum contact force, {v:g} km/h — ours vs paper",
                                ["case", "unit", "ours", "paper", "deviation", "target", "within target"], trows,
                                notes=f"Same definition as the paper: sample std (ddof = 1) of the {ctx.plan.n_realisations} "
                                      "maxima divided by their mean."))

    # figure
    fig, axes = rm.new_figure(1, 1, 6.6, 4.2)
    ax = axes[0][0]
    styles = {"uncracked": "-", "cracked_short": "--", "cracked_long": ":"}
    for s in states:
        for k, v in enumerate(speeds):
            y = [mean[(v, s, c)]["mean_max_ratio"] for c in ctx.plan.track_classes if (v, s, c) in mean]
            ax.plot(ctx.plan.track_classes[:len(y)], y, ls=styles[s], marker="os^"[k % 3], color=f"C{k}",
                    label=f"{v:g} km/h, {pv.PANEL_STATE_LABELS[s]}")
    ax.axhline(pv.DAF, color="k", lw=1)
    ax.text(0.02, pv.DAF + 0.005, "DAF 1.5 (EN 16432-2)", transform=ax.get_yaxis_transform(), fontsize=8)
    ax.set_xlabel("track class")
    ax.set_ylabel("mean max contact force / P0")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    sec.figures.append(rm.figure_from_matplotlib(fig, "fig8_contact_force", "Fig. 8 — maximum contact force ratio",
                                              f"Mean over {ctx.plan.n_realisations} realisations; {model.upper()} track.",
                                              ctx.dpi))

    # statements (verification.md V15–V16, Tables 6–7 trend)
    st = []
    v250 = min(speeds, key=lambda v: abs(v - 250.0))
    ab = [mean[(v250, "uncracked", c)]["mean_max_ratio"] for c in pv.FIG8_DAF_CONSERVATIVE_CLASSES
          if (v250, "uncracked", c) in mean]
    if ab:
        st.append(rm.statement_row(f"DAF 1.5 is conservative for classes A–B at {v250:g} km/h", max(ab) <= pv.DAF,
                                f"max {max(ab):.3f}"))
    worse = [g["mean_max_ratio"] for g in groups if g["track_class"] in ("C", "D", "E")]
    if worse:
        st.append(rm.statement_row("DAF 1.5 is exceeded in at least one case of class C or worse",
                                max(worse) > pv.DAF, f"max {max(worse):.3f}"))
    for s in states:
        for v in speeds:
            y = [mean[(v, s, c)]["mean_max_ratio"] for c in ctx.plan.track_classes if (v, s, c) in mean]
            if len(y) > 1:
                st.append(rm.statement_row(f"max force rises with the track class ({v:g} km/h, {pv.PANEL_STATE_LABELS[s]})",
                                        bool(np.all(np.diff(y) > 0)), " → ".join(f"{x:.3f}" for x in y)))
    if len(speeds) > 1:
        faster = all(mean[(speeds[-1], s, c)]["mean_max_ratio"] >= mean[(speeds[0], s, c)]["mean_max_ratio"]
                     for s in states for c in ctx.plan.track_classes
                     if (speeds[-1], s, c) in mean and (speeds[0], s, c) in mean)
        st.append(rm.statement_row(f"max force higher at {speeds[-1]:g} than at {speeds[0]:g} km/h (all cases)", faster))
    if len(states) > 1 and "uncracked" in states:
        diffs = [abs(mean[(v, s, c)]["mean_max_ratio"] / mean[(v, "uncracked", c)]["mean_max_ratio"] - 1)
                 for s in states if s != "uncracked" for v in speeds for c in ctx.plan.track_classes
                 if (v, s, c) in mean and (v, "uncracked", c) in mean]
        st.append(rm.statement_row("cracking changes the max force by only a few per cent", max(diffs) < 0.05,
                                f"largest change {max(diffs) * 100:.1f} %"))
    sp = [mean[(v250, "uncracked", c)]["std_over_mean"] for c in ctx.plan.track_classes if (v250, "uncracked", c) in mean]
    if len(sp) > 1 and not any(math.isnan(x) for x in sp):
        st.append(rm.statement_row(f"the spread rises with the track class ({v250:g} km/h, uncracked)",
                                sp[-1] > sp[0], " → ".join(f"{x:.3f}" for x in sp)))
    sec.tables.append(Table("Paper statements (§5.2, Fig. 8, Tables 6–7)", rm.STATEMENT_COLUMNS, st))
    return sec
