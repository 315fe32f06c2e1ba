"""CLI commands: ``stress`` (paper Figs. 9–11, Table 8) and ``thickness-study`` (Fig. 12)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from slabtrack.cli.common import (
    ConfigOption,
    ElementSizeOption,
    JsonOption,
    OutOverwriteOption,
    PanelClassOption,
    PanelStateOption,
    SeedOption,
    SpeedOption,
    T1Option,
    T2Option,
    TrackClassOption,
    check_panel_state,
    check_run_inputs,
    claim_run_output,
    config_from_options,
    console,
    design_overrides,
    emit,
    emit_json,
    passage_overrides,
    progress_bar,
)
from slabtrack.paper import STRESS_MAXIMA
from slabtrack.units import MPa, kNm


def stress_cmd(
    config: ConfigOption = None,
    panel_class: PanelClassOption = None, t1: T1Option = None, t2: T2Option = None,
    track_class: TrackClassOption = None, speed: SpeedOption = None, seed: SeedOption = None,
    element_size: ElementSizeOption = None,
    panel_state: PanelStateOption = "uncracked",
    table8: Annotated[bool, typer.Option("--table8", help="Also run the realisations of Table 8.")] = False,
    out: Annotated[Path | None, typer.Option("--out", help="Folder for maps (PNG), VTK and netCDF.")] = None,
    overwrite: OutOverwriteOption = False,
    json_out: JsonOption = False,
) -> None:
    """Stress fields in panel and roadbed for one passage: max M_xx, M_yy and σ_I (Figs. 9–11).

    Always on the 3D shell model (simulation.model does not apply: the 2D beams have no slab stresses). Its
    modal basis takes a few minutes and ≈ 7.5 GiB on a 2-core machine once (cached, see slabtrack cache)."""
    from slabtrack.codes.ec2 import f_ctm_fl
    from slabtrack.stress.analysis import rc_check_of_field, stress_analysis
    from slabtrack.stress.analysis import table8 as run_table8

    t0 = time.perf_counter()
    passage = passage_overrides(track_class, speed, seed, normalise_class=False)
    cfg = config_from_options(config, **design_overrides(panel_class, t1, t2, element_size), **passage)
    check_panel_state(panel_state)
    check_run_inputs(cfg, out)
    claim_run_output(out, "stress", cfg, overwrite=overwrite, panel_state=panel_state)
    with progress_bar("stress: modal basis and passage", None):
        field = stress_analysis(cfg, panel_state=panel_state)
    s = field.summary()
    cc = cfg.materials.concrete_class(cfg.design.panel_class, field="design.panel_class")
    fct = float(f_ctm_fl(cc.f_ctm, cfg.design.t1))
    rc = rc_check_of_field(cfg, field)
    result = {
        "max_moment_longitudinal_Nm_per_m": s["max_moment_longitudinal_Nm_per_m"],
        "max_moment_lateral_Nm_per_m": s["max_moment_lateral_Nm_per_m"],
        "max_principal_stress_Pa": s["max_principal_stress_Pa"],
        "f_ctm_fl_Pa": fct,
        "crack_initiation": bool(s["max_principal_stress_Pa"] >= fct),
        "dead_weight_share": s["dead_weight_share"],
        "curling_share": s["curling_share"],
        "summary": s,
        "rc_check": {"moment_Nm_per_m": rc.moment_Nm_per_m, "state": rc.state,
                     "steel_stress_Pa": rc.steel_stress_Pa, "crack_width_m": rc.crack_width_m},
        "paper": STRESS_MAXIMA,
        "meta": field.meta,
    }
    if field.receivers is not None:
        result["receivers"] = field.receivers.summary()
    if table8:
        with progress_bar("Table 8 realisations", cfg.stress.realisations) as adv:
            result["table8"] = run_table8(cfg, panel_state=panel_state, progress=adv).to_dict()
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        files = [str(field.to_netcdf(out / "stress_field.nc"))]
        files += [str(p) for p in field.save_maps(out)]
        files += [str(p) for p in field.write_vtk(out / "vtk")]
        result["files"] = files
    result["wall_time_s"] = time.perf_counter() - t0
    paper_m = {k: v / kNm for k, v in STRESS_MAXIMA.items()}
    emit(result, json_out,
         f"max longitudinal moment  {result['max_moment_longitudinal_Nm_per_m'] / kNm:8.2f} kNm/m "
         f"(paper {paper_m['max_moment_longitudinal_Nm_per_m']:.2f})",
         f"max lateral moment       {result['max_moment_lateral_Nm_per_m'] / kNm:8.2f} kNm/m "
         f"(paper {paper_m['max_moment_lateral_Nm_per_m']:.2f})",
         f"max principal stress     {result['max_principal_stress_Pa'] / MPa:8.3f} MPa "
         f"(paper {STRESS_MAXIMA['max_principal_stress_Pa'] / MPa:.2f})",
         f"f_ctm,fl (Eq. 24)        {fct / MPa:8.3f} MPa",
         f"wall time {result['wall_time_s']:.1f} s")


def thickness_study_cmd(
    config: ConfigOption = None,
    element_size: Annotated[float | None, typer.Option("--element-size", help="Shell element size of the study, m.")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Folder for Fig. 12 (PNG), CSV and JSON.")] = None,
    overwrite: OutOverwriteOption = False,
    json_out: JsonOption = False,
) -> None:
    """Fig. 12: max principal stress vs panel thickness for three bed moduli, against f_ctm,fl."""
    from slabtrack.io.atomic import write_text_atomic
    from slabtrack.io.results import to_json
    from slabtrack.stress.thickness import thickness_study

    t0 = time.perf_counter()
    cfg = config_from_options(config, stress={"study_element_size": element_size})
    n = len(cfg.stress.thicknesses) * len(cfg.stress.bed_moduli)
    check_run_inputs(cfg, out)
    claim_run_output(out, "thickness-study", cfg, overwrite=overwrite)
    with progress_bar("thickness study", n) as adv:
        study = thickness_study(cfg, progress=adv)
    result = study.to_dict()
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        study.plot(out / "fig12_thickness_study.png")
        files = [str(out / "fig12_thickness_study.png"), str(study.to_csv(out / "thickness_study.csv"))]
        result["files"] = files
        write_text_atomic(out / "thickness_study.json", to_json(result))
    result["wall_time_s"] = time.perf_counter() - t0
    if json_out:
        emit_json(result)
        return
    for k, row in result["max_principal_stress_Pa"].items():
        console.print(f"k_f = {float(k) / 1e6:g} MN/m³: " + ", ".join(f"{v / 1e6:.2f}" for v in row) + " MPa")
    console.print("f_ctm,fl: " + ", ".join(f"{v / 1e6:.2f}" for v in result["f_ctm_fl_Pa"]) + " MPa")
    console.print(f"crack-free minimum t1 {result['crack_free_min_t1_m']} m; CO2 reduction "
                  f"{result['co2_reduction_fraction']}")


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("stress")(stress_cmd)
    app.command("thickness-study")(thickness_study_cmd)
