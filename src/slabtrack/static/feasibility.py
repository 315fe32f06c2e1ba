"""Paper Fig. 6 (pass/fail map in (t1, t2)) and Fig. 7 (optimum against axle load) as result objects.

Each result has ``to_dict()``, ``to_csv(path)`` and ``plot(path)`` (matplotlib, Agg backend); files are
written atomically and carry the provenance (inputs, package version) of :mod:`slabtrack.io.results`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError, require_positive
from slabtrack.io.figures import save_png
from slabtrack.io.results import provenance, to_json
from slabtrack.io.tables import write_csv
from slabtrack.static.chain import StaticChain
from slabtrack.static.check import active_checks
from slabtrack.static.optimise import W_LOWER, OptimalDesign, optimise_class
from slabtrack.types import PANEL_CLASSES

Array = NDArray[np.float64]

#: Default axes of the Fig. 6 map, m.
MAP_T1 = (0.05, 0.40)
MAP_T2 = (0.0, 0.60)
#: Fig. 7 axle loads, kg.
FIG7_AXLE_LOADS_KG = tuple(float(a) * 1000.0 for a in range(15, 31))


def _save(fig, path: str | Path, inputs: dict[str, Any]) -> Path:
    """Save a figure atomically; PNG files carry the provenance JSON in their metadata."""
    return save_png(fig, path, metadata={"Description": to_json(provenance(inputs))})


@dataclass(frozen=True)
class FeasibilityMap:
    """Fig. 6: the smallest SF and the limiting check on a (t1, t2) grid per panel class (widths at bounds).

    ``min_sf`` and ``limiting_index`` have shape (n_class, n_t1, n_t2); ``boundary_t2`` is the smallest passing
    t2 per t1 (NaN where none passes) and ``boundary_check`` the check limiting just below it, from which the
    kinks (changes of the limiting check along the boundary, paper §5.1) are listed in ``kinks``."""

    axle_load_kg: float
    classes: tuple[str, ...]
    t1: Array
    t2: Array
    check_names: tuple[str, ...]
    min_sf: Array
    limiting_index: Array
    optima: tuple[OptimalDesign, ...]
    method_name: str
    inputs: dict[str, Any] = field(default_factory=dict)

    @property
    def boundary_t2(self) -> Array:
        ok = self.min_sf >= 1.0
        first = np.argmax(ok, axis=2)
        return np.where(ok.any(axis=2), self.t2[first], np.nan)

    @property
    def boundary_check(self) -> list[list[str]]:
        """Limiting check at the last failing grid point below the boundary ('' where the column passes)."""
        ok = self.min_sf >= 1.0
        first = np.argmax(ok, axis=2)
        out = []
        for c in range(len(self.classes)):
            row = []
            for i in range(self.t1.size):
                if not ok[c, i].any():
                    row.append(self.check_names[int(self.limiting_index[c, i, -1])])
                elif first[c, i] == 0:
                    row.append("")
                else:
                    row.append(self.check_names[int(self.limiting_index[c, i, first[c, i] - 1])])
            out.append(row)
        return out

    @property
    def kinks(self) -> dict[str, list[dict[str, Any]]]:
        """Per class: where along the boundary (t1, t2) the limiting check changes, and from/to which check."""
        res: dict[str, list[dict[str, Any]]] = {}
        b2 = self.boundary_t2
        for c, cls in enumerate(self.classes):
            names = self.boundary_check[c]
            ks = []
            for i in range(1, self.t1.size):
                if names[i] and names[i - 1] and names[i] != names[i - 1]:
                    ks.append({"t1_m": float(self.t1[i]), "t2_m": float(b2[c, i]), "from": names[i - 1], "to": names[i]})
            res[cls] = ks
        return res

    def to_dict(self) -> dict[str, Any]:
        return {
            "axle_load_kg": self.axle_load_kg,
            "method_name": self.method_name,
            "classes": list(self.classes),
            "t1_m": self.t1.tolist(),
            "t2_m": self.t2.tolist(),
            "check_names": list(self.check_names),
            "boundary_t2_m": {cls: [None if np.isnan(v) else float(v) for v in self.boundary_t2[c]]
                              for c, cls in enumerate(self.classes)},
            "kinks": self.kinks,
            "optima": [o.to_dict() for o in self.optima],
            "provenance": provenance(self.inputs),
        }

    def to_csv(self, path: str | Path) -> Path:
        """Long table: class, t1, t2, min SF, passed, limiting check (one row per grid point)."""
        names = np.array(self.check_names)
        T1, T2 = np.meshgrid(self.t1, self.t2, indexing="ij")

        def rows():
            for c, cls in enumerate(self.classes):
                sf = self.min_sf[c].ravel()
                lim = names[self.limiting_index[c].ravel()]
                for a, b, s, n in zip(T1.ravel(), T2.ravel(), sf, lim, strict=True):
                    yield [cls, f"{a:.6g}", f"{b:.6g}", f"{s:.6g}", int(s >= 1.0), n]

        return write_csv(
            path, ["panel_class", "t1_m", "t2_m", "min_sf", "passed", "limiting"], rows(),
            comments=[f"Fig. 6 pass/fail map, axle load {self.axle_load_kg:g} kg, method {self.method_name}",
                      f"provenance: {to_json(provenance(self.inputs))}"],
        )

    def plot(self, path: str | Path | None = None, *, ax=None):
        """Boundaries min SF = 1 per class, shaded fail region, optima and kinks marked (paper Fig. 6).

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

        fig, ax = subplots(figsize=(6.4, 4.8)) if ax is None else (ax.figure, ax)
        for c, cls in enumerate(self.classes):
            col = f"C{c}"
            ax.contour(self.t1 * 100, self.t2 * 100, self.min_sf[c].T, levels=[1.0], colors=col)
            ax.plot([], [], color=col, label=f"{cls} boundary")
            o = self.optima[c] if c < len(self.optima) else None
            if o is not None and o.feasible:
                ax.plot(o.t1_m * 100, o.t2_m * 100, "o", color=col, ms=8, mec="k")
            for k in self.kinks[cls]:
                ax.plot(k["t1_m"] * 100, k["t2_m"] * 100, "x", color=col, ms=6)
        ax.set_xlabel("panel thickness t1 [cm]")
        ax.set_ylabel("roadbed thickness t2 [cm]")
        ax.set_title(f"Pass (upper right) / fail, axle load {self.axle_load_kg / 1000:g} t; o optimum, x kink")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        if path is not None:
            _save(fig, path, self.inputs)  # tight layout, written
        return fig


def feasibility_map(
    config: SlabtrackConfig,
    axle_load_kg: float | None = None,
    classes: tuple[str, ...] = PANEL_CLASSES,
    n_t1: int = 200,
    n_t2: int = 200,
    t1_range: tuple[float, float] = MAP_T1,
    t2_range: tuple[float, float] = MAP_T2,
    with_optima: bool = True,
) -> FeasibilityMap:
    """Fig. 6 map, vectorised over the whole grid per class (one :meth:`StaticChain.evaluate` call)."""
    axle = config.static.load.axle_load if axle_load_kg is None else require_positive("axle_load", axle_load_kg)
    if n_t1 < 2 or n_t2 < 2:
        raise SlabtrackInputError("points", "the map needs at least 2 points per axis")
    t1 = np.linspace(*t1_range, n_t1)
    t2 = np.linspace(*t2_range, n_t2)
    G1, G2 = np.meshgrid(t1, t2, indexing="ij")
    names = active_checks(config)
    sfs, lims, optima = [], [], []
    for cls in classes:
        ch = StaticChain(config.static, config.materials, cls, axle)
        r = ch.evaluate(G1, G2, W_LOWER[0], W_LOWER[1])
        s = np.stack([np.broadcast_to(r[f"sf_{n}"], G1.shape) for n in names])
        sfs.append(s.min(axis=0))
        lims.append(np.argmin(s, axis=0).astype(np.int16))
        if with_optima:
            optima.append(optimise_class(config, cls, axle))
    return FeasibilityMap(
        axle_load_kg=float(axle),
        classes=tuple(classes),
        t1=t1,
        t2=t2,
        check_names=names,
        min_sf=np.array(sfs),
        limiting_index=np.array(lims),
        optima=tuple(optima),
        method_name=config.static.method_name,
        inputs={"static": config.static, "materials": config.materials, "axle_load_kg": axle},
    )


@dataclass(frozen=True)
class AxleLoadStudy:
    """Fig. 7: the optimum of every class against the axle load."""

    axle_loads_kg: tuple[float, ...]
    classes: tuple[str, ...]
    designs: dict[str, tuple[OptimalDesign, ...]]
    method_name: str
    inputs: dict[str, Any] = field(default_factory=dict)

    def series(self, cls: str, name: str) -> Array:
        return np.array([getattr(d, name) for d in self.designs[cls]], dtype=float)

    def trends(self) -> dict[str, dict[str, Any]]:
        """Fig. 7 statements per class: t1 variation (cm), t2 monotone, CO2 monotone; and the CO2 ranking."""
        out: dict[str, dict[str, Any]] = {}
        for cls in self.classes:
            t1, t2, co2 = (self.series(cls, n) for n in ("t1_m", "t2_m", "co2_kg_per_m"))
            out[cls] = {
                "t1_variation_cm": float((np.nanmax(t1) - np.nanmin(t1)) * 100),
                "t2_non_decreasing": bool(np.all(np.diff(t2) >= -1e-6)),
                "co2_non_decreasing": bool(np.all(np.diff(co2) >= -1e-6)),
                "t2_first_cm": float(t2[0] * 100),
                "t2_last_cm": float(t2[-1] * 100),
            }
        co2 = np.array([self.series(c, "co2_kg_per_m") for c in self.classes])
        lowest = [self.classes[int(i)] for i in np.argmin(co2, axis=0)]
        out["ranking"] = {"lowest_co2_class_per_load": lowest}
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "axle_loads_kg": list(self.axle_loads_kg),
            "method_name": self.method_name,
            "designs": {c: [d.to_dict() for d in ds] for c, ds in self.designs.items()},
            "trends": self.trends(),
            "provenance": provenance(self.inputs),
        }

    def to_csv(self, path: str | Path) -> Path:
        rows = (
            [f"{a / 1000:g}", c, f"{d.t1_m:.6g}", f"{d.w1_m:g}", f"{d.t2_m:.6g}", f"{d.w2_m:g}",
             f"{d.co2_kg_per_m:.6g}", "+".join(d.near_active) or d.limiting]
            for c in self.classes for a, d in zip(self.axle_loads_kg, self.designs[c], strict=True)
        )
        return write_csv(
            path, ["axle_load_t", "panel_class", "t1_m", "w1_m", "t2_m", "w2_m", "co2_kg_per_m", "limiting"], rows,
            comments=[f"Fig. 7 axle-load study, method {self.method_name}", f"provenance: {to_json(provenance(self.inputs))}"],
        )

    def plot(self, path: str | Path | None = None, *, ax=None):
        """Fig. 7: (a) optimal thicknesses and (b) CO2 against the axle load.

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there (PNG); None: only return it.
        ax : pair of matplotlib.axes.Axes, optional
            Draw (a) and (b) into these two axes instead of a new figure.

        Returns
        -------
        matplotlib.figure.Figure
            The figure; the backend is never switched.
        """
        from slabtrack.io.figures import subplots

        fig, (a1, a2) = subplots(1, 2, figsize=(10, 4)) if ax is None else (ax[0].figure, ax)
        loads = np.array(self.axle_loads_kg) / 1000
        for k, c in enumerate(self.classes):
            col = f"C{k}"
            a1.plot(loads, self.series(c, "t1_m") * 100, "o-", color=col, label=f"t1 {c}")
            a1.plot(loads, self.series(c, "t2_m") * 100, "s--", color=col, label=f"t2 {c}")
            a2.plot(loads, self.series(c, "co2_kg_per_m"), "o-", color=col, label=c)
        a1.set_xlabel("axle load [t]")
        a1.set_ylabel("optimal thickness [cm]")
        a1.set_title("(a) optimal thicknesses")
        a1.legend(fontsize=7, ncol=2)
        a2.set_xlabel("axle load [t]")
        a2.set_ylabel("CO2 [kg/m]")
        a2.set_title("(b) CO2 per metre of track")
        a2.legend(fontsize=8)
        for a in (a1, a2):
            a.grid(alpha=0.3)
        if path is not None:
            _save(fig, path, self.inputs)  # tight layout, written
        return fig


def axle_load_study(
    config: SlabtrackConfig,
    axle_loads_kg: tuple[float, ...] = FIG7_AXLE_LOADS_KG,
    classes: tuple[str, ...] = PANEL_CLASSES,
) -> AxleLoadStudy:
    """Fig. 7: :func:`optimise_class` for every class and axle load."""
    loads = tuple(require_positive("axle_load", a) for a in axle_loads_kg)
    if not loads:
        raise SlabtrackInputError("axle_load", "at least one axle load is needed")
    designs = {c: tuple(optimise_class(config, c, a) for a in loads) for c in classes}
    return AxleLoadStudy(loads, tuple(classes), designs, config.static.method_name,
                         inputs={"static": config.static, "materials": config.materials, "axle_loads_kg": loads})
