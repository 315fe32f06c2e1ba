"""Dynamic studies of paper §5.2: one passage as a pure function, and the contact-force study of
Fig. 8 and Tables 6–7 (spec dynamic_model.md §7–9).

* :func:`run_passage` ``(config, track_class, speed, seed, panel_state, model) -> Passage`` builds (or
  reuses) the track and its modal basis, generates the irregularity and runs the modal simulation.
  It is self-contained, so each passage can be one dask task.
* :func:`contact_study_tasks` lists the passages of the study; :func:`contact_study_record` reduces
  a passage to one row; :func:`aggregate_contact_study` turns the rows into a :class:`ContactStudy`
  (Fig. 8: mean F_max/P_0 over the realisations; Tables 6–7: std of the maxima / their mean) with
  ``to_csv`` and ``plot``.  :func:`run_contact_study` does all of it with any ``map``.

Realisation i uses seed ``base_seed + i`` for every class, speed and panel state, so that "only the
magnitude of the irregularity changes between the track classes" [paper §5.2].
Panel states (paper §5.2, spec §8): ``uncracked``, ``cracked_short`` (E_c, equivalent thickness),
``cracked_long`` (E_c,eff and its equivalent thickness), from :mod:`slabtrack.rc.equivalent`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.errors import SlabtrackInputError
from slabtrack.interaction import Passage, RunGeometry, simulate_modal
from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.figures import save_png
from slabtrack.irregularity import TRACK_CLASSES, generate
from slabtrack.vehicle import VehicleModel, build_bogie, build_half_bogie_2d

PANEL_STATES = ("uncracked", "cracked_short", "cracked_long")
DAF_EN16432 = 1.5

#: Paper Tables 6 and 7: std/mean of the five maximum contact forces, per (speed km/h, state, class).
PAPER_TABLES_6_7: dict[tuple[int, str], dict[str, float]] = {
    (250, "uncracked"): {"A": 0.027, "B": 0.035, "C": 0.050, "D": 0.062, "E": 0.069},
    (250, "cracked_short"): {"A": 0.026, "B": 0.034, "C": 0.049, "D": 0.059, "E": 0.067},
    (250, "cracked_long"): {"A": 0.028, "B": 0.036, "C": 0.051, "D": 0.062, "E": 0.069},
    (300, "uncracked"): {"A": 0.020, "B": 0.028, "C": 0.037, "D": 0.045, "E": 0.050},
    (300, "cracked_short"): {"A": 0.016, "B": 0.022, "C": 0.030, "D": 0.038, "E": 0.041},
    (300, "cracked_long"): {"A": 0.021, "B": 0.028, "C": 0.040, "D": 0.048, "E": 0.054},
}

_TRACK_CACHE: dict[str, tuple[Any, Any]] = {}


def _check_state(panel_state: str) -> None:
    if panel_state not in PANEL_STATES:
        raise SlabtrackInputError("panel_state", f"must be one of {', '.join(PANEL_STATES)}, got {panel_state!r}")


def _check_model(model: str) -> None:
    if model not in ("2d", "3d"):
        raise SlabtrackInputError("model", f"must be 2d or 3d, got {model!r}")


def panel_properties(config, panel_state: str) -> tuple[float | None, float | None, float | None]:
    """(E, t, density) of the equivalent panel (None, None, None for the uncracked design)."""
    _check_state(panel_state)
    if panel_state == "uncracked":
        return None, None, None
    from slabtrack.rc.equivalent import equivalent_panel_properties

    p = equivalent_panel_properties(config, panel_state)
    return p.E, p.t, p.density


def build_track(config, panel_state: str = "uncracked", model: str = "2d"):
    """The track model of ``config`` with the panel in ``panel_state`` (2D beams or 3D shells)."""
    _check_model(model)
    E, t, rho = panel_properties(config, panel_state)
    if model == "3d":
        from slabtrack.fe.track3d import build_track3d

        return build_track3d(config, panel_E=E, panel_t=t)
    from slabtrack.fe.track2d import build_track2d

    if E is not None:
        cls = config.design.panel_class
        config = config.updated({"design": {"t1": t}, "materials": {"concrete": {cls: {"E_cm": E, "density": rho}}}})
    return build_track2d(config)


def track_and_basis(config, panel_state: str = "uncracked", model: str = "2d", progress=None):
    """(TrackModel, ModalBasis), memoised in this process (the basis is also cached on disk by
    :func:`slabtrack.modal.solve.modal_basis`)."""
    from slabtrack.modal.solve import modal_basis

    key = json.dumps([config.model_dump(mode="json", exclude={"simulation", "irregularity", "vehicle", "study"}),
                      panel_state, model], sort_keys=True, default=str)
    if key not in _TRACK_CACHE:
        track = build_track(config, panel_state, model)
        basis = modal_basis(track, config.modal, progress=progress)
        _TRACK_CACHE[key] = (track, basis)
    return _TRACK_CACHE[key]


def vehicle_for(config, model: str) -> VehicleModel:
    """The 11-DOF bogie on the 3D track, the one-rail half bogie on the 2D (half-track) model."""
    _check_model(model)
    return build_bogie(config.vehicle) if model == "3d" else build_half_bogie_2d(config.vehicle)


def evaluation_zone(track, config) -> tuple[float, float]:
    """The shell zone of a 3D model (``parts['layout']['shell_x']``); otherwise the middle
    ``shell_panels`` panels of the layout (the zone that would be shells) [assumption]."""
    lay = track.parts.get("layout", {}) if isinstance(track.parts, dict) else {}
    if "shell_x" in lay and lay["shell_x"][1] > lay["shell_x"][0]:
        return float(lay["shell_x"][0]), float(lay["shell_x"][1])
    x = track.rails[0].x
    L = config.track.layout
    zone = L.shell_panels * L.seats_per_panel * L.seat_spacing
    mid = 0.5 * (x[0] + x[-1])
    if zone <= 0:
        zone = (x[-1] - x[0]) / 3
    return float(mid - zone / 2), float(mid + zone / 2)


def max_time_step(config) -> float:
    """Largest accepted step: ``max_time_step_fraction`` / modal.fmax (one tenth of the period of the
    highest retained mode by default)."""
    return config.simulation.max_time_step_fraction / config.modal.fmax


def check_time_step(config) -> None:
    h, hmax = config.simulation.time_step, max_time_step(config)
    if h > hmax * (1 + 1e-12):
        raise SlabtrackInputError(
            "simulation.time_step",
            f"{h:g} s is above the limit {hmax:g} s ({config.simulation.max_time_step_fraction:g} of the "
            f"period of the highest retained mode, {config.modal.fmax:g} Hz)",
        )


def passage_geometry(config, track, vehicle: VehicleModel, speed: float) -> RunGeometry:
    """Run-in over the beam zone, evaluation over the shell zone (spec §6, last bullet)."""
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
                       eval_zone=(z0, z1), t_eval_min=sim.t_eval_min, eta_stride=sim.eta_stride)


def _rail_props(track, config) -> tuple[float, float]:
    rail = track.parts.get("rail", {}) if isinstance(track.parts, dict) else {}
    return float(rail.get("EI", config.track.rail.EI)), float(rail.get("kappa_GA", config.track.rail.kappa_GA))


def run_passage(
    config,
    track_class: str,
    speed: float,
    seed: int,
    panel_state: str = "uncracked",
    model: str = "2d",
    *,
    track_basis: tuple[Any, Any] | None = None,
    progress: Callable[[int], None] | None = None,
    n_chunks: int = 20,
) -> Passage:
    """One passage (speed in m/s) of the bogie over the track of ``config`` with a random
    irregularity of ``track_class`` from ``seed``; returns the :class:`Passage` (modal coordinates
    included for stress recovery).  ``track_basis`` reuses a prebuilt (TrackModel, ModalBasis)."""
    if track_class not in TRACK_CLASSES:
        raise SlabtrackInputError("track_class", f"unknown track class {track_class!r} (expected A–E)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise SlabtrackInputError("seed", f"must be an integer, got {seed!r}")
    if not speed > 0:
        raise SlabtrackInputError("speed", f"must be > 0, got {speed}")
    _check_state(panel_state)
    _check_model(model)
    check_time_step(config)
    track, basis = track_basis if track_basis is not None else track_and_basis(config, panel_state, model)
    vehicle = vehicle_for(config, model)
    geo = passage_geometry(config, track, vehicle, speed)
    rail_x = track.rails[0].x
    irr = generate(config.irregularity, seed=int(seed), track_class=track_class, speed=speed,
                   n_rails=len(track.rails), scale_range=(float(rail_x[0]), float(rail_x[-1])))
    EI, kGA = _rail_props(track, config)
    inputs = {
        "config": config.model_dump(mode="json"),
        "track_class": track_class,
        "speed_m_s": speed,
        "panel_state": panel_state,
        "model": model,
        "irregularity_sd_m": irr.target_sd,
        "geometry": {"x_start": geo.x_start, "duration": geo.duration, "time_step": geo.time_step,
                     "eval_zone": list(geo.eval_zone or ())},
        "modal": {"n_modes": basis.n_modes, "cache_key": basis.meta.get("cache_key")},
        "integrator": "exponential (first-order hold) modal + Newmark vehicle + Newton on Hertz",
    }
    return simulate_modal(basis, vehicle, irr, geo, rail_EI=EI, rail_kappa_GA=kGA,
                          rail_y=[rl.y for rl in track.rails], backend=config.simulation.backend,
                          progress=progress, n_chunks=n_chunks, inputs=inputs, seed=int(seed),
                          static_correction=config.modal.static_correction, rails_dofs=track.rails)


# ---------------------------------------------------------------------------------------------------
# contact-force study (Fig. 8, Tables 6–7)


def contact_study_tasks(
    *,
    speeds_kmh: Iterable[float] = (250.0, 300.0),
    classes: Iterable[str] = TRACK_CLASSES,
    panel_states: Iterable[str] = PANEL_STATES,
    realisations: int = 5,
    base_seed: int = 1,
    model: str = "2d",
) -> list[dict[str, Any]]:
    """Keyword arguments of every :func:`run_passage` call of the study (speed in m/s)."""
    tasks = []
    for state in panel_states:
        for v in speeds_kmh:
            for cls in classes:
                for i in range(realisations):
                    tasks.append({"track_class": cls, "speed": float(v) / 3.6, "seed": base_seed + i,
                                  "panel_state": state, "model": model, "realisation": i})
    return tasks


def contact_study_record(passage: Passage, task: dict[str, Any]) -> dict[str, Any]:
    """One row of the study from a passage."""
    s = passage.summary()
    return {
        "model": task["model"], "panel_state": task["panel_state"], "speed_kmh": round(task["speed"] * 3.6, 6),
        "track_class": task["track_class"], "realisation": task.get("realisation", 0), "seed": task["seed"],
        "max_ratio": s["max_contact_force_ratio"], "min_ratio": s["min_contact_force_ratio"],
        "std_ratio": s["std_contact_force_ratio"], "static_wheel_load_N": s["static_wheel_load_N"],
        "n_modes": s["n_modes"], "wall_time_s": s["wall_time_s"],
    }


@dataclass
class ContactStudy:
    """Rows per passage and the aggregates of Fig. 8 (mean F_max/P_0) and Tables 6–7 (std/mean)."""

    records: list[dict[str, Any]]

    def groups(self) -> list[dict[str, Any]]:
        keys = sorted({(r["model"], r["panel_state"], r["speed_kmh"], r["track_class"]) for r in self.records},
                      key=lambda k: (k[0], PANEL_STATES.index(k[1]), k[2], k[3]))
        out = []
        for model, state, v, cls in keys:
            m = np.array([r["max_ratio"] for r in self.records
                          if (r["model"], r["panel_state"], r["speed_kmh"], r["track_class"]) == (model, state, v, cls)])
            # std of the maxima with ddof = 1 (sample std, Matlab's default) [assumption]
            sd = float(np.std(m, ddof=1)) if m.size > 1 else float("nan")
            paper = PAPER_TABLES_6_7.get((int(round(v)), state), {}).get(cls)
            out.append({"model": model, "panel_state": state, "speed_kmh": v, "track_class": cls,
                        "n": int(m.size), "mean_max_ratio": float(m.mean()), "max_max_ratio": float(m.max()),
                        "std_over_mean": sd / float(m.mean()), "paper_std_over_mean": paper})
        return out

    def to_csv(self, folder: str | Path) -> tuple[Path, Path]:
        """``contact_study_runs.csv`` (one row per passage) and ``contact_study_summary.csv``
        (Fig. 8 means and Tables 6–7 beside the paper's values); written atomically."""
        folder = Path(folder)
        runs = _csv(self.records)
        summary = _csv(self.groups())
        return (write_text_atomic(folder / "contact_study_runs.csv", runs),
                write_text_atomic(folder / "contact_study_summary.csv", summary))

    def plot(self, path: str | Path) -> Path:
        """Fig. 8: mean F_max/P_0 per track class, one line per speed and panel state, DAF 1.5 line."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt


        g = self.groups()
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        styles = {"uncracked": "-", "cracked_short": "--", "cracked_long": ":"}
        markers = {250.0: "o", 300.0: "s"}
        colours = {250.0: "C0", 300.0: "C3"}
        for state in PANEL_STATES:
            for v in sorted({r["speed_kmh"] for r in g}):
                rows = [r for r in g if r["panel_state"] == state and r["speed_kmh"] == v]
                if not rows:
                    continue
                rows.sort(key=lambda r: r["track_class"])
                ax.plot([r["track_class"] for r in rows], [r["mean_max_ratio"] for r in rows],
                        linestyle=styles[state], marker=markers.get(v, "^"), color=colours.get(v),
                        label=f"{v:g} km/h, {state.replace('cracked_short', 'cracked st').replace('cracked_long', 'cracked lt')}")
        ax.axhline(DAF_EN16432, color="k", lw=1.0)
        ax.text(0.02, DAF_EN16432 + 0.005, "DAF 1.5 (EN 16432-2)", transform=ax.get_yaxis_transform())
        ax.set_xlabel("track class (EN 13848-6)")
        ax.set_ylabel("mean max contact force / P$_0$")
        models = sorted({r["model"] for r in g})
        ax.set_title(f"Fig. 8 reproduction ({', '.join(models)} model)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        return save_png(fig, path, dpi=130)


def _csv(rows: list[dict[str, Any]]) -> str:
    if not rows:
        return ""
    cols = list(rows[0].keys())
    lines = [",".join(cols)]
    for r in rows:
        lines.append(",".join("" if r[c] is None else (f"{r[c]:.10g}" if isinstance(r[c], float) else str(r[c]))
                              for c in cols))
    return "\n".join(lines) + "\n"


def aggregate_contact_study(records: Iterable[dict[str, Any]]) -> ContactStudy:
    """The study from the rows of :func:`contact_study_record` (e.g. gathered from dask tasks)."""
    return ContactStudy(list(records))


def read_contact_study(path: str | Path) -> ContactStudy:
    """Reload a study from its ``contact_study_runs.csv``."""
    lines = Path(path).read_text().strip().splitlines()
    cols = lines[0].split(",")
    text = {"model", "panel_state", "track_class"}
    ints = {"realisation", "seed", "n_modes"}
    rows = []
    for line in lines[1:]:
        vals = line.split(",")
        rows.append({c: (v if c in text else int(v) if c in ints else float(v)) for c, v in zip(cols, vals, strict=True)})
    return ContactStudy(rows)


def run_contact_study(
    config,
    *,
    model: str = "2d",
    realisations: int = 5,
    speeds_kmh: Iterable[float] = (250.0, 300.0),
    classes: Iterable[str] = TRACK_CLASSES,
    panel_states: Iterable[str] = PANEL_STATES,
    base_seed: int = 1,
    progress: Callable[[int], None] | None = None,
) -> ContactStudy:
    """Sequential study (the studies engineer may instead map :func:`run_passage` over
    :func:`contact_study_tasks` with dask and call :func:`aggregate_contact_study`)."""
    records = []
    for task in contact_study_tasks(speeds_kmh=speeds_kmh, classes=classes, panel_states=panel_states,
                                    realisations=realisations, base_seed=base_seed, model=model):
        kwargs = {k: v for k, v in task.items() if k != "realisation"}
        p = run_passage(config, **kwargs, n_chunks=1)
        records.append(contact_study_record(p, task))
        if progress is not None:
            progress(1)
    return aggregate_contact_study(records)
