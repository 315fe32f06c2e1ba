"""CLI command ``design``: the CO2-optimal slab track under dynamic constraints (docs/design.md).

Exit codes: 0 designed, 2 bad input (nothing written), 3 a numerical self-check failed, 4 infeasible
request (no class has a design satisfying every constraint; the least-violated constraint is reported).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from slabtrack.cli.common import (
    ConfigOption,
    OutOverwriteOption,
    claim_run_output,
    config_from_options,
    console,
    emit_json,
    progress_bar,
)
from slabtrack.errors import SlabtrackInputError


def design_cmd(
    out: Annotated[Path, typer.Option("--out", help="Folder for design.json/csv/html/md and the evaluation store.")],
    config: ConfigOption = None,
    quick: Annotated[bool, typer.Option("--quick", help="Search on the quick model only (exploration); "
                                                        "without it, each optimum is refined on the reference model.")] = False,
    executor: Annotated[str | None, typer.Option("--executor", help="dask or serial (default: study.executor).")] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object per class.")] = False,
    overwrite: OutOverwriteOption = False,
) -> None:
    """CO2-optimal thickness, concrete class and reinforcement under static and dynamic constraints."""
    from slabtrack.design.optimise import run_design, validate_request
    from slabtrack.report.design import write_design_report

    t0 = time.perf_counter()
    cfg = config_from_options(config)
    if executor is not None and executor not in ("dask", "serial"):
        raise SlabtrackInputError("--executor", f"must be dask or serial, got {executor!r}")
    validate_request(cfg)  # bad input stops here, before anything is written
    if cfg.study.executor != (executor or cfg.study.executor):
        cfg = cfg.updated({"study": {"executor": executor}})
    claim_run_output(out, "design", cfg, overwrite=overwrite)  # --quick or not: the same request resumes its store
    out.mkdir(parents=True, exist_ok=True)
    with progress_bar("design evaluations", None, enabled=not json_out) as adv:
        result = run_design(cfg, out, quick=quick, progress=adv)
    result.meta["wall_time_s"] = time.perf_counter() - t0
    files = write_design_report(result, out, config_path=config)
    summary = result.summary()
    if not result.feasible:
        lv = result.least_violated()
        what = ("no design was evaluated" if lv is None else
                f"least-violated constraint {lv['constraint']} (margin {lv['margin']:.3g}) for "
                f"{lv['concrete_class']} at t1 = {lv['t1_m']:.3f} m, t2 = {lv['t2_m']:.3f} m")
        sys.stderr.write(f"infeasible: no class satisfies {', '.join(result.meta['constraints'])}; {what}\n")
    if json_out:
        emit_json(summary)
    else:
        for s in summary:
            if not s["feasible"]:
                console.print(f"{s['concrete_class']}: infeasible (governing {s['governing']})")
                continue
            console.print(
                f"{s['concrete_class']}: t1 = {s['t1_m'] * 100:.1f} cm, t2 = {s['t2_m'] * 100:.1f} cm, "
                f"φ{s['bar_diameter_m'] * 1000:.0f}/{s['bar_spacing_m'] * 1000:.0f} mm; CO2 "
                f"{s['co2_total_kg_per_m']:.1f} kg/m (concrete {s['co2_concrete_kg_per_m']:.1f}, steel "
                f"{s['co2_steel_kg_per_m']:.1f}); governing {s['governing']}; static optimum "
                f"{s['static_optimum_co2_kg_per_m'] or float('nan'):.1f} kg/m; {s['n_evaluations']} evaluations")
        console.print("files: " + ", ".join(str(f) for f in files))
    if not result.feasible:
        raise typer.Exit(code=result.exit_code)


def register(app: typer.Typer) -> None:
    """Add this module's command to app."""
    app.command("design")(design_cmd)
