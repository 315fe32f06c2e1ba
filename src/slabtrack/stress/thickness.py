"""Dynamic thickness study (paper Fig. 12, §6; docs/stress.md, Model; docs/verification.md, Reference values / Paper results of Section 5.2).

For each bed modulus k_f and panel thickness t1: the maximum principal stress σ_I of one passage
(track class ``stress.study_track_class``, ``simulation.speed``, ``simulation.seed``) against the mean
flexural tensile strength f_ctm,fl(t1) of paper Eq. 24 (``codes.ec2.f_ctm_fl``).  The panel cracks
where σ_I ≥ f_ctm,fl.  Outputs:

* ``crack_free_min_t1_m``: the smallest thickness of the list without crack initiation for every
  k_f (all larger ones crack-free too);
* ``crack_initiation_t1_m``: the thickness where max_k σ_I − f_ctm,fl changes sign (linear
  interpolation between grid points) — the paper's "cracks for t1 ≤ 10 cm";
* the cement CO2 (paper Eq. 1, ``codes.co2``) at the static optimum ``design.t1`` and at these
  thicknesses, and the reduction fractions (paper: 19 → 10 cm, 35 %; Eq. 1 gives 33.4 %).

Each (t1, k_f) point is an independent task (:func:`thickness_point`, one modal basis each), so the
study maps over any executor.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.codes.co2 import concrete_co2_per_m
from slabtrack.codes.ec2 import f_ctm_fl
from slabtrack.io.figures import save_png
from slabtrack.io.tables import write_csv


def study_config(config, t1: float, k_f: float):
    """``config`` with panel thickness ``t1``, bed modulus ``k_f`` (c_f scaled to keep c_f/k_f if
    ``stress.scale_foundation_damping``) and the study mesh."""
    sc = config.stress
    fnd = config.track.foundation
    changes: dict[str, Any] = {"design": {"t1": float(t1)},
                               "track": {"foundation": {"stiffness": float(k_f)}}}
    if sc.scale_foundation_damping:
        changes["track"]["foundation"]["damping"] = fnd.damping * float(k_f) / fnd.stiffness
    if sc.study_element_size is not None:
        changes["track"]["mesh"] = {"element_size": float(sc.study_element_size)}
    layout = {}
    if sc.study_n_seats is not None:
        layout["n_seats"] = int(sc.study_n_seats)
    if sc.study_shell_panels is not None:
        layout["shell_panels"] = int(sc.study_shell_panels)
    if layout:
        changes["track"]["layout"] = layout
    return config.updated(changes)


def thickness_point(config, t1: float, k_f: float) -> dict[str, float]:
    """One point of Fig. 12: maxima of one passage for panel thickness ``t1`` on bed modulus ``k_f``."""
    from slabtrack.stress.analysis import stress_analysis

    cfg = study_config(config, t1, k_f)
    f = stress_analysis(cfg, track_class=config.stress.study_track_class, frames=0)
    s = f.summary()
    return {"t1_m": float(t1), "bed_modulus_N_per_m3": float(k_f),
            "max_principal_stress_Pa": s["max_principal_stress_Pa"],
            "max_moment_longitudinal_Nm_per_m": s["max_moment_longitudinal_Nm_per_m"],
            "max_moment_lateral_Nm_per_m": s["max_moment_lateral_Nm_per_m"],
            "max_contact_force_ratio": float(f.meta.get("max_contact_force_ratio", np.nan)),
            "wall_time_s": float(f.meta.get("wall_time_s", np.nan))}


def co2_per_m(config, t1: float) -> float:
    """Cement CO2 of the design with panel thickness ``t1`` (paper Eq. 1), kg/m."""
    d, mat = config.design, config.materials
    c_panel = mat.concrete_class(d.panel_class, field="design.panel_class").require_cement_content()
    return float(concrete_co2_per_m(mat.alpha_c, c_panel, d.w1, t1, mat.roadbed.cement_content, d.w2, d.t2))


def crack_initiation(thicknesses: np.ndarray, margin: np.ndarray) -> tuple[float | None, float | None]:
    """(smallest crack-free grid thickness, interpolated crack-initiation thickness).

    ``margin`` (n_t,) = max over k_f of σ_I − f_ctm,fl; crack-free where < 0.  The crack-free
    thickness is the smallest t such that every t' ≥ t is crack-free."""
    t = np.asarray(thicknesses, dtype=float)
    m = np.asarray(margin, dtype=float)
    free = m < 0
    if not free[-1]:
        return None, None
    k = t.size - 1
    while k > 0 and free[k - 1]:
        k -= 1
    t_free = float(t[k])
    if k == 0:
        return t_free, None
    # sign change between t[k-1] (cracks) and t[k] (free)
    t_init = float(t[k - 1] + (t[k] - t[k - 1]) * m[k - 1] / (m[k - 1] - m[k]))
    return t_free, t_init


@dataclass
class ThicknessStudy:
    thicknesses: np.ndarray  # (n_t,)
    bed_moduli: np.ndarray  # (n_k,)
    sigma1: np.ndarray  # (n_k, n_t) Pa
    f_ctm_fl: np.ndarray  # (n_t,) Pa
    records: list[dict[str, float]]
    t1_static: float
    co2_static: float
    crack_free_min_t1_m: float | None
    crack_initiation_t1_m: float | None
    co2_reduction_fraction: float | None  # static optimum → crack_free_min_t1_m
    co2_reduction_fraction_initiation: float | None  # static optimum → crack_initiation_t1_m
    element_size_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "thicknesses_m": self.thicknesses.tolist(),
            "bed_moduli_N_per_m3": self.bed_moduli.tolist(),
            "max_principal_stress_Pa": {f"{k:.6g}": self.sigma1[i].tolist() for i, k in enumerate(self.bed_moduli)},
            "f_ctm_fl_Pa": self.f_ctm_fl.tolist(),
            "crack_free_min_t1_m": self.crack_free_min_t1_m,
            "crack_initiation_t1_m": self.crack_initiation_t1_m,
            "static_optimum_t1_m": self.t1_static,
            "co2_static_kg_per_m": self.co2_static,
            "co2_reduction_fraction": self.co2_reduction_fraction,
            "co2_reduction_fraction_to_initiation": self.co2_reduction_fraction_initiation,
            "paper": {"crack_initiation_t1_m": 0.10, "co2_reduction_fraction": 0.35,
                      "co2_reduction_fraction_eq1_19_to_10cm": 0.334},
            "element_size_m": self.element_size_m,
            "records": self.records,
        }

    def to_csv(self, path: str | Path) -> Path:
        cols = list(self.records[0].keys()) if self.records else []
        fmap = dict(zip(self.thicknesses.tolist(), self.f_ctm_fl.tolist(), strict=True))
        rows = ([*(r[c] for c in cols), fmap.get(r["t1_m"])] for r in self.records)
        return write_csv(path, [*cols, "f_ctm_fl_Pa"], rows)

    def plot(self, path: str | Path | None = None, *, ax=None):
        """Fig. 12: σ_I against t1 per bed modulus, with f_ctm,fl(t1) (Eq. 24).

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

        fig, ax = subplots(figsize=(6.0, 4.2)) if ax is None else (ax.figure, ax)
        t_cm = self.thicknesses * 100
        for i, k in enumerate(self.bed_moduli):
            ax.plot(t_cm, self.sigma1[i] / 1e6, "o-", label=f"k$_f$ = {k / 1e6:g} MN/m³")
        ax.plot(t_cm, self.f_ctm_fl / 1e6, "k-", lw=2, label="f$_{ctm,fl}$ (Eq. 24)")
        if self.crack_initiation_t1_m is not None:
            ax.axvline(self.crack_initiation_t1_m * 100, color="r", ls="--", lw=1,
                       label=f"crack initiation {self.crack_initiation_t1_m * 100:.1f} cm")
        ax.set_xlabel("panel thickness t$_1$, cm")
        ax.set_ylabel("max principal stress, MPa")
        ax.set_title("Fig. 12 reproduction")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        if path is not None:
            save_png(fig, path, dpi=130)
        return fig


def assemble_study(config, records: Iterable[dict[str, float]]) -> ThicknessStudy:
    """Reduce the per-point records to the study (pure; also used after a distributed map)."""
    records = list(records)
    sc = config.stress
    ts = np.array(sc.thicknesses, dtype=float)
    ks = np.array(sc.bed_moduli, dtype=float)
    sig = np.full((ks.size, ts.size), np.nan)
    for r in records:
        i = int(np.argmin(np.abs(ks - r["bed_modulus_N_per_m3"])))
        j = int(np.argmin(np.abs(ts - r["t1_m"])))
        sig[i, j] = r["max_principal_stress_Pa"]
    cc = config.materials.concrete_class(config.design.panel_class, field="design.panel_class")
    fct = np.asarray(f_ctm_fl(cc.f_ctm, ts), dtype=float)
    margin = np.nanmax(sig, axis=0) - fct
    t_free, t_init = crack_initiation(ts, margin)
    t_st = float(config.design.t1)
    co2_st = co2_per_m(config, t_st)

    def red(t: float | None) -> float | None:
        return None if t is None else float(1.0 - co2_per_m(config, t) / co2_st)

    return ThicknessStudy(ts, ks, sig, fct, records, t_st, co2_st, t_free, t_init, red(t_free), red(t_init),
                          sc.study_element_size)


def thickness_study(config, *, map_fn: Callable = map, progress: Callable[[int], None] | None = None) -> ThicknessStudy:
    """Fig. 12 for ``stress.thicknesses`` × ``stress.bed_moduli`` (``map_fn`` may be a dask map)."""
    tasks = [(t, k) for k in config.stress.bed_moduli for t in config.stress.thicknesses]

    def one(task):
        r = thickness_point(config, *task)
        if progress is not None:
            progress(1)
        return r

    return assemble_study(config, map_fn(one, tasks))
