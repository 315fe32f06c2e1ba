"""Dynamic studies of paper §5.2: one passage as a pure function, and the contact-force study of
Fig. 8 and Tables 6–7 (docs/dynamics.md, Model; docs/stress.md, Model; docs/verification.md, Reference values).

* :func:`run_passage` ``(config, track_class, speed, seed, panel_state, model) -> Passage`` builds (or
  reuses) the track and its modal basis, generates the irregularity and runs the modal simulation.
  It is self-contained, so each passage can be one dask task.
* :func:`contact_study_tasks` lists the passages of the study; :func:`contact_study_record` reduces
  a passage to one row; :func:`aggregate_contact_study` turns the rows into a :class:`ContactStudy`
  (Fig. 8: mean F_max/P_0 over the realisations; Tables 6–7: std of the maxima / their mean) with
  ``to_csv`` and ``plot``.  :func:`run_contact_study` does all of it with any ``map``.

Realisation i uses seed ``base_seed + i`` for every class, speed and panel state, so that "only the
magnitude of the irregularity changes between the track classes" [paper §5.2].
Panel states (paper §5.2, docs/stress.md, Model): ``uncracked``, ``cracked_short`` (E_c, equivalent thickness),
``cracked_long`` (E_c,eff and its equivalent thickness), from :mod:`slabtrack.rc.equivalent`.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import numpy as np

from slabtrack.caches import ProcessCache
from slabtrack.config import SlabtrackConfig
from slabtrack.dynamics.interaction import Passage, RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import irregularity_from_config
from slabtrack.dynamics.receivers import receiver_dofs, receiver_histories
from slabtrack.dynamics.settlement import settled_irregularity
from slabtrack.dynamics.vehicle import VehicleModel, build_bogie, build_half_bogie_2d, build_moving_load
from slabtrack.dynamics.wheel_defects import wheel_defects_for
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.model import rail_section
from slabtrack.types import PANEL_STATES, TRACK_CLASSES

#: (TrackModel, ModalBasis) per design: a worker seldom alternates between more; a 3D entry is ≈ 1 GB.
_TRACK_CACHE = ProcessCache("dynamics.track_and_basis", maxsize=4)


def _check_state(panel_state: str) -> None:
    if panel_state not in PANEL_STATES:
        raise SlabtrackInputError("panel_state", f"must be one of {', '.join(PANEL_STATES)}, got {panel_state!r}")


def _check_model(model: str) -> None:
    if model not in ("2d", "3d"):
        raise SlabtrackInputError("model", f"must be 2d or 3d, got {model!r}")


def panel_properties(config: SlabtrackConfig, panel_state: str) -> tuple[float | None, float | None, float | None]:
    """(E, t, density) of the equivalent panel (None, None, None for the uncracked design)."""
    _check_state(panel_state)
    if panel_state == "uncracked":
        return None, None, None
    from slabtrack.rc.equivalent import equivalent_panel_properties

    p = equivalent_panel_properties(config, panel_state)
    return p.E, p.t, p.density


def build_track(config: SlabtrackConfig, panel_state: str = "uncracked", model: str | None = None):
    """The track model of ``config`` with the panel in ``panel_state`` (2D beams or 3D shells; ``model``
    None: ``config.simulation.model``, the one default of the API and the CLI, 3D)."""
    model = config.simulation.model if model is None else model
    _check_model(model)
    if config.track.base == "rigid":
        if panel_state != "uncracked":
            raise SlabtrackInputError("panel_state", "the rigid-base track has no panel (use uncracked)")
        from slabtrack.fe.rigid_base import build_rigid_base_track

        return build_rigid_base_track(config, n_rails=1 if model == "2d" else 2)
    E, t, rho = panel_properties(config, panel_state)
    if model == "3d":
        from slabtrack.fe.track3d import build_track3d

        return build_track3d(config, panel_E=E, panel_t=t)
    from slabtrack.fe.track2d import build_track2d

    if E is not None:
        cls = config.design.panel_class
        config = config.updated({"design": {"t1": t}, "materials": {"concrete": {cls: {"E_cm": E, "density": rho}}}})
    return build_track2d(config)


def track_and_basis(config: SlabtrackConfig, panel_state: str = "uncracked", model: str | None = None, progress=None):
    """(TrackModel, ModalBasis), memoised in this process (the basis is also cached on disk by
    :func:`slabtrack.modal.solve.modal_basis`).  Panel and roadbed receivers (``[[output.receivers]]``)
    add the DOFs they read to the basis (``keep_dofs``: another cache entry, the same modes)."""
    from slabtrack.modal.solve import modal_basis

    model = config.simulation.model if model is None else model  # the one default (3D)
    config = defect_settings(config)
    key = json.dumps([config.model_dump(mode="json", exclude={"simulation", "irregularity", "vehicle", "study"}),
                      panel_state, model], sort_keys=True, default=str)
    if key not in _TRACK_CACHE:
        track = build_track(config, panel_state, model)
        keep = receiver_dofs(track, config) if config.output.receivers else None
        basis = modal_basis(track, config.modal, keep_dofs=keep if keep is not None and keep.size else None,
                            progress=progress)
        _TRACK_CACHE[key] = (track, basis)
    return _TRACK_CACHE[key]


def vehicle_for(config: SlabtrackConfig, model: str) -> VehicleModel:
    """The 11-DOF bogie on the 3D track, the one-rail half bogie on the 2D (half-track) model; with
    ``vehicle.type = "moving_load"`` a constant load per rail (:func:`~slabtrack.dynamics.vehicle.build_moving_load`)."""
    _check_model(model)
    if config.vehicle.type == "moving_load":
        return build_moving_load(config.vehicle, 1 if model == "2d" else 2)
    return build_bogie(config.vehicle) if model == "3d" else build_half_bogie_2d(config.vehicle)


def evaluation_zone(track, config: SlabtrackConfig) -> tuple[float, float]:
    """The shell zone of a 3D model (``track.layout.shell_x``); otherwise the middle
    ``shell_panels`` panels of the layout (the zone that would be shells) [assumption]."""
    lay = track.layout
    if lay is not None and lay.shell_x[1] > lay.shell_x[0]:
        return float(lay.shell_x[0]), float(lay.shell_x[1])
    x = track.rails[0].x
    L = config.track.layout
    zone = L.shell_panels * L.seats_per_panel * L.seat_spacing
    mid = 0.5 * (x[0] + x[-1])
    if zone <= 0:
        zone = (x[-1] - x[0]) / 3
    return float(mid - zone / 2), float(mid + zone / 2)


def max_time_step(config: SlabtrackConfig) -> float:
    """Largest accepted step: ``max_time_step_fraction`` / modal.fmax (one tenth of the period of the
    highest retained mode by default)."""
    return config.simulation.max_time_step_fraction / config.modal.fmax


def check_time_step(config: SlabtrackConfig) -> None:
    h, hmax = config.simulation.time_step, max_time_step(config)
    if h > hmax * (1 + 1e-12):
        raise SlabtrackInputError(
            "simulation.time_step",
            f"{h:g} s is above the limit {hmax:g} s ({config.simulation.max_time_step_fraction:g} of the "
            f"period of the highest retained mode, {config.modal.fmax:g} Hz)",
        )


def passage_geometry(config: SlabtrackConfig, track, vehicle: VehicleModel, speed: float) -> RunGeometry:
    """Run-in over the beam zone, evaluation over :func:`statistics_zone` (the shell zone by default)."""
    if not speed > 0:
        raise SlabtrackInputError("speed", f"must be > 0, got {speed}")
    sim = config.simulation
    z0, z1 = evaluation_zone(track, config)
    x_start = z0 - sim.run_in
    rail_x = track.rails[0].x
    x_start = max(x_start, rail_x[0] - vehicle.contact_offset.min() + 0.05)
    duration = sim.duration if sim.duration is not None else (z1 - vehicle.contact_offset.min() - x_start) / speed
    x_end = x_start + speed * duration + vehicle.contact_offset.max()
    if x_end > rail_x[-1]:
        duration = (rail_x[-1] - 0.05 - vehicle.contact_offset.max() - x_start) / speed
    return RunGeometry(speed=speed, x_start=x_start, duration=duration, time_step=sim.time_step,
                       eval_zone=statistics_zone(track, config), t_eval_min=sim.t_eval_min,
                       eta_stride=sim.eta_stride)


def statistics_zone(track, config: SlabtrackConfig) -> tuple[float, float] | None:
    """The x-range of the contacts whose samples enter the statistics (``simulation.evaluation``):
    ``shell_zone`` — :func:`evaluation_zone` (default); ``middle`` — the middle third of the model;
    ``whole`` — None, every sample of the simulated history (docs/dynamics.md, "Evaluation window")."""
    mode = config.simulation.evaluation
    if mode == "whole":
        return None
    if mode == "middle":
        x = track.rails[0].x
        third = (x[-1] - x[0]) / 3
        return float(x[0] + third), float(x[-1] - third)
    return evaluation_zone(track, config)


def defect_default_position(track, config: SlabtrackConfig) -> float:
    """Where a wheel defect without ``position`` first touches the rail: the middle of the evaluation
    window (:func:`statistics_zone`; the shell zone for ``evaluation = "whole"``), m."""
    zone = statistics_zone(track, config) or evaluation_zone(track, config)
    return 0.5 * (zone[0] + zone[1])


def defect_phase_shifts(config: SlabtrackConfig) -> list[float]:
    """Shifts (m) of the wheel defects over one seat spacing, ``vehicle.defect_phases`` of them
    (0, s/n, …): the impact's place relative to the rail seats changes its peak (docs/dynamics.md,
    "Wheel defects"); [0.0] without defects."""
    if not config.vehicle.wheel_defects:
        return [0.0]
    n = int(config.vehicle.defect_phases)
    s = float(config.track.layout.seat_spacing)
    return [k * s / n for k in range(n)]


def run_passage(
    config: SlabtrackConfig,
    track_class: str,
    speed: float,
    seed: int,
    panel_state: str = "uncracked",
    model: str | None = None,
    *,
    track_basis: tuple[Any, Any] | None = None,
    progress: Callable[[int], None] | None = None,
    n_chunks: int = 20,
    defect_shift: float = 0.0,
) -> Passage:
    """One passage (speed in m/s) of the bogie over the track of ``config`` with a random
    irregularity of ``track_class`` from ``seed``; returns the :class:`Passage` (modal coordinates
    included for stress recovery).  ``track_basis`` reuses a prebuilt (TrackModel, ModalBasis);
    ``model`` None is ``config.simulation.model`` (3D unless the config says 2d).
    ``defect_shift`` (m) moves every wheel defect along the track (:func:`defect_phase_shifts`)."""
    if track_class not in TRACK_CLASSES:
        raise SlabtrackInputError("track_class", f"unknown track class {track_class!r} (expected A–E)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise SlabtrackInputError("seed", f"must be an integer, got {seed!r}")
    if not speed > 0:
        raise SlabtrackInputError("speed", f"must be > 0, got {speed}")
    _check_state(panel_state)
    model = config.simulation.model if model is None else model  # the one default (3D)
    _check_model(model)
    config = defect_settings(config, speed)
    check_time_step(config)
    track, basis = track_basis if track_basis is not None else track_and_basis(config, panel_state, model)
    vehicle = vehicle_for(config, model)
    geo = passage_geometry(config, track, vehicle, speed)
    rail_x = track.rails[0].x
    irr = irregularity_from_config(config.irregularity, seed=int(seed), track_class=track_class, speed=speed,
                                   n_rails=len(track.rails), x_range=(float(rail_x[0]), float(rail_x[-1])))
    irr = settled_irregularity(irr, track, config)  # + the settled rail (track.foundation.settlement)
    rs = rail_section(track, config)
    inputs = {
        "config": config.model_dump(mode="json"),
        "track_class": track_class,
        "speed_m_s": speed,
        "panel_state": panel_state,
        "model": model,
        "irregularity_sd_m": irr.target_sd,
        "irregularity_scaling": (irr.meta or {}).get("scaling"),
        "realised_sd_m": (irr.meta or {}).get("realised_sd_m"),
        "irregularity_meta": irr.meta,
        "evaluation": config.simulation.evaluation,
        "geometry": {"x_start": geo.x_start, "duration": geo.duration, "time_step": geo.time_step,
                     "eval_zone": list(geo.eval_zone or ()), "evaluation": config.simulation.evaluation},
        "modal": {"n_modes": basis.n_modes, "cache_key": basis.meta.get("cache_key")},
        "integrator": "exponential (first-order hold) modal + Newmark vehicle + Newton on Hertz",
    }
    defects = wheel_defects_for(config.vehicle, vehicle.contact_offset, vehicle.contact_rail_side,
                                defect_default_position(track, config), defect_shift)
    if defects is not None:
        inputs["wheel_defects"] = {"shift_m": defect_shift, "sites": [vars(s) for s in defects.sites]}
    passage = simulate_modal(basis, vehicle, irr, geo, rail_section=rs,
                             rail_y=[rl.y for rl in track.rails], backend=config.simulation.backend,
                             progress=progress, n_chunks=n_chunks, inputs=inputs, seed=int(seed),
                             static_correction=config.modal.static_correction, rails_dofs=track.rails,
                             defects=defects)
    if config.output.receivers:
        passage.receivers = receiver_histories(track, config, basis, passage)
    return passage


#: Modal cut-off of a run with wheel defects, Hz (docs/dynamics.md, "Wheel defects": on the 2D track the
#: P1 of a 50 mm rounded flat at 250 km/h changes by −3.0 % from 3000 to 4500 Hz and −0.5 % from 5000 to
#: 7500 Hz, and lies 0.55 % from the full-FE value at 5000 Hz).
DEFECT_FMAX_HZ = 5000.0
#: Time steps over the passage of the shortest flat (its length over the speed) at least.
DEFECT_STEPS_PER_FLAT = 20


def defect_settings(config: SlabtrackConfig, speed: float | None = None) -> SlabtrackConfig:
    """The config of a run with wheel defects (``config`` itself without): modal cut-off
    max(``modal.fmax``, :data:`DEFECT_FMAX_HZ`) and time step min(``simulation.time_step``,
    ``max_time_step_fraction``/fmax, L_min/(:data:`DEFECT_STEPS_PER_FLAT` V)) with L_min the shortest flat and
    V = ``speed`` (m/s; not applied when None).  Applied by :func:`track_and_basis` and :func:`run_passage`
    (so also over ``dynamic_design.quick_overrides``); idempotent.  The static correction stays as configured."""
    vc = config.vehicle
    if not vc.wheel_defects:
        return config
    fmax = max(float(config.modal.fmax), DEFECT_FMAX_HZ)
    h = min(float(config.simulation.time_step), config.simulation.max_time_step_fraction / fmax)
    flats = [float(d.length) for d in vc.wheel_defects if d.type == "flat"]
    if flats and speed is not None:
        h = min(h, min(flats) / (DEFECT_STEPS_PER_FLAT * speed))
    changes: dict[str, Any] = {}
    if fmax != config.modal.fmax:
        changes["modal"] = config.modal.model_copy(update={"fmax": fmax})
    if h < config.simulation.time_step:
        unit = 10.0 ** (np.floor(np.log10(h)) - 1)  # rounded down to two significant digits
        step = float(np.floor(h / unit * (1 + 1e-12)) * unit)
        changes["simulation"] = config.simulation.model_copy(update={"time_step": step})
    # a copy, not a re-validation: the values are within the fields' limits by construction, and the user
    # should not see the "unusual value" warning of a cut-off the rule chose
    return config.model_copy(update=changes) if changes else config


def run_passage_worst_phase(config: SlabtrackConfig, track_class: str, speed: float, seed: int, panel_state: str = "uncracked",
                           model: str = "2d", **kwargs: Any) -> Passage:
    """:func:`run_passage` at every defect shift of :func:`defect_phase_shifts` (one run without defects),
    returning the passage with the largest F_max/P_0 over the evaluation window (the worst phase of this
    realisation); ``inputs["defect_phase_sweep"]`` records the shifts (m) and their F_max/P_0."""
    shifts = defect_phase_shifts(config)
    runs = [run_passage(config, track_class, speed, seed, panel_state, model, defect_shift=s, **kwargs) for s in shifts]
    ratios = [p.summary()["max_contact_force_ratio"] for p in runs]
    worst = runs[int(np.argmax(ratios))]
    if len(runs) > 1:
        worst.inputs["defect_phase_sweep"] = {"shifts_m": shifts, "max_contact_force_ratio": ratios}
    return worst


#: Statistic changes above this (relative) count as "the truncation matters" (docs/dynamics.md).
TRUNCATION_TOLERANCE = 0.005


def truncation_check(config: SlabtrackConfig, track_class: str, speed: float, seed: int, panel_state: str = "uncracked",
                     model: str | None = None, *, reference: Passage | None = None,
                     fmax_factor: float = 1.5) -> dict[str, Any]:
    """Modal truncation made visible: the passage rerun (same irregularity) with the static correction
    of the truncated modes switched the other way (``static_correction`` when ``config`` has it off,
    ``no_static_correction`` when on, the default) and with ``fmax_factor`` × ``modal.fmax`` (same
    correction setting as ``config``); per variant the relative change of max/min/std of F/P_0 against
    ``reference`` (the run of ``config``; computed if None) and whether any exceeds
    :data:`TRUNCATION_TOLERANCE`."""
    if not fmax_factor > 1:
        raise SlabtrackInputError("fmax_factor", f"must be > 1, got {fmax_factor}")
    auto = defect_settings(config, speed)  # with wheel defects the variants start from the automatic settings
    automatic = None if auto is config else {"fmax_hz": auto.modal.fmax, "time_step_s": auto.simulation.time_step,
                                             "rule": "wheel defects (docs/dynamics.md, Wheel defects)"}
    config = auto
    ref = reference or run_passage(config, track_class, speed, seed, panel_state, model, n_chunks=1)
    keys = ("max_contact_force_ratio", "min_contact_force_ratio", "std_contact_force_ratio")
    base = ref.summary()
    sc = bool(config.modal.static_correction)
    variants = {"no_static_correction" if sc else "static_correction":
                config.updated({"modal": {"static_correction": not sc}})}
    variants[f"fmax_x{fmax_factor:g}"] = config.updated({"modal": {"fmax": fmax_factor * config.modal.fmax}})
    out: dict[str, Any] = {"reference": {k: base[k] for k in keys}, "tolerance": TRUNCATION_TOLERANCE,
                           "fmax_hz": config.modal.fmax, "static_correction": sc, "variants": {}}
    if automatic is not None:
        out["automatic_settings"] = automatic
        variants["time_step_half"] = config.updated({"simulation": {"time_step": 0.5 * config.simulation.time_step}})
        keys += ("p1_N", "p2_N")
        base |= _impact_maxima(ref)
        out["reference"] = {k: base[k] for k in keys}
    for name, cfg in variants.items():
        p = run_passage(cfg, track_class, speed, seed, panel_state, model, n_chunks=1)
        s = p.summary() | (_impact_maxima(p) if automatic is not None else {})
        change = {k: (s[k] / base[k] - 1.0) if base[k] else float("nan") for k in keys}
        out["variants"][name] = {"n_modes": p.n_modes, **{k: s[k] for k in keys}, "relative_change": change,
                                 "static_correction": bool(cfg.modal.static_correction),
                                 "exceeds_tolerance": bool(any(abs(c) > TRUNCATION_TOLERANCE for c in change.values()))}
    return out


def _impact_maxima(passage: Passage) -> dict[str, float]:
    from slabtrack.dynamics.impacts import impact_summary

    imp = impact_summary(passage)
    return {k: float("nan") if imp[k] is None else float(imp[k]) for k in ("p1_N", "p2_N")}
