"""``StressField``: maxima over time of M_xx, M_yy and σ_I at every output point, with netCDF, the
maps of paper Figs. 9–11 (PNG) and a VTK time series (docs/stress.md, Model; docs/verification.md, Paper results of Section 5.2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from slabtrack.io.results import provenance, summary_variables, write_netcdf
from slabtrack.stress.maps import MAP_QUANTITIES, MapGeometry, save_map_figures
from slabtrack.stress.recovery import COMPONENTS, principal_max, surface_stresses
from slabtrack.stress.superposition import Maxima

MAP_VARIABLES = MAP_QUANTITIES  # the three map quantities (title, unit, scale)


@dataclass
class StressField:
    """Per-point maxima (SI: N·m/m, Pa, s) on the shell parts of the 3D track, plus frames for VTK."""

    points_kind: str
    xyz: np.ndarray
    point_panel: np.ndarray
    thickness: np.ndarray
    cells: np.ndarray
    maxima: Maxima
    frame_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frames: np.ndarray | None = None  # (n_f, n_pts, 6) resultants
    seat_x: np.ndarray | None = None
    rail_y: np.ndarray | None = None
    inputs: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    receivers: Any = None  #: the passage's ``[[output.receivers]]`` histories (dynamics.receivers.Receivers)
    #: (n_pts, 6) static resultants included in the maxima (the dead weight, stress.static_cases); None: none
    static_resultants: np.ndarray | None = None
    #: (n_cases, n_pts, 6) curling cases enveloped in the maxima (stress.curling), and per quantity
    #: ("Mxx", "Myy", "sigma1") the case giving each point's maximum; None: no curling
    curling_resultants: np.ndarray | None = None
    curling_picks: dict[str, np.ndarray] | None = None
    #: the bed's voids and zones outlined on the maps (``stress.maps.bed_outlines``); empty: uniform bed
    bed_voids: tuple[tuple[float, float, float, float], ...] = ()
    bed_zones: tuple[tuple[float, float, float, float], ...] = ()

    @property
    def panel(self) -> np.ndarray:
        return self.point_panel >= 0

    def _argmax(self, values: np.ndarray) -> int:
        v = np.where(self.panel, values, -np.inf)
        return int(np.argmax(v))

    def summary(self) -> dict[str, Any]:
        """Panel maxima (the paper's Figs. 9–11 numbers) with their locations; roadbed maxima too."""
        m = self.maxima
        out: dict[str, Any] = {}
        for base, key, arr, tarr in (
                ("moment_longitudinal", "max_moment_longitudinal_Nm_per_m", m.max_Mxx, m.t_max_Mxx),
                ("moment_lateral", "max_moment_lateral_Nm_per_m", m.max_Myy, m.t_max_Myy),
                ("principal_stress", "max_principal_stress_Pa", m.max_sigma1, m.t_max_sigma1)):
            i = self._argmax(arr)
            out[key] = float(arr[i])
            out[f"location_{base}_xy_m"] = [float(self.xyz[i, 0]), float(self.xyz[i, 1])]
            out[f"time_of_max_{base}_s"] = float(tarr[i])
            if self.seat_x is not None and self.rail_y is not None:
                dx = float(np.min(np.abs(self.seat_x - self.xyz[i, 0])))
                dy = float(np.min(np.abs(self.rail_y - self.xyz[i, 1])))
                out[f"distance_to_rail_seat_{base}_xy_m"] = [dx, dy]
                # the name report/stress.py derives from the value key (kept for it)
                out[key.replace("max_", "distance_to_rail_seat_", 1).rsplit("_", 1)[0] + "_m"] = [dx, dy]
        out["min_moment_longitudinal_Nm_per_m"] = float(np.min(np.where(self.panel, m.min_Mxx, np.inf)))
        out["min_moment_lateral_Nm_per_m"] = float(np.min(np.where(self.panel, m.min_Myy, np.inf)))
        i = self._argmax(m.max_sigma1)
        out["face_of_max_principal_stress"] = "top" if m.face_sigma1[i] == 0 else "bottom"
        if np.any(~self.panel):
            rb = ~self.panel
            out["roadbed_max_principal_stress_Pa"] = float(np.max(m.max_sigma1[rb]))
            out["roadbed_max_moment_longitudinal_Nm_per_m"] = float(np.max(m.max_Mxx[rb]))
            out["roadbed_max_moment_lateral_Nm_per_m"] = float(np.max(m.max_Myy[rb]))
        out["dead_weight_share"] = self.dead_weight_share()
        out["curling_share"] = self.curling_share()
        out["n_points"] = int(self.xyz.shape[0])
        out["n_steps_evaluated"] = int(m.n_steps)
        return out

    def dead_weight_share(self) -> dict[str, float]:
        """Share of each panel maximum that is the static (dead-weight) part at the same point: M_dw/M_max
        for the moments, σ_I of the static state alone on the face of the maximum over σ_I,max (0 when off)."""
        return self._share(None if self.static_resultants is None else {q: self.static_resultants
                                                                         for q in ("Mxx", "Myy", "sigma1")})

    def curling_share(self) -> dict[str, float]:
        """As :meth:`dead_weight_share` for the curling case that gives each panel maximum (0 when off)."""
        if self.curling_resultants is None or self.curling_picks is None:
            return self._share(None)
        C, pk = self.curling_resultants, self.curling_picks
        return self._share({q: C[pk[q], np.arange(C.shape[1])] for q in ("Mxx", "Myy", "sigma1")})

    def _share(self, static: dict[str, np.ndarray] | None) -> dict[str, float]:
        names = ("moment_longitudinal", "moment_lateral", "principal_stress")
        if static is None:
            return dict.fromkeys(names, 0.0)
        m = self.maxima
        out = {}
        for name, arr, comp, q in (("moment_longitudinal", m.max_Mxx, 3, "Mxx"), ("moment_lateral", m.max_Myy, 4, "Myy")):
            i = self._argmax(arr)
            out[name] = float(static[q][i, comp] / arr[i]) if arr[i] else 0.0
        i = self._argmax(m.max_sigma1)
        R = static["sigma1"]
        s = surface_stresses(R[i : i + 1], self.thickness[i : i + 1])[0, int(m.face_sigma1[i])]
        s1 = float(principal_max(*s))
        out["principal_stress"] = s1 / float(m.max_sigma1[i]) if m.max_sigma1[i] else 0.0
        return out

    # ------------------------------------------------------------------ output
    def to_dataset(self) -> xr.Dataset:
        m = self.maxima
        pt = ("point",)
        data = {
            "x": (pt, self.xyz[:, 0], {"units": "m"}),
            "y": (pt, self.xyz[:, 1], {"units": "m"}),
            "z": (pt, self.xyz[:, 2], {"units": "m", "sign": "downward positive"}),
            "panel_id": (pt, self.point_panel.astype(np.int32), {"note": "-1: roadbed"}),
            "thickness": (pt, self.thickness, {"units": "m"}),
            "max_Mxx": (pt, m.max_Mxx, {"units": "N m/m", "sign": "sagging positive (bottom in tension)"}),
            "min_Mxx": (pt, m.min_Mxx, {"units": "N m/m"}),
            "max_Myy": (pt, m.max_Myy, {"units": "N m/m"}),
            "min_Myy": (pt, m.min_Myy, {"units": "N m/m"}),
            "max_sigma1": (pt, m.max_sigma1, {"units": "Pa", "note": "max over time and both faces"}),
            "face_sigma1": (pt, m.face_sigma1.astype(np.int8), {"note": "0 top, 1 bottom"}),
            "t_max_Mxx": (pt, m.t_max_Mxx, {"units": "s"}),
            "t_max_Myy": (pt, m.t_max_Myy, {"units": "s"}),
            "t_max_sigma1": (pt, m.t_max_sigma1, {"units": "s"}),
        }
        # mesh, seats and rails, so that a stored result draws its own maps (``stress.maps``)
        data["cells"] = (("cell", "cell_point"), np.asarray(self.cells, dtype=np.int32),
                         {"note": f"point ids per element ({self.points_kind})"})
        if self.seat_x is not None:
            data["seat_x"] = (("seat",), np.asarray(self.seat_x, dtype=float), {"units": "m"})
        if self.rail_y is not None:
            data["rail_y"] = (("rail",), np.asarray(self.rail_y, dtype=float), {"units": "m"})
        coords: dict[str, Any] = {}
        if self.frames is not None and self.frames.size:
            # forces and moments apart: each variable has one unit (CF)
            data["frame_forces"] = (("frame", "point", "force_component"), self.frames[..., :3],
                                    {"units": "N m-1", "long_name": "membrane forces per unit width per frame"})
            data["frame_moments"] = (("frame", "point", "moment_component"), self.frames[..., 3:],
                                     {"units": "N m m-1", "long_name": "bending and twisting moments per unit width per frame"})
            coords = {"frame": self.frame_times, "force_component": list(COMPONENTS[:3]),
                      "moment_component": list(COMPONENTS[3:])}
        if self.receivers is not None:
            rdata, rcoords = self.receivers.dataset_variables()
            data |= rdata
            coords |= rcoords
            coords.setdefault("time_eta", self.receivers.t)
        summ = self.summary()
        xy = {k: "xy" for k, v in summ.items() if isinstance(v, list) and len(v) == 2}  # (dx, dy) distances
        data |= {k: v for k, v in summary_variables(summ, xy).items() if k not in data}
        attrs = provenance(self.inputs, self.seed, summary=summ, points=self.points_kind,
                           meta=self.meta)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path: str | Path) -> Path:
        return write_netcdf(self.to_dataset(), path)

    def map_geometry(self) -> MapGeometry:
        """The mesh, seats and rails the maps draw (``slabtrack.stress.maps``)."""
        return MapGeometry(xy=self.xyz[:, :2], cells=self.cells, point_panel=self.point_panel,
                           seat_x=self.seat_x, rail_y=self.rail_y, voids=self.bed_voids, zones=self.bed_zones)

    def map_fields(self) -> dict[str, np.ndarray]:
        """The three map quantities (keys of ``MAP_QUANTITIES``), SI values per point."""
        return {name: getattr(self.maxima, name) for name in MAP_QUANTITIES}

    def plot_maps(self, path: str | Path | None = None, *, axes=None, panel_only: bool = True):
        """Figs. 9–11: filled-contour maps of the maxima of M_xx, M_yy (kN·m/m) and σ_I (MPa), stacked.

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there (PNG); None: only return it. A folder (an existing directory or a
            name without suffix) is the earlier call ``plot_maps(folder)``: deprecated, it writes the
            three files of :meth:`save_maps` there.
        axes : sequence of three matplotlib.axes.Axes, optional
            Draw the three maps into these (e.g. ``plt.subplots(3, 1)[1]`` in a notebook).
        panel_only : bool
            The panel only (True) or the roadbed too.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn (that of ``axes[0]`` when ``axes`` is given); the backend is never switched.
        """
        from slabtrack.io.figures import save_png
        from slabtrack.stress.maps import stacked_map_figure

        if path is not None and (Path(path).is_dir() or not Path(path).suffix):
            import warnings

            warnings.warn("StressField.plot_maps(folder) is deprecated: save_maps(folder) writes the three "
                          "PNG files, plot_maps(path) one figure", DeprecationWarning, stacklevel=2)
            self.save_maps(path, panel_only=panel_only)
            path = None
        fig = stacked_map_figure(self.map_geometry(), self.map_fields(), panel_only=panel_only, axes=axes)
        if path is not None:
            save_png(fig, path)
        return fig

    def save_maps(self, folder: str | Path, *, panel_only: bool = True) -> list[Path]:
        """Figs. 9–11 as three PNG files in ``folder``: ``fig9_max_Mxx.png``, ``fig10_max_Myy.png``,
        ``fig11_max_sigma1.png`` (written atomically); returns their paths."""
        return save_map_figures(self.map_geometry(), self.map_fields(), folder, panel_only=panel_only)

    def write_vtk(self, folder: str | Path, prefix: str = "stress") -> list[Path]:
        """Maxima (``<prefix>_maxima.vtu``) and, if frames were kept, the time series
        (``<prefix>_NNNN.vtu`` + ``<prefix>.pvd``) with resultants, face stresses and σ_I."""
        from slabtrack.io.vtk import write_point_field, write_pvd
        from slabtrack.stress.recovery import principal_max

        folder = Path(folder)
        m = self.maxima
        cells = self.cells if self.points_kind == "nodes" else None
        out = [write_point_field(folder / f"{prefix}_maxima.vtu", self.xyz, cells, {
            "max_Mxx": m.max_Mxx, "max_Myy": m.max_Myy, "max_sigma1": m.max_sigma1,
            "min_Mxx": m.min_Mxx, "min_Myy": m.min_Myy, "panel_id": self.point_panel.astype(float)})]
        if self.frames is not None and self.frames.size:
            names = []
            for k in range(self.frames.shape[0]):
                R = self.frames[k]
                s = surface_stresses(R, self.thickness)
                s1 = np.maximum(principal_max(*s[:, 0].T), principal_max(*s[:, 1].T))
                fn = f"{prefix}_{k:04d}.vtu"
                pdict = {c: R[:, i] for i, c in enumerate(COMPONENTS)}
                pdict["sigma1"] = s1
                write_point_field(folder / fn, self.xyz, cells, pdict)
                names.append(fn)
            out.append(write_pvd(folder / f"{prefix}.pvd", names, list(self.frame_times)))
        return out
