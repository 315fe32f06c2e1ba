"""The design report (``design.html`` / ``design.md`` of ``slabtrack design``) and the reproduction's
section "beyond the paper: dynamic design" (static vs dynamic optimum, paper §6 outlook).

The reproduction section runs the design search itself (its evaluations are adaptive, so they cannot be
planned up front) for the configured panel class only, into ``DIR/design`` (resumable).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from slabtrack.design.point import DEMAND_QUANTITY, PLAIN
from slabtrack.io.atomic import write_atomic, write_text_atomic
from slabtrack.report.model import Section, Table
from slabtrack.report.render import to_html, to_markdown

KEY = "design"
TITLE = "Beyond the paper: dynamic design"
PAPER_REF = "§6 (designing with the dynamic model), Eq. 1, Figs. 6 and 12"


def _cm(v: float | None) -> Any:
    return "n/a" if v is None else v * 100


def design_section(result, *, key: str = KEY, title: str = TITLE, dpi: int = 110) -> Section:
    """Tables and figures of a :class:`slabtrack.design.DesignResult`."""
    m = result.meta
    sec = Section(key, title, PAPER_REF)
    sec.seeds = list(m.get("seeds", []))
    sec.notes.append(
        f"Constraints: {', '.join(m['constraints'])}; always: reinforcement fits (covers, two layers each way top "
        f"and bottom, clear spacing) and meets the EC2 minimum steel. static.panel_min_thickness "
        f"{'applies (static constraint chosen)' if m['panel_min_thickness_applies'] else 'does not apply (no static constraint)'}. "
        f"Model: {m['mode']}. Characteristic value = mean + k·std over N = {m['realisations']} realisations, "
        f"k = {m['fractile_factor_k']:.3g}; track classes {', '.join(map(str, m['track_classes']))}, speeds "
        f"{', '.join(f'{v:g}' for v in m['speeds_kmh'])} km/h, "
        f"bed moduli {', '.join(f'{k / 1e6:g}' for k in m['bed_moduli_N_per_m3'])} MN/m³; curling stress "
        f"{'added' if m['temperature'] else 'not added'}; γ_ct = {m['gamma_ct']:g}. Margins are 1 − demand/capacity "
        f"(≥ 0 where satisfied). CO2 = cement CO2 of panel and roadbed (Eq. 1) + reinforcement steel.")
    rows = []
    for c in result.classes:
        s = c.summary()
        dyn = s["dynamic_only"] or {}
        rows.append([c.panel_class, "yes" if s["feasible"] else "NO", _cm(s["t1_m"]), _cm(s["t2_m"]),
                     "n/a" if s["bar_diameter_m"] is None else f"φ{s['bar_diameter_m'] * 1000:.0f}/{s['bar_spacing_m'] * 1000:.0f}",
                     s["co2_concrete_kg_per_m"] if s["co2_concrete_kg_per_m"] is not None else "n/a",
                     s["co2_steel_kg_per_m"] if s["co2_steel_kg_per_m"] is not None else "n/a",
                     s["co2_total_kg_per_m"] if s["co2_total_kg_per_m"] is not None else "n/a",
                     s["governing"] or "n/a",
                     _cm(c.static.t1), _cm(c.static.t2),
                     c.static.co2_total if c.static.co2_total is not None else "n/a",
                     "n/a" if s["co2_saving_vs_static_fraction"] is None else f"{s['co2_saving_vs_static_fraction'] * 100:.1f} %",
                     _cm(dyn.get("t1_m")), dyn.get("co2_total_kg_per_m", "n/a"), s["n_evaluations"]])
    sec.tables.append(Table(
        "Optimum per concrete class, beside the static-standard optimum and the dynamic-only optimum",
        ["class", "feasible", "t1 [cm]", "t2 [cm]", "mesh [mm]", "CO2 concrete [kg/m]", "CO2 steel [kg/m]",
         "CO2 total [kg/m]", "governing", "static t1 [cm]", "static t2 [cm]", "static CO2 [kg/m]",
         "saving vs static", "dynamic-only t1 [cm]", "dynamic-only CO2 [kg/m]", "evaluations"], rows,
        notes="Static optimum: static.optimise (paper Eqs. 1–3) with its EC2 minimum steel; widths at their lower "
              "bounds 2.6 / 3.2 m. Dynamic-only: the same search without the static constraint."))
    names = sorted({k for c in result.classes for k in (c.summary()["margins"] or {})})
    mrows = []
    for c in result.classes:
        s = c.summary()
        mrows.append([c.panel_class, "optimum" if s["feasible"] else "least violated"]
                     + [s["margins"].get(n, "n/a") for n in names])
        if c.verification is not None:
            mrows.append([c.panel_class, "re-evaluated on the reference model"]
                         + [c.verification.margins.get(n, "n/a") for n in names])
        b = c.best
        if b is not None and "margin_f_ctk_005" in b.info:
            mrows.append([c.panel_class, "dynamic stress vs f_ctk,0.05,fl (information)"]
                         + [b.info["margin_f_ctk_005"] if n == "dynamic_uncracked" else "" for n in names])
    sec.tables.append(Table("Margins of every constraint (1 − demand/capacity)", ["class", "design"] + names, mrows))
    rc_table = _rc_iterations_table(result)
    if rc_table is not None:
        sec.tables.append(rc_table)
    qrows = [[c.panel_class, _cm(c.quick_best.t1), _cm(c.quick_best.t2), c.quick_best.co2_total,
              "n/a" if c.verification is None else ("yes" if c.verification.feasible else "NO"),
              _cm(None if c.best is None else c.best.t1), "n/a" if c.best is None else c.best.co2_total,
              sum(p.dynamic_evaluated for p in c.reference.trials)]
             for c in result.classes if c.reference is not None and c.quick_best is not None]
    if qrows:
        sec.tables.append(Table(
            "Full design: the quick-model optimum refined on the reference model (same t2)",
            ["class", "quick t1 [cm]", "t2 [cm]", "quick CO2 [kg/m]", "quick optimum feasible on the reference model",
             "reference t1 [cm]", "reference CO2 [kg/m]", "reference evaluations"], qrows,
            notes="The search runs on the quick model (dynamic_design.quick_overrides); the critical t1 at the "
                  "optimum t2 is then bracketed again on the reference model ([track] mesh) from the quick t1."))
    sec.figures.append(_figure(result.plot_region, "design_region", "Feasible region in the (t1, t2) plane",
                               "Static boundary (smallest statically feasible t2 for each t1, Fig. 6), the dynamic "
                               "boundary t1*(t2) found by the search, evaluated designs (o feasible, x not) and "
                               "the optima.", dpi))
    srows = [[c.panel_class, r["kind"], r["value"] / 1e6 if r["kind"] == "bed_modulus" else r["value"],
              _cm(r["t2_m"]), _cm(r["t1_m"]), r["co2_total_kg_per_m"] if r["co2_total_kg_per_m"] is not None else "n/a",
              r["governing"] or "n/a"] for c in result.classes for r in c.sensitivity]
    if srows:
        sec.tables.append(Table("Sensitivity: optimum t1 and CO2 at the optimum t2, one bed modulus [MN/m³] or "
                                "speed [km/h] at a time", ["class", "varied", "value", "t2 [cm]", "t1 [cm]",
                                                           "CO2 total [kg/m]", "governing"], srows))
        sec.figures.append(_figure(result.plot_sensitivity, "design_sensitivity", "Sensitivity",
                                   "Optimum t1 and total CO2 against bed modulus and speed.", dpi))
    named = _has_named_cases(result)
    sec.tables.extend(_load_case_tables(result) if named else [])
    st_rows = []
    for c in result.classes:
        b = c.best or c.search.least_violated()
        if b is None:
            continue
        for row in b.statistics:
            for q in ("panel_sigma1_Pa", "panel_moment_Nm_per_m", "roadbed_sigma1_Pa"):
                ch = row[q]
                scale = 1e-6 if q.endswith("Pa") else 1e-3
                st_rows.append([c.panel_class] + ([row["load_case"]] if named else [])
                               + [row["bed_modulus_N_per_m3"] / 1e6, row["track_class"], row["speed_kmh"], q,
                                  ch["n"], ch["mean"] * scale, ch["std"] * scale,
                                  f"[{ch['mean_interval'][0] * scale:.4g}, {ch['mean_interval'][1] * scale:.4g}]",
                                  ch["k"], ch["value"] * scale])
    if st_rows:
        sec.tables.append(Table(
            "Characteristic values at the optimum (per realisation: the maximum over the panel / roadbed)",
            ["class"] + (["load case"] if named else [])
            + ["k_f [MN/m³]", "track class", "speed [km/h]", "quantity (MPa or kNm/m)", "N", "mean", "std",
               "95 % interval of the mean", "k", "characteristic"], st_rows,
            notes="std with ddof = 1; the interval is mean ± t(0.975, N−1)·std/√N (none for N = 1)."))
    ev = []
    for r in result.rows():
        ev.append([r["concrete_class"], r["constraint_set"], r["t1_m"] * 100, r["t2_m"] * 100,
                   "yes" if r["dynamic_evaluated"] else "no", "yes" if r["feasible"] else "NO", r["governing"],
                   r["co2_total_kg_per_m"]])
    sec.tables.append(Table("Evaluated designs (all margins in design.csv)",
                            ["class", "constraint set", "t1 [cm]", "t2 [cm]", "dynamic run", "feasible", "governing",
                             "CO2 total [kg/m]"], ev))
    e = m.get("evaluations") or {}
    if e:
        sec.notes.append(f"Evaluations: {e.get('n_design_points')} design points ({e.get('n_design_points_computed')} "
                         f"computed now), {e.get('n_passages')} passages ({e.get('n_passages_computed')} computed), "
                         f"{e.get('n_batches')} parallel batches, {e.get('evaluation_wall_time_s', 0):.1f} s.")
    return sec


#: unit label and scale (SI → unit) of each demand quantity in the load-case tables
_DEMAND_UNIT = {"panel_sigma1_Pa": ("MPa", 1e-6), "panel_moment_Nm_per_m": ("kNm/m", 1e-3),
                "roadbed_sigma1_Pa": ("MPa", 1e-6)}


def _has_named_cases(result) -> bool:
    """True when a reported design carries per-case rows of a named ``[[dynamic_design.load_cases]]`` entry."""
    pts = [c.best or c.search.least_violated() for c in result.classes]
    return any(row.get("load_case", PLAIN) != PLAIN for p in pts if p is not None for row in p.statistics)


def _load_case_tables(result) -> list[Table]:
    """Per class: each load case's characteristic demand and margin of every dynamic constraint at the reported
    design, the case that governs each constraint marked (the largest characteristic demand, as the design uses)."""
    tables = []
    for c in result.classes:
        b = c.best or c.search.least_violated()
        if b is None or not b.statistics:
            continue
        cons_names = list(b.info.get("governing_load_case") or {})
        rows_in = b.statistics
        governs: dict[int, list[str]] = {}
        for n in cons_names:  # first strict maximum, the tie rule of the design's own aggregation
            vals = [r[DEMAND_QUANTITY[n]]["value"] for r in rows_in]
            governs.setdefault(max(range(len(vals)), key=lambda i, v=vals: (v[i], -i)), []).append(n)
        rows = []
        for i, r in enumerate(rows_in):
            cells: list[Any] = [r["load_case"], r["track_class"], r["speed_kmh"], r["bed_modulus_N_per_m3"] / 1e6]
            for n in cons_names:
                unit, scale = _DEMAND_UNIT[DEMAND_QUANTITY[n]]
                cells += [r[DEMAND_QUANTITY[n]]["value"] * scale, r.get("margins", {}).get(n, "n/a")]
            rows.append(cells + [", ".join(governs.get(i, [])) or "–"])
        columns = ["load case", "track class", "speed [km/h]", "k_f [MN/m³]"]
        for n in cons_names:
            columns += [f"{n} demand [{_DEMAND_UNIT[DEMAND_QUANTITY[n]][0]}]", f"{n} margin [–]"]
        gov = b.info["governing_load_case"]
        which = "optimum" if c.best is not None else "least violated design"
        named = "; ".join(f"{n}: {gov[n]} (margin {b.margins[n]:.3g} [–])" for n in cons_names if n in b.margins)
        tables.append(Table(
            f"{c.panel_class}: load cases at the {which}, demand and margin of each dynamic constraint per case",
            columns + ["governs"], rows,
            notes=f"Governing load case per constraint: {named}. Demand: the characteristic value (mean + k·std over "
                  f"the case's realisations) of the panel's maximum principal stress (dynamic_uncracked, without the "
                  f"curling stress, which the margin includes), of the panel moment (dynamic_rc; its margin is the "
                  f"reinforcement check on the largest demand, not per case) or of the roadbed's maximum principal "
                  f"stress (roadbed). Margin = 1 − demand/capacity. The design must hold in every case "
                  f"(docs/design.md, \"Load cases\")."))
    return tables


def _rc_iterations_table(result) -> Table | None:
    """``dynamic_rc``: the fixed point of mesh and cracked-panel dynamics at each optimum (None: no such run)."""
    rows = []
    for c in result.classes:
        b = c.best
        if b is None or not b.info.get("rc_iterations"):
            continue
        for it in b.info["rc_iterations"]:
            rows.append([c.panel_class, it["iteration"],
                         f"φ{it['bar_diameter_m'] * 1e3:.0f}/{it['spacing_m'] * 1e3:.0f}",
                         it["moment_Nm_per_m"] / 1e3,
                         f"φ{it['next_bar_diameter_m'] * 1e3:.0f}/{it['next_spacing_m'] * 1e3:.0f}",
                         "yes" if b.info.get("rc_converged") else "NO"])
    if not rows:
        return None
    return Table("Cracked panel (dynamic_rc): mesh and cracked-panel dynamics iterated to a fixed point at the optimum",
                 ["class", "iteration", "mesh of the dynamic run [mm]", "characteristic moment [kNm/m]",
                  "lightest mesh under it [mm]", "converged"], rows,
                 notes="Each iteration runs the dynamic model with the equivalent panel of the current mesh (State II, "
                       "long term) and takes the lightest mesh of the minimum-steel search under the characteristic "
                       "moment; it stops when the mesh no longer changes (docs/design.md).")


def _figure(plot, name: str, title: str, caption: str, dpi: int):
    """A figure of the result's own plot method, rendered to PNG bytes."""
    import tempfile

    from slabtrack.report.model import Figure

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / f"{name}.png"
        data = p.read_bytes() if plot(p, dpi=dpi) is not None else b""
    return Figure(name=name, title=title, png=data, caption=caption)


def write_design_report(result, out_dir: str | Path, *, config_path: str | Path | None = None) -> list[Path]:
    """``design.json``, ``design.csv``, ``design.html``, ``design.md`` (+ ``figures/``) in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.meta["config_file"] = str(config_path) if config_path else "(built-in defaults)"
    files = [result.to_json(out / "design.json"), result.to_csv(out / "design.csv")]
    sec = design_section(result, title="CO2-optimal slab track under dynamic constraints")
    meta = {k: v for k, v in result.meta.items() if k != "config"} | {"config": result.meta.get("config", {})}
    meta["evaluations"] = json.dumps(meta.get("evaluations"))
    title = "slabtrack design report"
    files.append(write_text_atomic(out / "design.html", to_html(title, [sec], meta)))
    fig_dir = out / "figures"
    fig_dir.mkdir(exist_ok=True)
    for f in sec.figures:
        if f.png:
            files.append(write_atomic(fig_dir / f"{f.name}.png", lambda p, data=f.png: p.write_bytes(data)))
    files.append(write_text_atomic(out / "design.md", to_markdown(title, [sec], meta, "figures")))
    return files


# ------------------------------------------------------------------------------ reproduction section
def plan(ctx) -> list:
    """No planned runs: the design search is adaptive and runs its own study in ``build``."""
    return []


def build(ctx, results) -> Section:
    from slabtrack.design.optimise import run_design

    cfg = ctx.stress_config()
    cfg = cfg.updated({"dynamic_design": {"concrete_classes": [cfg.design.panel_class]}})
    res = run_design(cfg, ctx.out_dir / "design", quick=ctx.quick)
    sec = design_section(res, dpi=ctx.dpi)
    sec.notes.insert(0, "The paper (§6) stops at the observation that the dynamic model allows a thinner panel "
                        "than the static standard; here the optimiser closes that loop for the configured panel "
                        f"class ({cfg.design.panel_class}).")
    return sec


__all__ = ["KEY", "PAPER_REF", "TITLE", "build", "design_section", "plan", "write_design_report"]
