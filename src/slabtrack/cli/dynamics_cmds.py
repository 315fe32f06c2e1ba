"""CLI commands of the vehicle–track dynamics: ``simulate`` (one passage) and ``contact-study``
(paper Fig. 8 and Tables 6–7).  Speeds are km/h at this edge and m/s inside."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from slabtrack.cli.common import (
    check_cache_dir,
    check_output_dir,
    config_from_options,
    console,
    emit_json,
    progress_bar,
)
from slabtrack.errors import SlabtrackInputError

_STATES = ("uncracked", "cracked_short", "cracked_long")

#: Passages of a contact study above which ``--yes`` is needed (runaway guard; ≈ 1 s each in 2D).
MAX_PASSAGES = 5000
#: Largest speed accepted at the CLI, km/h (the config's hard limit is 200 m/s = 720 km/h).
MAX_SPEED_KMH = 720.0


def _check_speed(v: float, field: str = "--speed") -> float:
    if not v > 0 or v != v or v == float("inf"):
        raise SlabtrackInputError(field, f"must be a finite speed > 0 km/h, got {v}")
    if v > MAX_SPEED_KMH:
        raise SlabtrackInputError(field, f"must be ≤ {MAX_SPEED_KMH:g} km/h, got {v:g}")
    return v / 3.6


def _check_seed(seed: int | None, field: str = "--seed") -> int | None:
    if seed is not None and not 0 <= seed <= 2**32 - 1:
        raise SlabtrackInputError(field, f"must be an integer between 0 and 2**32 - 1, got {seed}")
    return seed


def _check_class(c: str) -> str:
    c = c.strip().upper()
    if c not in ("A", "B", "C", "D", "E"):
        raise SlabtrackInputError("--track-class", f"unknown track class {c!r} (expected A, B, C, D or E)")
    return c


def _check_model(m: str | None) -> str | None:
    if m is None:
        return None
    m = m.lower()
    if m not in ("2d", "3d"):
        raise SlabtrackInputError("--model", f"must be 2d or 3d, got {m!r}")
    return m


def _check_state(s: str) -> str:
    if s not in _STATES:
        raise SlabtrackInputError("--panel-state", f"must be one of {', '.join(_STATES)}, got {s!r}")
    return s


def register(app: typer.Typer) -> None:
    """Add this module's commands to app."""

    @app.command("simulate")
    def simulate_cmd(
        config: Annotated[Path | None, typer.Option("--config", help="TOML configuration file.")] = None,
        panel_class: Annotated[str | None, typer.Option("--panel-class", help="Panel concrete class, e.g. C25/30.")] = None,
        t1: Annotated[float | None, typer.Option("--t1", help="Panel thickness, m.")] = None,
        t2: Annotated[float | None, typer.Option("--t2", help="Roadbed thickness, m.")] = None,
        track_class: Annotated[str | None, typer.Option("--track-class", help="EN 13848-6 class A–E.")] = None,
        speed: Annotated[float | None, typer.Option("--speed", help="Vehicle speed, km/h.")] = None,
        seed: Annotated[int | None, typer.Option("--seed", help="Seed of the irregularity realisation (integer).")] = None,
        model: Annotated[str | None, typer.Option("--model", help="Track model: 3d or 2d.")] = None,
        panel_state: Annotated[str, typer.Option("--panel-state", help="uncracked, cracked_short or cracked_long.")] = "uncracked",
        time_step: Annotated[float | None, typer.Option("--time-step", help="Time step, s.")] = None,
        out: Annotated[Path | None, typer.Option("--out", help="Folder for the netCDF result (passage.nc).")] = None,
        json_out: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
        irregularity: Annotated[Path | None, typer.Option(
            "--irregularity", help="Measured profile: CSV x_m,left_m[,right_m] or netCDF (m).")] = None,
        plot: Annotated[Path | None, typer.Option(
            "--plot", help="PNG of the contact forces and the receiver time histories.")] = None,
        check_truncation: Annotated[bool, typer.Option(
            "--check-truncation", help="Rerun with the static correction switched the other way and with 1.5 × modal.fmax; print the changes.")] = False,
    ) -> int:
        """One vehicle passage over the track with a random (or measured, --irregularity) irregularity:
        contact-force statistics over the evaluation (shell) zone, normalised by the static wheel load P_0."""
        from slabtrack.dynamics.passage import check_time_step, run_passage, track_and_basis, truncation_check

        t0 = time.perf_counter()
        v = _check_speed(speed) if speed is not None else None
        cls = _check_class(track_class) if track_class is not None else None
        mdl = _check_model(model)
        state = _check_state(panel_state)
        _check_seed(seed)
        if time_step is not None and not (time_step > 0 and time_step < float("inf")):
            raise SlabtrackInputError("--time-step", f"must be a finite number > 0, got {time_step}")
        cfg = config_from_options(
            config,
            design={"panel_class": panel_class, "t1": t1, "t2": t2},
            simulation={"speed": v, "seed": seed, "model": mdl, "time_step": time_step},
            irregularity={"track_class": cls, "file": str(irregularity) if irregularity is not None else None},
        )
        if irregularity is not None and not irregularity.is_file():
            raise SlabtrackInputError("--irregularity", f"{irregularity}: file not found")
        if cfg.irregularity.file is not None:
            from slabtrack.dynamics.irregularity import check_profile_file

            check_profile_file(cfg.irregularity.file)
        try:
            check_time_step(cfg)  # before any expensive work
        except SlabtrackInputError as err:
            raise SlabtrackInputError("--time-step" if time_step is not None else err.field, err.message) from None
        sim = cfg.simulation
        cfg.materials.concrete_class(cfg.design.panel_class, field="design.panel_class")
        check_output_dir(out, "--out")
        check_cache_dir(cfg)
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
            "speed_kmh": sim.speed * 3.6,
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
            path = passage.save(Path(out) / "passage.nc")
            result["netcdf"] = str(path)
        if plot is not None:
            result["png"] = str(passage.plot(plot))
        if passage.receivers is not None:
            result["receivers"] = passage.receivers.summary()
        if json_out:
            emit_json(result)
        else:
            console.print(
                f"{sim.model} model, class {result['track_class']}, {result['speed_kmh']:g} km/h, seed {sim.seed}, "
                f"{state}: F_max/P0 = {result['max_contact_force_ratio']:.4f}, F_min/P0 = "
                f"{result['min_contact_force_ratio']:.4f}, std/P0 = {result['std_contact_force_ratio']:.4f} "
                f"(P0 = {result['static_wheel_load_N'] / 1e3:.3f} kN, {result['n_modes']} modes, "
                f"{result['wall_time_s']:.1f} s)"
            )
            if check_truncation:
                tr = result["truncation"]
                for name, var in tr["variants"].items():
                    ch = var["relative_change"]
                    console.print(
                        f"{name} ({var['n_modes']} modes): change of max {ch['max_contact_force_ratio'] * 100:+.2f} %, "
                        f"min {ch['min_contact_force_ratio'] * 100:+.2f} %, std {ch['std_contact_force_ratio'] * 100:+.2f} %"
                        + (f"  > {tr['tolerance'] * 100:g} %" if var["exceeds_tolerance"] else ""))
            if out is not None:
                console.print(f"written {result['netcdf']}")
        return 0

    @app.command("contact-study")
    def contact_study_cmd(
        out: Annotated[Path, typer.Option("--out", help="Output folder for the CSV and PNG files.")],
        config: Annotated[Path | None, typer.Option("--config", help="TOML configuration file.")] = None,
        model: Annotated[str, typer.Option("--model", help="Track model: 2d or 3d.")] = "2d",
        realisations: Annotated[int, typer.Option("--realisations", help="Irregularity realisations per case.")] = 5,
        speeds: Annotated[str, typer.Option("--speeds", help="Comma-separated speeds, km/h.")] = "250,300",
        classes: Annotated[str, typer.Option("--classes", help="Track classes, e.g. ABCDE.")] = "ABCDE",
        panel_states: Annotated[str, typer.Option("--panel-states", help="Comma-separated panel states.")] = ",".join(_STATES),
        base_seed: Annotated[int, typer.Option("--seed", help="Seed of realisation 1 (then +1, +2, …).")] = 1,
        yes: Annotated[bool, typer.Option("--yes", help=f"Run more than {MAX_PASSAGES} passages.")] = False,
        json_out: Annotated[bool, typer.Option("--json", help="Print a JSON summary.")] = False,
    ) -> int:
        """Paper Fig. 8 and Tables 6–7: max contact force / P_0 for track classes A–E, speeds and panel
        states over several realisations (CSV + PNG)."""
        from slabtrack.dynamics.contact_study import (
            aggregate_contact_study,
            contact_study_record,
            contact_study_tasks,
        )
        from slabtrack.dynamics.passage import check_time_step, run_passage, track_and_basis

        t0 = time.perf_counter()
        mdl = _check_model(model)
        if realisations < 2:
            raise SlabtrackInputError("--realisations", f"must be ≥ 2 (a standard deviation is reported), got {realisations}")
        _check_seed(base_seed)
        try:
            v_list = [_check_speed(float(s)) * 3.6 for s in speeds.split(",") if s.strip()]
        except ValueError:
            raise SlabtrackInputError("--speeds", f"must be comma-separated numbers, got {speeds!r}") from None
        if not v_list:
            raise SlabtrackInputError("--speeds", "no speed given")
        cls_list = [_check_class(c) for c in classes.replace(",", "") if c.strip()]
        st_list = [_check_state(s.strip()) for s in panel_states.split(",") if s.strip()]
        if not cls_list:
            raise SlabtrackInputError("--classes", "no track class given")
        if not st_list:
            raise SlabtrackInputError("--panel-states", "no panel state given")
        if len(set(v_list)) != len(v_list) or len(set(cls_list)) != len(cls_list) or len(set(st_list)) != len(st_list):
            raise SlabtrackInputError("--speeds", "speeds, classes and panel states must each be distinct")
        n_passages = realisations * len(v_list) * len(cls_list) * len(st_list)
        _check_seed(base_seed + realisations - 1, "--seed")
        if not yes and n_passages > MAX_PASSAGES:
            raise SlabtrackInputError("--realisations", f"{realisations} realisations make {n_passages} passages "
                                      f"(more than {MAX_PASSAGES}); pass --yes to run them")
        cfg = config_from_options(config)
        check_time_step(cfg)
        cfg.materials.concrete_class(cfg.design.panel_class, field="design.panel_class")
        check_output_dir(out, "--out")
        check_cache_dir(cfg)
        tasks = contact_study_tasks(speeds_kmh=v_list, classes=cls_list, panel_states=st_list,
                                    realisations=realisations, base_seed=base_seed, model=mdl)
        records = []
        with progress_bar("contact study", len(tasks)) as advance:
            for task in tasks:
                tb = track_and_basis(cfg, task["panel_state"], mdl)
                kw = {k: v for k, v in task.items() if k != "realisation"}
                p = run_passage(cfg, **kw, track_basis=tb, n_chunks=1)
                records.append(contact_study_record(p, task))
                advance(1)
        study = aggregate_contact_study(records)
        out = Path(out)
        runs_csv, summary_csv = study.to_csv(out)
        png = study.plot(out / "fig8_contact_force.png")
        summary = {"runs_csv": str(runs_csv), "summary_csv": str(summary_csv), "png": str(png),
                   "n_passages": len(records), "wall_time_s": time.perf_counter() - t0, "groups": study.groups()}
        if json_out:
            emit_json(summary)
        else:
            console.print(f"{len(records)} passages; written {runs_csv}, {summary_csv}, {png}")
        return 0
