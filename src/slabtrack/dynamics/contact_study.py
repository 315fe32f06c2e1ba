"""The contact-force study of paper Fig. 8 and Tables 6–7: the passages of the study, one row per
passage, and the aggregates (mean F_max/P_0 over the realisations; std of the maxima over their mean).

* :func:`contact_study_tasks` lists the passages of the study; :func:`contact_study_record` reduces
  a passage to one row; :func:`aggregate_contact_study` turns the rows into a :class:`ContactStudy`
  with ``to_csv`` and ``plot``.  :func:`run_contact_study` does all of it with any ``map``.

Realisation i uses seed ``base_seed + i`` for every class, speed and panel state, so that "only the
magnitude of the irregularity changes between the track classes" [paper §5.2].
"""


from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack import paper
from slabtrack import statistics as st
from slabtrack.config import SlabtrackConfig
from slabtrack.dynamics.interaction import Passage
from slabtrack.dynamics.passage import run_passage_worst_phase
from slabtrack.io.figures import save_png
from slabtrack.io.tables import write_csv
from slabtrack.types import PANEL_STATES, TRACK_CLASSES

DAF_EN16432 = 1.5





def contact_study_tasks(
    *,
    speeds_kmh: Iterable[float] = (250.0, 300.0),
    classes: Iterable[str] = TRACK_CLASSES,
    panel_states: Iterable[str] = PANEL_STATES,
    realisations: int = 5,
    base_seed: int = 1,
    model: str = "3d",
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
    } | _impact_columns(passage)


def _impact_columns(passage: Passage) -> dict[str, Any]:
    """P1, P2 (N) and the worst defect shift (m) of a passage over wheel defects; nothing without defects."""
    if passage.defects is None:
        return {}
    from slabtrack.dynamics.impacts import impact_summary

    imp = impact_summary(passage)
    nan = float("nan")
    return {"p1_N": nan if imp["p1_N"] is None else imp["p1_N"], "p2_N": nan if imp["p2_N"] is None else imp["p2_N"],
            "defect_shift_m": passage.inputs.get("wheel_defects", {}).get("shift_m", 0.0)}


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
            published = paper.TABLES_6_7.get((int(round(v)), state), {}).get(cls)
            nan2 = [float("nan"), float("nan")]
            # 90 % sampling intervals for n realisations (slabtrack.statistics, docs/dynamics.md)
            cv_ci = list(st.std_over_mean_interval(m)) if m.size > 1 else nan2
            mean_ci = list(st.mean_interval(m)) if m.size > 1 else nan2
            out.append({"model": model, "panel_state": state, "speed_kmh": v, "track_class": cls,
                        "n": int(m.size), "mean_max_ratio": float(m.mean()), "mean_max_ratio_ci90": mean_ci,
                        "max_max_ratio": float(m.max()), "std_over_mean": sd / float(m.mean()),
                        "std_over_mean_ci90": cv_ci, "paper_std_over_mean": published})
            rows = [r for r in self.records if "p1_N" in r
                    and (r["model"], r["panel_state"], r["speed_kmh"], r["track_class"]) == (model, state, v, cls)]
            if rows:  # wheel defects: the worst phase's P1, P2 per realisation, mean and maximum
                for k in ("p1_N", "p2_N"):
                    vals = np.array([r[k] for r in rows], dtype=float)
                    out[-1] |= {f"mean_{k}": float(np.mean(vals)), f"max_{k}": float(np.max(vals)),
                                f"mean_{k}_ci90": list(st.mean_interval(vals)) if vals.size > 1 else nan2}
        return out

    def to_csv(self, folder: str | Path) -> tuple[Path, Path]:
        """``contact_study_runs.csv`` (one row per passage) and ``contact_study_summary.csv``
        (Fig. 8 means and Tables 6–7 beside the paper's values, with the 90 % intervals as
        ``*_ci90_low`` / ``*_ci90_high``); written atomically."""
        folder = Path(folder)
        return (_write_rows(folder / "contact_study_runs.csv", self.records),
                _write_rows(folder / "contact_study_summary.csv", self.groups()))

    def plot(self, path: str | Path | None = None, *, ax=None):
        """Fig. 8: mean F_max/P_0 per track class, one line per speed and panel state, DAF 1.5 line.

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there (PNG); None: only return it.
        ax : matplotlib.axes.Axes, optional
            Draw into this axes (e.g. in a notebook) instead of a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (``ax.figure`` when ``ax`` is given); the backend is never switched.
        """
        from slabtrack.io.figures import subplots

        g = self.groups()
        fig, ax = subplots(figsize=(6.5, 4.2)) if ax is None else (ax.figure, ax)
        styles = {"uncracked": "-", "cracked_short": "--", "cracked_long": ":"}
        markers = {250.0: "o", 300.0: "s"}
        colours = {250.0: "C0", 300.0: "C3"}
        for state in PANEL_STATES:
            for v in sorted({r["speed_kmh"] for r in g}):
                rows = [r for r in g if r["panel_state"] == state and r["speed_kmh"] == v]
                if not rows:
                    continue
                rows.sort(key=lambda r: r["track_class"])
                y = np.array([r["mean_max_ratio"] for r in rows])
                ci = np.array([r["mean_max_ratio_ci90"] for r in rows])
                ax.errorbar([r["track_class"] for r in rows], y, yerr=[y - ci[:, 0], ci[:, 1] - y], capsize=2,
                            linestyle=styles[state], marker=markers.get(v, "^"), color=colours.get(v),
                        label=f"{v:g} km/h, {state.replace('cracked_short', 'cracked st').replace('cracked_long', 'cracked lt')}")
        ax.axhline(DAF_EN16432, color="k", lw=1.0)
        ax.text(0.02, DAF_EN16432 + 0.005, "DAF 1.5 (EN 16432-2)", transform=ax.get_yaxis_transform())
        ax.set_xlabel("track class (EN 13848-6)")
        ax.set_ylabel("mean max contact force / P$_0$")
        models = sorted({r["model"] for r in g})
        ax.set_title(f"Fig. 8 reproduction ({', '.join(models)} model; bars: 90 % interval of the mean)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        if path is not None:
            save_png(fig, path, dpi=130)
        return fig


def _write_rows(path: Path, rows: list[dict[str, Any]]) -> Path:
    rows = [_flat(r) for r in rows]
    cols = list(rows[0].keys()) if rows else []
    return write_csv(path, cols, ([r[c] for c in cols] for r in rows))


def _flat(row: dict[str, Any]) -> dict[str, Any]:
    """Two-element interval columns as ``<name>_low`` and ``<name>_high``."""
    out: dict[str, Any] = {}
    for k, v in row.items():
        if isinstance(v, (list, tuple)) and len(v) == 2:
            out[f"{k}_low"], out[f"{k}_high"] = float(v[0]), float(v[1])
        else:
            out[k] = v
    return out


def aggregate_contact_study(records: Iterable[dict[str, Any]]) -> ContactStudy:
    """The study from the rows of :func:`contact_study_record` (e.g. gathered from dask tasks)."""
    return ContactStudy(list(records))


def run_contact_study(
    config: SlabtrackConfig,
    *,
    model: str | None = None,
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
    model = config.simulation.model if model is None else model  # the one default (3D)
    for task in contact_study_tasks(speeds_kmh=speeds_kmh, classes=classes, panel_states=panel_states,
                                    realisations=realisations, base_seed=base_seed, model=model):
        kwargs = {k: v for k, v in task.items() if k != "realisation"}
        p = run_passage_worst_phase(config, **kwargs, n_chunks=1)
        records.append(contact_study_record(p, task))
        if progress is not None:
            progress(1)
    return aggregate_contact_study(records)
