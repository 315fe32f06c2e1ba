"""CLI commands of the vehicle–track dynamics: ``simulate`` (one passage) and ``contact-study``
(paper Fig. 8 and Tables 6–7).  Speeds are km/h at this edge and m/s inside."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.cli.common import (
    ConfigOption,
    JsonOption,
    JsonSummaryOption,
    ModelOption,
    OutOverwriteOption,
    PanelClassOption,
    PanelStateOption,
    SeedOption,
    SpeedOption,
    T1Option,
    T2Option,
    TrackClassOption,
    as_typed,
    check_classes_configured,
    check_model,
    check_panel_state,
    check_run_inputs,
    check_seed,
    check_speed_kmh,
    check_track_class,
    claim_run_output,
    config_from_options,
    console,
    design_overrides,
    emit,
    emit_json,
    passage_overrides,
    progress_bar,
    speed_kmh,
    status,
)
from slabtrack.errors import SlabtrackInputError
from slabtrack.types import PANEL_STATES, TRACK_CLASSES

#: Passages of a contact study above which ``--yes`` is needed (runaway guard; ≈ 1 s each in 2D).
MAX_PASSAGES = 5000


def _simulate_config(config: Path | None, panel_class: str | None, t1: float | None, t2: float | None,
                     track_class: str | None, speed: float | None, seed: int | None, model: str | None,
                     panel_state: str, time_step: float | None, irregularity: Path | None) -> tuple[Any, str]:
    """The validated config and panel state of ``simulate``; input errors are raised here, before any work."""
    from slabtrack.dynamics.passage import check_time_step

    passage = passage_overrides(track_class, speed, seed)
    mdl = check_model(model)
    state = check_panel_state(panel_state)
    if time_step is not None and not (time_step > 0 and time_step < float("inf")):
        raise SlabtrackInputError("--time-step", f"must be a finite number > 0 s, got {time_step}")
    passage["simulation"] |= {"model": mdl, "time_step": time_step}
    passage["irregularity"]["file"] = str(irregularity) if irregularity is not None else None
    cfg = config_from_options(config, design=design_overrides(panel_class, t1, t2)["design"], **passage)
    if irregularity is not None and not irregularity.is_file():
        raise SlabtrackInputError("--irregularity", f"{irregularity}: file not found")
    if cfg.irregularity.file is not None:
        from slabtrack.dynamics.irregularity import check_profile_file

        check_profile_file(cfg.irregularity.file)
    try:
        check_time_step(cfg)  # before any expensive work
    except SlabtrackInputError as err:
        raise SlabtrackInputError("--time-step" if time_step is not None else err.field, err.message) from None
    return cfg, state


def _print_simulate(result: dict[str, Any], check_truncation: bool) -> None:
    console.print(
        f"{result['model']} model, class {result['track_class']}, {result['speed_kmh']:g} km/h, seed {result['seed']}, "
        f"{result['panel_state']}: F_max/P0 = {result['max_contact_force_ratio']:.4f}, F_min/P0 = "
        f"{result['min_contact_force_ratio']:.4f}, std/P0 = {result['std_contact_force_ratio']:.4f} "
        f"(P0 = {result['static_wheel_load_N'] / 1e3:.3f} kN, {result['n_modes']} modes, "
        f"{result['wall_time_s']:.1f} s)"
    )
    if result.get("p1_N") is not None:
        console.print(f"wheel impacts: {len(result['wheel_impacts'])}, P1 = {result['p1_N'] / 1e3:.1f} kN, "
                      f"P2 = {result['p2_N'] / 1e3:.1f} kN (low-pass {result['p2_cutoff_hz']:g} Hz)")
    if check_truncation:
        tr = result["truncation"]
        if "automatic_settings" in tr:
            a = tr["automatic_settings"]
            console.print(f"wheel defects: automatic fmax {a['fmax_hz']:g} Hz, time step {a['time_step_s']:g} s")
        for name, var in tr["variants"].items():
            ch = var["relative_change"]
            console.print(
                f"{name} ({var['n_modes']} modes): change of max {ch['max_contact_force_ratio'] * 100:+.2f} %, "
                f"min {ch['min_contact_force_ratio'] * 100:+.2f} %, std {ch['std_contact_force_ratio'] * 100:+.2f} %"
                + (f"  > {tr['tolerance'] * 100:g} %" if var["exceeds_tolerance"] else ""))
    if "netcdf" in result:
        console.print(f"written {result['netcdf']}")


def simulate_cmd(
    config: ConfigOption = None,
    panel_class: PanelClassOption = None, t1: T1Option = None, t2: T2Option = None,
    track_class: TrackClassOption = None, speed: SpeedOption = None, seed: SeedOption = None,
    model: ModelOption = None,
    panel_state: PanelStateOption = "uncracked",
    time_step: Annotated[float | None, typer.Option("--time-step", help="Time step, s.")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Folder for the netCDF result (passage.nc).")] = None,
    overwrite: OutOverwriteOption = False,
    json_out: JsonOption = False,
    irregularity: Annotated[Path | None, typer.Option(
        "--irregularity", help="Measured profile: CSV x_m,left_m[,right_m] or netCDF (m).")] = None,
    plot: Annotated[Path | None, typer.Option(
        "--plot", help="PNG of the contact forces and the receiver time histories.")] = None,
    check_truncation: Annotated[bool, typer.Option(
        "--check-truncation", help="Rerun with the static correction switched the other way and with 1.5 × modal.fmax; print the changes.")] = False,
) -> int:
    """One vehicle passage over a random (or measured) irregularity: contact-force statistics.

    The statistics are over the evaluation (shell) zone, normalised by the static wheel load P_0.

    Model: simulation.model, 3d unless --model or the config says 2d. The first 3d run computes the modal
    basis of the paper's track: a few minutes and ≈ 7.5 GiB on a 2-core machine, cached after that (see
    slabtrack cache); a passage then takes seconds. --model 2d (quick beams) needs about a minute for its
    basis and seconds per passage."""
    from slabtrack.dynamics.passage import run_passage, track_and_basis, truncation_check

    t0 = time.perf_counter()
    cfg, state = _simulate_config(config, panel_class, t1, t2, track_class, speed, seed, model, panel_state,
                                  time_step, irregularity)
    sim = cfg.simulation
    check_run_inputs(cfg, out)
    claim_run_output(out, "simulate", cfg, overwrite=overwrite, panel_state=state)
    with progress_bar("modal basis", None):
        tb = track_and_basis(cfg, state, sim.model)
    n_chunks = 20
    with progress_bar("passage", n_chunks) as advance:
        passage = run_passage(cfg, cfg.irregularity.track_class, sim.speed, sim.seed, state, sim.model,
                              track_basis=tb, progress=advance, n_chunks=n_chunks)
    s = passage.summary()
    result: dict[str, Any] = {
        "max_contact_force_ratio": s["max_contact_force_ratio"],
        "min_contact_force_ratio": s["min_contact_force_ratio"],
        "std_contact_force_ratio": s["std_contact_force_ratio"],
        "static_wheel_load_N": s["static_wheel_load_N"],
        "n_modes": s["n_modes"],
        "wall_time_s": time.perf_counter() - t0,
        "track_class": cfg.irregularity.track_class,
        "speed_kmh": speed_kmh(sim.speed),
        "seed": sim.seed,
        "model": sim.model,
        "panel_state": state,
        "n_newton_failures": s["n_newton_failures"],
        "irregularity_scaling": passage.inputs.get("irregularity_scaling"),
        "realised_sd_m": passage.inputs.get("realised_sd_m"),
        "evaluation": cfg.simulation.evaluation,
    }
    if check_truncation:
        with progress_bar("truncation check", None, enabled=not json_out):
            result["truncation"] = truncation_check(cfg, cfg.irregularity.track_class, sim.speed, sim.seed, state,
                                                    sim.model, reference=passage)
    if out is not None:
        result["netcdf"] = str(passage.save(Path(out) / "passage.nc", cfg.output.save_modal_coordinates))
    if plot is not None:
        passage.plot(plot)
        result["png"] = str(plot)
    if passage.receivers is not None:
        result["receivers"] = passage.receivers.summary()
    if passage.defects is not None:
        from slabtrack.dynamics.impacts import impact_summary, plot_impacts

        result |= impact_summary(passage)
        if plot is not None and result["wheel_impacts"]:
            impacts_png = Path(plot).with_name(Path(plot).stem + "_impacts.png")
            plot_impacts(passage, impacts_png)
            result["impacts_png"] = str(impacts_png)
    if json_out:
        emit_json(result)
    else:
        _print_simulate(result, check_truncation)
    return 0


def _contact_study_grid(speeds: str, classes: str, panel_states: str) -> tuple[list[float], list[str], list[str]]:
    """The speeds (km/h), track classes and panel states of ``contact-study``, each checked and distinct."""
    flag = as_typed("--speeds-kmh", "--speeds")
    try:
        v_list = [float(s) for s in speeds.split(",") if s.strip()]
    except ValueError:
        raise SlabtrackInputError(flag, f"must be comma-separated numbers in km/h, got {speeds!r}") from None
    for v in v_list:
        check_speed_kmh(v, flag)
    if not v_list:
        raise SlabtrackInputError(flag, "no speed given")
    cls_list = [check_track_class(c, "--classes") for c in classes.replace(",", "") if c.strip()]
    st_list = [check_panel_state(s.strip()) for s in panel_states.split(",") if s.strip()]
    if not cls_list:
        raise SlabtrackInputError("--classes", "no track class given")
    if not st_list:
        raise SlabtrackInputError("--panel-states", "no panel state given")
    if len(set(v_list)) != len(v_list) or len(set(cls_list)) != len(cls_list) or len(set(st_list)) != len(st_list):
        raise SlabtrackInputError(as_typed("--speeds-kmh", "--speeds"), "speeds, classes and panel states must each be distinct")
    return v_list, cls_list, st_list


def contact_study_cmd(
    out: Annotated[Path, typer.Option("--out", help="Output folder for the CSV and PNG files.")],
    overwrite: OutOverwriteOption = False,
    config: ConfigOption = None,
    model: ModelOption = None,
    realisations: Annotated[int, typer.Option("--realisations", help="Irregularity realisations per case.")] = 5,
    speeds: Annotated[str, typer.Option("--speeds-kmh", "--speeds", show_default=False, help="Comma-separated speeds, km/h (--speeds: the same; default 250,300 km/h).")] = "250,300",
    classes: Annotated[str, typer.Option("--classes", help="Track classes, e.g. ABCDE.")] = "".join(TRACK_CLASSES),
    panel_states: Annotated[str, typer.Option("--panel-states", help="Comma-separated panel states.")] = ",".join(PANEL_STATES),
    base_seed: Annotated[int, typer.Option("--seed", help="Seed of realisation 1 (then +1, +2, …).")] = 1,
    yes: Annotated[bool, typer.Option("--yes", help=f"Run more than {MAX_PASSAGES} passages.")] = False,
    json_out: JsonSummaryOption = False,
) -> int:
    """Paper Fig. 8 and Tables 6–7: max contact force / P_0 per track class, speed and panel state.

    Several realisations per case (CSV + PNG). Model: simulation.model, 3d unless --model or the config
    says 2d. The default plan is 5 realisations × 2 speeds × 5 classes × 3 panel states = 150 passages and
    3 modal bases (one per panel state): on 3d roughly half an hour and ≈ 8 GiB on a 2-core machine (a
    basis a few minutes each, cached; a passage 5–10 s); with --model 2d a few minutes."""
    from slabtrack.dynamics.contact_study import (
        aggregate_contact_study,
        contact_study_record,
        contact_study_tasks,
    )
    from slabtrack.dynamics.passage import check_time_step, run_passage_worst_phase, track_and_basis

    t0 = time.perf_counter()
    mdl = check_model(model)
    if realisations < 2:
        raise SlabtrackInputError("--realisations", f"must be ≥ 2 (a standard deviation is reported), got {realisations}")
    check_seed(base_seed)
    v_list, cls_list, st_list = _contact_study_grid(speeds, classes, panel_states)
    n_passages = realisations * len(v_list) * len(cls_list) * len(st_list)
    check_seed(base_seed + realisations - 1, "--seed")
    if not yes and n_passages > MAX_PASSAGES:
        raise SlabtrackInputError("--realisations", f"{realisations} realisations make {n_passages} passages "
                                  f"(more than {MAX_PASSAGES}); pass --yes to run them")
    cfg = config_from_options(config)
    mdl = mdl or cfg.simulation.model
    check_time_step(cfg)
    check_run_inputs(cfg, out)
    check_classes_configured(cfg, cls_list, "--classes")
    claim_run_output(out, "contact-study", cfg, overwrite=overwrite, model=mdl, realisations=realisations,
                     speeds_kmh=v_list, classes=cls_list, panel_states=st_list, seed=base_seed)
    tasks = contact_study_tasks(speeds_kmh=v_list, classes=cls_list, panel_states=st_list,
                                realisations=realisations, base_seed=base_seed, model=mdl)
    status(f"contact-study: {len(tasks)} passages on the {mdl} model, {len(st_list)} modal "
           f"{'basis' if len(st_list) == 1 else 'bases'} (one per panel state)")
    records = []
    with progress_bar("contact study", len(tasks)) as advance:
        for task in tasks:
            tb = track_and_basis(cfg, task["panel_state"], mdl)
            kw = {k: v for k, v in task.items() if k != "realisation"}
            p = run_passage_worst_phase(cfg, **kw, track_basis=tb, n_chunks=1)
            records.append(contact_study_record(p, task))
            advance(1)
    study = aggregate_contact_study(records)
    out = Path(out)
    runs_csv, summary_csv = study.to_csv(out)
    png = out / "fig8_contact_force.png"
    study.plot(png)
    summary = {"runs_csv": str(runs_csv), "summary_csv": str(summary_csv), "png": str(png),
               "n_passages": len(records), "wall_time_s": time.perf_counter() - t0, "groups": study.groups()}
    emit(summary, json_out, f"{len(records)} passages; written {runs_csv}, {summary_csv}, {png}")
    return 0


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""
    app.command("simulate")(simulate_cmd)
    app.command("contact-study")(contact_study_cmd)
