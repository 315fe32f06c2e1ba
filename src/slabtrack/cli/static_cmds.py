"""CLI commands of the static EN 16432-2-style check: ``check``, ``optimise``, ``feasibility-map`` (Fig. 6)
and ``axle-load-study`` (Fig. 7).  Axle loads are given in tonnes here and converted to kg (SI) at once."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from slabtrack import paper
from slabtrack.cli.common import (
    DEFAULTS,
    ConfigOption,
    JsonOption,
    OutOverwriteOption,
    PanelClassOption,
    T1Option,
    as_typed,
    check_output_dir,
    claim_run_output,
    config_from_options,
    conflict,
    console,
    emit_json,
    progress_bar,
)
from slabtrack.cli.exit_codes import EXIT_CHECK_FAILED, EXIT_INFEASIBLE_DESIGN, EXIT_OK
from slabtrack.errors import SlabtrackInputError
from slabtrack.units import cm, g_n, kN, plausible_in, tonne

#: The axle-load option of the static commands (tonnes at this edge, kg inside).
AxleLoadOption = Annotated[float | None, typer.Option(
    "--axle-load-t", "--axle-load",
    help=f"Axle load, t (--axle-load: the same; default: static.load.axle_load, {DEFAULTS.static.load.axle_load / tonne:g} t).")]
OutOption = Annotated[Path, typer.Option("--out", help="Output directory for PNG + CSV (+ JSON with --json).")]

#: Axle loads accepted at the CLI, tonnes (the config's hard limits are 0.1–100 t).
AXLE_LOAD_RANGE_T = (0.1, 100.0)
#: Usual axle loads, t (as the typical range of static.load.axle_load): a refused value that falls in it
#: once read as kg or kN gets a "did you mean".
AXLE_LOAD_TYPICAL_T = (5.0, 40.0)


def _short(name: str) -> str:
    """Compact check name for tables: panel_bottom_longitudinal -> panel bot. long."""
    return (name.replace("_longitudinal", " long.").replace("_lateral", " lat.").replace("_bottom", " bot.")
            .replace("_top", " top").replace("panel_min_thickness", "min. t1"))


def _axle_kg(tonnes: float, name: str | None = None) -> float:
    """An axle-load option in tonnes, checked; returned in kg."""
    name = name or as_typed("--axle-load-t", "--axle-load")
    if not (isinstance(tonnes, (int, float)) and math.isfinite(tonnes) and tonnes > 0):
        raise SlabtrackInputError(name, f"axle load must be a finite number of tonnes > 0, got {tonnes!r}")
    lo, hi = AXLE_LOAD_RANGE_T
    if not lo <= tonnes <= hi:
        t_lo, t_hi = AXLE_LOAD_TYPICAL_T
        hit = plausible_in(tonnes, {"kg": 1 / tonne, "kN": kN / (g_n * tonne)}, lambda t: t_lo <= t <= t_hi)
        hint = f"; did you mean {name} {hit[1]:.4g} ({tonnes:g} {hit[0]})?" if hit else ""
        raise SlabtrackInputError(name, f"axle load must be between {lo:g} and {hi:g} t, got {tonnes:g} t{hint}")
    return float(tonnes) * tonne


def _positive(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    if not (math.isfinite(value) and value > 0):
        raise SlabtrackInputError(name, f"must be a finite number > 0, got {value!r}")
    return float(value)


def _out_dir(out: Path) -> Path:
    check_output_dir(out, "--out")
    return out


def check_cmd(
    panel_class: PanelClassOption = None, t1: T1Option = None,
    t2: Annotated[float | None, typer.Option("--t2", help="Roadbed thickness, m (use --single-layer for none).")] = None,
    w1: Annotated[float | None, typer.Option("--w1", help=f"Panel width, m (default: design.w1, {DEFAULTS.design.w1:g} m).")] = None,
    w2: Annotated[float | None, typer.Option("--w2", help=f"Roadbed width, m (default: design.w2, {DEFAULTS.design.w2:g} m).")] = None,
    axle_load: AxleLoadOption = None,
    single_layer: Annotated[bool, typer.Option("--single-layer", help="Single-layer variant (no roadbed).")] = False,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> int:
    """Static design check of one design (paper Fig. 1): named safety factors, limiting check, CO2.

    Exits 0 if the design passes, 1 if it fails (the verdict is printed, also with --json)."""
    from slabtrack.static.check import check_design

    if single_layer and t2 is not None:
        raise conflict("--single-layer", "--t2", "the single-layer variant has no roadbed")
    if axle_load is not None:
        _axle_kg(axle_load)
    given = {"--t1": _positive("--t1", t1), "--t2": _positive("--t2", t2), "--w1": _positive("--w1", w1),
             "--w2": _positive("--w2", w2)}
    cfg = config_from_options(config)
    design_changes = {k.lstrip("-"): v for k, v in given.items() if v is not None}
    if panel_class is not None:
        design_changes["panel_class"] = panel_class
    if single_layer:
        design_changes["t2"] = 0.0
    cfg = cfg.updated({"design": design_changes}) if design_changes else cfg
    cfg.materials.concrete_class(cfg.design.panel_class, field="--panel-class")
    axle = _axle_kg(axle_load) if axle_load is not None else cfg.static.load.axle_load
    res = check_design(cfg, axle_load_kg=axle)
    code = EXIT_OK if res.passed else EXIT_CHECK_FAILED
    if json_out:
        emit_json(res.to_dict())
        return code
    d = cfg.design
    # the method name in parentheses: square brackets would be read as console markup and vanish
    tab = Table(title=f"Static check {d.panel_class}, t1 = {d.t1 * 100:.1f} cm, t2 = {d.t2 * 100:.1f} cm, "
                f"w = {d.w1:g}/{d.w2:g} m, {axle / tonne:g} t ({res.method_name}); stresses in MPa")
    for col in ("check", "traffic σ", "temp. σ", "limit", "SF", ""):
        tab.add_column(col, justify="right" if col not in ("check", "") else "left")

    def mpa(values: dict, name: str) -> str:  # a check that is not a stress (min. t1) has none: a dash
        return f"{values[name] / 1e6:.3f}" if name in values else "–"

    for name, sf in res.safety_factors.items():
        flags = (["limiting"] if name == res.limiting else []) + (["FAIL"] if sf < 1 else [])
        tab.add_row(_short(name), mpa(res.traffic_stress_Pa, name), mpa(res.temperature_stress_Pa, name),
                    mpa(res.strength_limit_Pa, name), f"{sf:.3f}", ", ".join(flags))
    console.print(tab)
    console.print(f"{'PASSED' if res.passed else 'FAILED'}; limiting: {res.limiting}; "
                  f"CO2 = {res.co2_kg_per_m:.1f} kg/m (paper Eq. 1)")
    return code


def optimise_cmd(
    axle_load: AxleLoadOption = None,
    config: ConfigOption = None,
    json_out: JsonOption = False,
) -> int:
    """CO2-optimal dimensions per panel class (paper Eqs. 1-3), with the paper's Table 5 beside ours.

    Exits 4 if no class has a feasible design in the search range."""
    from slabtrack.static.optimise import best_design, optimise_classes

    if axle_load is not None:
        _axle_kg(axle_load)
    cfg = config_from_options(config)
    axle = _axle_kg(axle_load) if axle_load is not None else cfg.static.load.axle_load
    designs = optimise_classes(cfg, axle)
    code = EXIT_OK if any(d.feasible for d in designs) else EXIT_INFEASIBLE_DESIGN
    if json_out:
        keys = ("concrete_class", "co2_kg_per_m", "t1_m", "w1_m", "t2_m", "w2_m", "limiting")
        emit_json([{k: d.to_dict()[k] for k in keys} | {"near_active": list(d.near_active)} for d in designs])
        return code
    tab = Table(title=f"CO2-optimal slab track at {axle / tonne:g} t, method {cfg.static.method_name}"
                + (f" (paper Table 5 is for {paper.TABLE5_AXLE_LOAD_T:g} t)" if abs(axle - paper.TABLE5_AXLE_LOAD_T * tonne) > 1e-6 else ""))
    for col in ("class", "CO2 kg/m", "t1 cm", "w1 m", "t2 cm", "w2 m", "paper CO2", "paper t1", "paper t2"):
        tab.add_column(col, justify="left" if col == "class" else "right")
    for d in designs:
        p = paper.TABLE5.get(d.concrete_class)
        tab.add_row(
            d.concrete_class,
            f"{d.co2_kg_per_m:.1f}",
            f"{d.t1_m * 100:.1f}",
            f"{d.w1_m:.2f}",
            f"{d.t2_m * 100:.1f}",
            f"{d.w2_m:.2f}",
            *((f"{p['co2_kg_per_m']:.0f}", f"{p['t1_m'] / cm:.0f}", f"{p['t2_m'] / cm:.0f}") if p else ("-", "-", "-")),
        )
    console.print(tab)
    for d in designs:
        console.print(f"  {d.concrete_class} active checks: " + (" + ".join(_short(n) for n in d.near_active)
                                                               or _short(d.limiting)))
    try:
        b = best_design(designs)
        console.print(f"f_opt (Eq. 3): {b.concrete_class}, {b.co2_kg_per_m:.1f} kg CO2/m")
    except ValueError:
        console.print("no feasible design in the search range")
    return code


def feasibility_map_cmd(
    out: OutOption,
    axle_load: AxleLoadOption = None,
    points: Annotated[int, typer.Option("--points", help="Grid points per axis.")] = 200,
    config: ConfigOption = None,
    json_out: JsonOption = False,
    overwrite: OutOverwriteOption = False,
) -> None:
    """Paper Fig. 6: pass/fail map in (t1, t2) per panel class with boundaries, kinks and optima."""
    from slabtrack.static.feasibility import feasibility_map

    if axle_load is not None:
        _axle_kg(axle_load)
    if points < 2 or points > 2000:
        raise SlabtrackInputError("--points", f"must be between 2 and 2000, got {points}")
    cfg = config_from_options(config)
    out = _out_dir(out)
    axle = _axle_kg(axle_load) if axle_load is not None else cfg.static.load.axle_load
    claim_run_output(out, "feasibility-map", cfg, overwrite=overwrite, axle_load_kg=axle, points=points)
    with progress_bar(f"feasibility-map: {points} × {points} designs per panel class", None):
        fm = feasibility_map(cfg, axle, n_t1=points, n_t2=points)
    stem = f"fig6_feasibility_{axle / tonne:g}t"
    fm.plot(out / f"{stem}.png")
    files = [out / f"{stem}.png", fm.to_csv(out / f"{stem}.csv")]
    if json_out:
        from slabtrack.io.atomic import write_text_atomic
        from slabtrack.io.results import to_json

        d = fm.to_dict()
        files.append(write_text_atomic(out / f"{stem}.json", to_json(d)))
        emit_json({"files": [str(f) for f in files], "kinks": d["kinks"], "optima": d["optima"]})
        return
    console.print(f"Fig. 6 map at {axle / tonne:g} t written: " + ", ".join(str(f) for f in files))
    for cls, ks in fm.kinks.items():
        txt = "; ".join(f"t1 {k['t1_m'] * 100:.1f} cm: {k['from']} → {k['to']}" for k in ks) or "none"
        console.print(f"  {cls} kinks: {txt}")


def axle_load_study_cmd(
    out: OutOption,
    min_load: Annotated[float, typer.Option("--min-t", "--min", show_default=False, help="Smallest axle load, t (--min: the same; default 15 t).")] = 15.0,
    max_load: Annotated[float, typer.Option("--max-t", "--max", show_default=False, help="Largest axle load, t (--max: the same; default 30 t).")] = 30.0,
    step: Annotated[float, typer.Option("--step-t", "--step", show_default=False, help="Axle-load step, t (--step: the same; default 1 t).")] = 1.0,
    config: ConfigOption = None,
    json_out: JsonOption = False,
    overwrite: OutOverwriteOption = False,
) -> None:
    """Paper Fig. 7: optimal t1, t2 and CO2 per panel class against the axle load."""
    import numpy as np

    from slabtrack.static.feasibility import axle_load_study

    f_min, f_max, f_step = as_typed("--min-t", "--min"), as_typed("--max-t", "--max"), as_typed("--step-t", "--step")
    lo, hi = _axle_kg(min_load, f_min), _axle_kg(max_load, f_max)
    if hi < lo:
        raise SlabtrackInputError(f_max, f"must not be below {f_min}")
    if not (math.isfinite(step) and step > 0):
        raise SlabtrackInputError(f_step, f"must be > 0 t, got {step!r}")
    n_loads = math.floor((hi - lo + 1e-6) / (step * tonne)) + 1  # before allocating anything
    if n_loads > 200:
        raise SlabtrackInputError(f_step, f"{n_loads} axle loads requested (at most 200)")
    loads = tuple(float(x) for x in np.arange(lo, hi + 1e-6, step * tonne))
    cfg = config_from_options(config)
    out = _out_dir(out)
    claim_run_output(out, "axle-load-study", cfg, overwrite=overwrite, axle_loads_kg=loads)
    with progress_bar(f"axle-load-study: {len(loads)} axle loads", None):
        st = axle_load_study(cfg, loads)
    st.plot(out / "fig7_axle_load_study.png")
    files = [out / "fig7_axle_load_study.png", st.to_csv(out / "fig7_axle_load_study.csv")]
    if json_out:
        from slabtrack.io.atomic import write_text_atomic
        from slabtrack.io.results import to_json

        d = st.to_dict()
        files.append(write_text_atomic(out / "fig7_axle_load_study.json", to_json(d)))
        emit_json({"files": [str(f) for f in files], "trends": d["trends"]})
        return
    console.print("Fig. 7 study written: " + ", ".join(str(f) for f in files))
    for cls, tr in st.trends().items():
        console.print(f"  {cls}: {tr}")


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("check")(check_cmd)
    app.command("optimise")(optimise_cmd)
    app.command("feasibility-map")(feasibility_map_cmd)
    app.command("axle-load-study")(axle_load_study_cmd)
