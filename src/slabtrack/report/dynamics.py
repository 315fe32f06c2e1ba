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
from slabtrack import statistics as stats
from slabtrack.config import SlabtrackConfig
from slabtrack.dynamics import contact_study as study_api
from slabtrack.dynamics import passage as passage_api
from slabtrack.report import model as rm
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import (
    Section,
    Table,
)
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


def _large_tasks(ctx: ReportContext) -> list[dict[str, Any]]:
    """The large-sample runs: every cell on the 2D model, and class C at every speed (uncracked) on
    the 3D model, with seeds first_seed, first_seed + 1, … (the 5-realisation seeds come first)."""
    ds = study_api
    p = ctx.plan
    out = []
    if p.large_sample_realisations_2d > 0:
        out += ds.contact_study_tasks(speeds_kmh=p.speeds_kmh, classes=p.track_classes, panel_states=p.panel_states,
                                      realisations=p.large_sample_realisations_2d, base_seed=p.first_seed, model="2d")
    if p.large_sample_realisations_3d > 0 and "C" in p.track_classes:
        out += ds.contact_study_tasks(speeds_kmh=p.speeds_kmh, classes=["C"], panel_states=["uncracked"],
                                      realisations=p.large_sample_realisations_3d, base_seed=p.first_seed, model="3d")
    return out


def _run(ctx: ReportContext, t: dict[str, Any]):
    opts = {"track_class": t["track_class"], "speed": t["speed"], "seed": t["seed"],
            "panel_state": t["panel_state"], "model": t["model"], "realisation": t["realisation"]}
    return ctx.run("contact", "slabtrack.report.dynamics:task_passage", options=opts)


def plan(ctx: ReportContext) -> list:
    runs = [_run(ctx, t) for t in _tasks(ctx)]
    names = {r.name for r in runs}
    for t in _large_tasks(ctx):  # the runs shared with the 5-realisation set are not repeated
        r = _run(ctx, t)
        if r.name not in names:
            names.add(r.name)
            runs.append(r)
    return runs


def _records(runs, datasets) -> list[dict[str, Any]]:
    records = []
    for r, d in zip(runs, datasets, strict=True):
        rec = {k: (d[k].values.item() if d[k].ndim == 0 else None) for k in d.data_vars}
        rec = {k: v for k, v in rec.items() if v is not None}
        rec.update({"model": r.options["model"], "panel_state": r.options["panel_state"],
                    "track_class": r.options["track_class"], "speed_kmh": round(r.options["speed"] * 3.6, 6),
                    "seed": int(r.options["seed"])})
        records.append(rec)
    return records


def _spread_rows(v: float, states, classes, small: dict, large: dict, paper: dict, model: str,
                 n_small: int) -> tuple[list[list[Any]], dict[str, int]]:
    """Per cell: ours (n realisations) with its 90 % interval, the large-sample value, the paper's,
    ratio ours/paper, the 90 % range of the ratio of two independent n-realisation estimates of our own
    process (from the large sample of the cell, else the Gumbel pivot) and whether the ratio is inside."""
    rows, count = [], {"cells": 0, "inside_range": 0}
    reasons: dict[int, str] = {}
    for cls in classes:
        for s in states:
            g = small.get((v, s, cls))
            if g is None or math.isnan(g["std_over_mean"]):
                continue
            ref = paper[cls][pv.PANEL_STATES.index(s)]
            big = large.get((model, v, s, cls)) or large.get(("2d", v, s, cls))
            if big is not None and big["n"] >= 2 * n_small:
                lo, hi = stats.ratio_range_from_sample(big["values"], n=n_small)
                src = f"{big['model'].upper()} large sample"
                big_txt = f"{big['std_over_mean']:.4f} ({big['model'].upper()}, n = {big['n']})"
            else:
                lo, hi = stats.ratio_of_two_estimates_range(n_small)
                src, big_txt = "Gumbel pivot", "n/a"
            ratio = g["std_over_mean"] / ref
            ci = g["std_over_mean_ci90"]
            inside = lo <= ratio <= hi
            count["cells"] += 1
            count["inside_range"] += int(inside)
            if not inside:
                reasons[len(rows)] = (f"ours/paper = {ratio:.2f} lies outside {lo:.2f}–{hi:.2f}, more than the "
                                      f"sampling of {n_small} realisations explains (docs/dynamics.md, Sampling "
                                      "intervals; a table is one draw)")
            rows.append([f"class {cls}, {pv.PANEL_STATE_LABELS[s]}", g["std_over_mean"], f"{ci[0]:.4f}–{ci[1]:.4f}",
                         big_txt, ref, ratio, f"{lo:.2f}–{hi:.2f} ({src})", "yes" if inside else "NO"])
    return rows, count, reasons


SPREAD_COLUMNS = ["case", "ours", "ours 90 % interval", "ours, large sample", "paper", "ours/paper",
                  "target: 90 % range of ours/paper", "within target"]


def build(ctx: ReportContext, results: RunResults) -> Section:
    ds_mod = study_api
    runs = plan(ctx)
    all_records = _records(runs, results.require(runs))
    seeds5 = set(ctx.plan.seeds)
    model = ctx.plan.dynamics_model
    records = [r for r in all_records if r["model"] == model and r["seed"] in seeds5]
    study = ds_mod.aggregate_contact_study(records)
    groups = study.groups()
    large = _large_samples(all_records, ctx.plan.n_realisations)
    sec = Section(KEY, TITLE, PAPER_REF)
    sec.seeds = sorted({int(r["seed"]) for r in records})
    n_modes = sorted({int(rec.get("n_modes", 0)) for rec in records})
    sec.notes.append(f"Track model: {model.upper()}; {len(runs)} passages; {ctx.plan.n_realisations} realisations "
                     f"per case (seeds {', '.join(map(str, sec.seeds))}); modes below {ctx.config.modal.fmax:g} Hz: "
                     f"{', '.join(map(str, n_modes))}.")
    if model == "2d":
        sec.notes.append("Quick mode: the 2D beam track (the paper's predecessor model) replaces the 3D shell "
                         "model; levels are indicative, the trends are what is compared.")

    states = [s for s in pv.PANEL_STATES if s in ctx.plan.panel_states]
    speeds = sorted({g["speed_kmh"] for g in groups})
    mean = {(g["speed_kmh"], g["panel_state"], g["track_class"]): g for g in groups}
    _fig8_tables(ctx, sec, states, speeds, mean, large, model)
    _spread_tables(ctx, sec, states, speeds, mean, large, model)
    _fig8_figure(ctx, sec, states, speeds, mean, model)
    sec.tables.append(Table("Paper statements (§5.2, Fig. 8, Tables 6–7)", rm.STATEMENT_COLUMNS,
                            _statements(ctx, groups, states, speeds, mean)))
    return sec


def _large_samples(all_records: list[dict[str, Any]], n_small: int) -> dict[tuple, dict[str, Any]]:
    """The large sample of each cell: all its runs on one model (the 5-realisation seeds included)."""
    large: dict[tuple, dict[str, Any]] = {}
    for g in study_api.aggregate_contact_study(all_records).groups():
        key = (g["model"], g["speed_kmh"], g["panel_state"], g["track_class"])
        if g["n"] > n_small:
            large[key] = {**g, "values": [r["max_ratio"] for r in all_records
                                          if (r["model"], r["speed_kmh"], r["panel_state"], r["track_class"]) == key]}
    return large


def _fig8_tables(ctx: ReportContext, sec: Section, states, speeds, mean, large, model: str) -> None:
    """Fig. 8 as a table (mean maxima), and their 90 % intervals with the large-sample mean beside."""
    cols = ["track class"] + [f"{v:g} km/h {pv.PANEL_STATE_LABELS[s]}" for v in speeds for s in states]
    rows = []
    for cls in ctx.plan.track_classes:
        rows.append([cls] + [mean[(v, s, cls)]["mean_max_ratio"] if (v, s, cls) in mean else float("nan")
                             for v in speeds for s in states])
    sec.tables.append(Table("Fig. 8 — mean of the maximum contact force / static wheel load (ours)", cols, rows,
                            notes=f"The paper gives Fig. 8 only as a plot; compare with the DAF {pv.DAF} line."))

    if large:
        sizes = sorted({(k[0], g["n"]) for k, g in large.items()})
        sec.notes.append("Large-sample column: " + ", ".join(f"{m.upper()} n = {n}" for m, n in sizes)
                         + " realisations per cell, seeds from the first one on (the same seeds in every cell).")
    # Fig. 8 intervals (90 %, slabtrack.statistics)
    ci_rows = []
    for cls in ctx.plan.track_classes:
        row = [cls]
        for v in speeds:
            for s in states:
                g = mean.get((v, s, cls))
                if g is None:
                    row.append("n/a")
                    continue
                lo, hi = g["mean_max_ratio_ci90"]
                big = large.get((model, v, s, cls)) or large.get(("2d", v, s, cls))
                row.append(f"{lo:.3f}–{hi:.3f}" + (f"; {big['mean_max_ratio']:.3f} ({big['model'].upper()}, "
                                                   f"n = {big['n']})" if big else ""))
        ci_rows.append(row)
    sec.tables.append(Table("Fig. 8 — 90 % interval of the mean maximum contact force / P0 (ours; large-sample "
                            "mean beside)", cols, ci_rows,
                            notes=f"Interval for {ctx.plan.n_realisations} realisations from the Gumbel pivot "
                                  "(docs/dynamics.md, 'Sampling intervals')."))



def _spread_tables(ctx: ReportContext, sec: Section, states, speeds, mean, large, model: str) -> None:
    """Tables 6–7: std/mean of the maxima per cell against the paper, with the per-cell criterion."""
    for v in speeds:
        paper = pv.SPREAD_TABLES.get(float(round(v)))
        if paper is None:
            continue
        trows, count, reasons = _spread_rows(v, states, ctx.plan.track_classes, mean, large, paper, model,
                                    ctx.plan.n_realisations)
        num = "6" if round(v) == 250 else "7"
        sec.tables.append(Table(
            f"Table {num} — std/mean of the maximum contact force, {v:g} km/h — ours vs paper", SPREAD_COLUMNS, trows,
            notes=f"Sample std (ddof = 1) of the {ctx.plan.n_realisations} maxima over their mean, as the paper. "
                  f"Target ({pv.SPREAD_CRITERION}): the paper's values are themselves 5-realisation estimates, so "
                  "a cell agrees when ours/paper lies inside the 90 % range of the ratio of two independent "
                  f"5-realisation estimates of our own process. {count['inside_range']} of {count['cells']} "
                  "cells within target.", reasons=reasons))
        ctx.extra[f"table{num}_cells_inside_range"] = [count["inside_range"], count["cells"]]
        _joint_draw_note(sec, v, num, paper, large, model, ctx.plan.n_realisations)


def _joint_draw_note(sec: Section, v: float, num: str, paper: dict, large: dict, model: str, n_small: int) -> None:
    """The paper used the same realisations in every cell (§5.2: only their magnitude changes with the
    class), so its table is one joint draw; where our own model has a large sample of the class C
    uncracked cell, say where the paper's value of that cell falls among our n-realisation estimates."""
    big = large.get((model, v, "uncracked", "C"))
    if big is None or big["n"] <= n_small or "C" not in paper:
        return
    ref = paper["C"][pv.PANEL_STATES.index("uncracked")]
    q = stats.estimate_percentile_from_sample(big["values"], ref, n=n_small)
    sec.notes.append(
        f"Table {num} as one draw: the paper used the same {n_small} realisations in every cell, scaled per class "
        f"(§5.2), so its cells move together and a table-wide excess or deficit is one sampling event, not "
        f"{len(paper) * len(pv.PANEL_STATES)} independent ones. Among {n_small}-realisation estimates of our own "
        f"process ({model.upper()} large sample of class C, uncracked, n = {big['n']}, population "
        f"{big['std_over_mean']:.4f}), the paper's {ref:g} lies at the {100 * q:.0f}th percentile.")



def _fig8_figure(ctx: ReportContext, sec: Section, states, speeds, mean, model: str) -> None:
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



def _statements(ctx: ReportContext, groups, states, speeds, mean) -> list:
    """The paper's statements on Fig. 8 and Tables 6–7 (docs/verification.md V15–V16), checked on ours."""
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
    return st
