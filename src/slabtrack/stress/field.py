"""``StressField``: maxima over time of M_xx, M_yy and σ_I at every output point, with netCDF, the
maps of paper Figs. 9–11 (PNG) and a VTK time series (spec dynamic_model.md §8, §9.1)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from slabtrack.io.figures import save_png
from slabtrack.io.results import provenance, write_netcdf
from slabtrack.stress.recovery import COMPONENTS, surface_stresses
from slabtrack.stress.superposition import Maxima

MAP_VARIABLES = {
    "max_Mxx": ("Fig. 9: max longitudinal bending moment M$_{xx}$", "kNm/m", 1e-3),
    "max_Myy": ("Fig. 10: max lateral bending moment M$_{yy}$", "kNm/m", 1e-3),
    "max_sigma1": ("Fig. 11: max principal stress σ$_I$", "MPa", 1e-6),
}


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
        out["n_points"] = int(self.xyz.shape[0])
        out["n_steps_evaluated"] = int(m.n_steps)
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
        coords: dict[str, Any] = {}
        if self.frames is not None and self.frames.size:
            data["frame_resultants"] = (("frame", "point", "component"), self.frames,
                                        {"units": "N/m (N), N m/m (M)"})
            coords = {"frame": self.frame_times, "component": list(COMPONENTS)}
        attrs = provenance(self.inputs, self.seed, summary=self.summary(), points=self.points_kind,
                           meta=self.meta)
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path: str | Path) -> Path:
        return write_netcdf(self.to_dataset(), path)

    def plot_maps(self, folder: str | Path, *, panel_only: bool = True) -> list[Path]:
        """Figs. 9–11: maps of the maxima over the panels (PNG, matplotlib Agg)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import matplotlib.tri as mtri

        folder = Path(folder)
        sel = self.panel if panel_only else np.ones(self.panel.size, bool)
        xy = self.xyz[sel, :2]
        paths = []
        for i, (name, (title, unit, scale)) in enumerate(MAP_VARIABLES.items()):
            v = getattr(self.maxima, name)[sel] * scale
            fig, ax = plt.subplots(figsize=(11, 2.8))
            tri = mtri.Triangulation(xy[:, 0], xy[:, 1])
            # drop triangles bridging two panels (the joint has no concrete)
            if panel_only:
                pid = self.point_panel[sel]
                ok = (pid[tri.triangles] == pid[tri.triangles[:, :1]]).all(axis=1)
                tri.set_mask(~ok)
            cs = ax.tricontourf(tri, v, levels=24, cmap="jet")
            fig.colorbar(cs, ax=ax, label=unit, pad=0.01)
            j = int(np.argmax(v))
            ax.plot(xy[j, 0], xy[j, 1], "k*", ms=9)
            if self.seat_x is not None and self.rail_y is not None:
                xs = self.seat_x[(self.seat_x >= xy[:, 0].min()) & (self.seat_x <= xy[:, 0].max())]
                for y in self.rail_y:
                    ax.plot(xs, np.full(xs.size, y), "w+", ms=4, mew=0.8)
            ax.set_title(f"{title}; maximum {v.max():.3g} {unit}")
            ax.set_xlabel("x along the track, m")
            ax.set_ylabel("y, m")
            ax.set_aspect("equal")
            paths.append(save_png(fig, folder / f"fig{9 + i}_{name}.png"))
        return paths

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
