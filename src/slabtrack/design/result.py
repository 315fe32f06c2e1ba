"""Typed result of ``slabtrack design``: per class the optimum, the dynamic-only and static optima, the
verification on the reference model, the sensitivity; saves itself (JSON, CSV) and plots itself."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.design.point import PointResult
from slabtrack.design.search import Boundary, ClassSearch
from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.figures import save_png

#: Exit code of an infeasible request (3 stays "numerical check failed").
EXIT_INFEASIBLE = 4


def _num(v: Any) -> float | None:
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


@dataclass
class StaticOptimum:
    """The static-standard optimum (paper Eq. 1–3, ``static.optimise``) with its EC2 minimum steel."""

    t1: float | None
    t2: float | None
    co2_concrete: float | None
    co2_steel: float | None
    limiting: str

    @property
    def co2_total(self) -> float | None:
        if self.co2_concrete is None or self.co2_steel is None:
            return None
        return self.co2_concrete + self.co2_steel

    def to_dict(self) -> dict[str, Any]:
        return {"t1_m": self.t1, "t2_m": self.t2, "co2_concrete_kg_per_m": self.co2_concrete,
                "co2_steel_kg_per_m": self.co2_steel, "co2_total_kg_per_m": self.co2_total, "limiting": self.limiting}


@dataclass
class ClassDesign:
    panel_class: str
    search: ClassSearch
    static: StaticOptimum
    dynamic_only: ClassSearch | None = None
    verification: PointResult | None = None  #: the reference model's evaluation of the quick optimum
    sensitivity: list[dict[str, Any]] = field(default_factory=list)
    static_boundary: list[tuple[float, float]] = field(default_factory=list)  #: (t1, t2_min) of Fig. 6
    reference: Boundary | None = None  #: full design: the boundary at the quick optimum's t2, reference model
    quick_best: PointResult | None = None  #: full design: the optimum of the quick-model search

    @property
    def best(self) -> PointResult | None:
        """The design: the reference model's optimum of a full design, else the quick-model search's."""
        if self.reference is not None:
            return self.reference.point
        return self.search.best

    @property
    def feasible(self) -> bool:
        return self.best is not None

    def n_evaluations(self) -> int:
        """Distinct designs run on the dynamic model for this class (any constraint set)."""
        pts = {(round(p.t1, 9), round(p.t2, 9)) for s in (self.search, self.dynamic_only) if s is not None
               for p in s.trials() if p.dynamic_evaluated}
        pts |= {(round(r["t1_m"], 9), round(r["t2_m"], 9)) for r in self.sensitivity if r.get("dynamic_evaluated")}
        return len(pts)

    def summary(self) -> dict[str, Any]:
        """The command-line contract's object for this class."""
        b = self.best
        out: dict[str, Any] = {"concrete_class": self.panel_class, "feasible": b is not None}
        if b is not None:
            out.update(t1_m=b.t1, t2_m=b.t2, w1_m=b.w1, w2_m=b.w2, bar_diameter_m=b.reinforcement.bar_diameter_m,
                       bar_spacing_m=b.reinforcement.spacing_m, co2_concrete_kg_per_m=b.co2_concrete,
                       co2_steel_kg_per_m=b.co2_steel, co2_total_kg_per_m=b.co2_total, governing=b.governing,
                       margins=dict(b.margins), governing_load_case=b.info.get("governing_load_case"))
        else:
            lv = self.search.least_violated()
            out.update(t1_m=None, t2_m=None, w1_m=None, w2_m=None, bar_diameter_m=None, bar_spacing_m=None,
                       co2_concrete_kg_per_m=None, co2_steel_kg_per_m=None, co2_total_kg_per_m=None,
                       governing=None if lv is None else lv.governing,
                       margins={} if lv is None else dict(lv.margins),
                       least_violated=None if lv is None else {
                           "constraint": lv.governing, "margin": lv.worst_margin, "t1_m": lv.t1, "t2_m": lv.t2})
        st = self.static.co2_total
        out["static_optimum_co2_kg_per_m"] = st
        out["co2_saving_vs_static_fraction"] = (None if b is None or st is None else 1.0 - b.co2_total / st)
        out["n_evaluations"] = self.n_evaluations()
        d = self.dynamic_only.best if self.dynamic_only is not None else None
        out["dynamic_only"] = None if d is None else {"t1_m": d.t1, "t2_m": d.t2, "co2_total_kg_per_m": d.co2_total,
                                                      "governing": d.governing}
        v = self.verification
        out["verification"] = None if v is None else {"feasible": v.feasible, "margins": dict(v.margins),
                                                      "model": "reference"}
        q = self.quick_best
        out["quick_optimum"] = None if q is None else {"t1_m": q.t1, "t2_m": q.t2, "co2_total_kg_per_m": q.co2_total,
                                                       "governing": q.governing, "margins": dict(q.margins)}
        if self.reference is not None:
            out["n_reference_evaluations"] = sum(p.dynamic_evaluated for p in self.reference.trials)
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"summary": self.summary(), "static_optimum": self.static.to_dict(),
                "boundaries": [{"t2_m": b.t2, "t1_m": b.t1, "monotone": b.monotone, "fallback": b.fallback,
                                "lower_bound_t1_m": b.lower_bound_t1, "n_trials": len(b.trials)}
                               for b in self.search.boundaries.values()],
                "optimum": None if self.best is None else self.best.to_dict(),
                "dynamic_only_optimum": None if self.dynamic_only is None or self.dynamic_only.best is None
                else self.dynamic_only.best.to_dict(),
                "verification": None if self.verification is None else self.verification.to_dict(),
                "reference_trials": [] if self.reference is None else [p.to_dict() for p in self.reference.trials],
                "sensitivity": self.sensitivity,
                "trials": [p.to_dict() for p in self.search.trials()],
                "dynamic_only_trials": [] if self.dynamic_only is None else
                [p.to_dict() for p in self.dynamic_only.trials()]}


@dataclass
class DesignResult:
    classes: list[ClassDesign]
    meta: dict[str, Any]

    @property
    def feasible(self) -> bool:
        """At least one class has a feasible design (else the request is infeasible, exit code 4)."""
        return any(c.feasible for c in self.classes)

    @property
    def exit_code(self) -> int:
        return 0 if self.feasible else EXIT_INFEASIBLE

    def summary(self) -> list[dict[str, Any]]:
        return [c.summary() for c in self.classes]

    def least_violated(self) -> dict[str, Any] | None:
        """Over every class: the evaluated design closest to feasibility and its violated constraint."""
        best = None
        for c in self.classes:
            lv = c.search.least_violated()
            if lv is not None and (best is None or lv.worst_margin > best.worst_margin):
                best = lv
        if best is None:
            return None
        return {"concrete_class": best.panel_class, "constraint": best.governing, "margin": best.worst_margin,
                "t1_m": best.t1, "t2_m": best.t2}

    def to_dict(self) -> dict[str, Any]:
        return {"summary": self.summary(), "classes": [c.to_dict() for c in self.classes], "meta": self.meta,
                "least_violated": None if self.feasible else self.least_violated()}

    def to_json(self, path: str | Path) -> Path:
        from slabtrack.io.results import to_json

        return write_text_atomic(Path(path), to_json(self.to_dict()))

    def rows(self) -> list[dict[str, Any]]:
        """Every evaluated design: class, constraint set, t1, t2, feasibility, margins, CO2."""
        names = sorted({k for c in self.classes for p in _all_trials(c) for k in p.margins})
        out = []
        for c in self.classes:
            sets = (("chosen", None if c.search is None else c.search.trials()),
                    ("dynamic_only", None if c.dynamic_only is None else c.dynamic_only.trials()),
                    ("chosen_reference_model", None if c.reference is None else c.reference.trials))
            for label, trials in sets:
                for p in trials or ():
                    row = {"concrete_class": c.panel_class, "constraint_set": label, "t1_m": p.t1, "t2_m": p.t2,
                           "dynamic_evaluated": int(p.dynamic_evaluated), "feasible": int(p.feasible),
                           "governing": p.governing}
                    row |= {f"margin_{n}": p.margins.get(n, float("nan")) for n in names}
                    row |= {"bar_diameter_m": p.reinforcement.bar_diameter_m, "bar_spacing_m": p.reinforcement.spacing_m,
                            "co2_concrete_kg_per_m": p.co2_concrete, "co2_steel_kg_per_m": p.co2_steel,
                            "co2_total_kg_per_m": p.co2_total}
                    out.append(row)
        return out

    def to_csv(self, path: str | Path) -> Path:
        from slabtrack.io.tables import write_csv

        rows = self.rows()
        header = list(dict.fromkeys(k for r in rows for k in r))
        return write_csv(Path(path), header, ([r.get(k) for k in header] for r in rows),
                         comments=[f"slabtrack design: every evaluated design; constraints {self.meta.get('constraints')}"])

    # ------------------------------------------------------------------------------------------ figures
    def plot_region(self, path: str | Path | None = None, dpi: int = 120, *, ax=None):
        """Feasible region in the (t1, t2) plane per class: static boundary (Fig. 6), dynamic boundary,
        evaluated designs and the optima.

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there (PNG, ``dpi``); None: only return it.
        dpi : int
            Resolution of the written file, dots per inch.
        ax : sequence of matplotlib.axes.Axes, optional
            One axes per class to draw into, instead of a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure; the backend is never switched.
        """
        from slabtrack.io.figures import subplots

        n = len(self.classes)
        if ax is None:
            fig, axes = subplots(1, n, figsize=(4.6 * n, 4.2), squeeze=False)
        else:
            axes = [list(np.atleast_1d(ax))]
            fig = axes[0][0].figure
        for ax, c in zip(axes[0], self.classes, strict=True):
            if c.static_boundary:
                sb = np.array(c.static_boundary, dtype=float)
                ax.plot(sb[:, 0] * 100, sb[:, 1] * 100, "b-", lw=1.5, label="static boundary (Fig. 6)")
            for s, style, lab in ((c.search, "r-", "dynamic boundary"), (c.dynamic_only, "m--", "dynamic only")):
                if s is None:
                    continue
                bd = [(b.t1, b.t2) for b in s.boundaries.values() if b.t1 is not None]
                if bd:
                    bd.sort(key=lambda x: x[1])
                    arr = np.array(bd)
                    ax.plot(arr[:, 0] * 100, arr[:, 1] * 100, style, marker=".", label=lab)
                ok = [(p.t1, p.t2) for p in s.trials() if p.dynamic_evaluated and p.feasible]
                bad = [(p.t1, p.t2) for p in s.trials() if p.dynamic_evaluated and not p.feasible]
                if ok:
                    a = np.array(ok)
                    ax.plot(a[:, 0] * 100, a[:, 1] * 100, "o", mfc="none", mec="g", ms=5)
                if bad:
                    a = np.array(bad)
                    ax.plot(a[:, 0] * 100, a[:, 1] * 100, "x", color="r", ms=5)
            if c.best is not None:
                ax.plot(c.best.t1 * 100, c.best.t2 * 100, "k*", ms=14, label="optimum")
            if c.dynamic_only is not None and c.dynamic_only.best is not None:
                d = c.dynamic_only.best
                ax.plot(d.t1 * 100, d.t2 * 100, "ms", ms=8, label="dynamic-only optimum")
            if c.static.t1 is not None:
                ax.plot(c.static.t1 * 100, c.static.t2 * 100, "bD", ms=8, label="static optimum")
            ax.set_xlabel("panel thickness t$_1$, cm")
            ax.set_ylabel("roadbed thickness t$_2$, cm")
            ax.set_title(f"{c.panel_class}: feasible to the right of the boundaries")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        if path is not None:
            save_png(fig, path, dpi=dpi)
        return fig

    def plot_sensitivity(self, path: str | Path | None = None, dpi: int = 120, *, axes=None):
        """Optimum t1 and CO2 at the optimum t2 against bed modulus and against speed; the figure (written
        to ``path`` if given; drawn into ``axes``, a 2 × 2 grid, if given), None when no sensitivity was
        computed. The backend is never switched."""
        rows = [(c.panel_class, r) for c in self.classes for r in c.sensitivity if r.get("t1_m") is not None]
        if not rows:
            return None
        from slabtrack.io.figures import subplots

        if axes is None:
            fig, axes = subplots(2, 2, figsize=(9.0, 6.4), squeeze=False)
        else:
            axes = np.asarray(axes, dtype=object).reshape(2, 2)
            fig = axes[0][0].figure
        for j, (kind, xkey, xlab, scale) in enumerate((("bed_modulus", "bed_modulus_N_per_m3", "bed modulus k$_f$, MN/m³", 1e-6),
                                                      ("speed", "speed_kmh", "speed, km/h", 1.0))):
            for cls in dict.fromkeys(c for c, _ in rows):
                pts = sorted((r[xkey] * scale, r["t1_m"] * 100, r["co2_total_kg_per_m"]) for c, r in rows
                             if c == cls and r["kind"] == kind)
                if not pts:
                    continue
                a = np.array(pts)
                axes[0][j].plot(a[:, 0], a[:, 1], "o-", label=cls)
                axes[1][j].plot(a[:, 0], a[:, 2], "o-", label=cls)
            axes[0][j].set_ylabel("optimum t$_1$, cm")
            axes[1][j].set_ylabel("total CO$_2$, kg/m")
            for i in range(2):
                axes[i][j].set_xlabel(xlab)
                axes[i][j].grid(alpha=0.3)
                axes[i][j].legend(fontsize=7)
        fig.suptitle("Sensitivity at the optimum roadbed thickness")
        if path is not None:
            save_png(fig, path, dpi=dpi)
        return fig


def _all_trials(c: ClassDesign) -> list[PointResult]:
    return (c.search.trials() + ([] if c.dynamic_only is None else c.dynamic_only.trials())
            + ([] if c.reference is None else list(c.reference.trials)))
