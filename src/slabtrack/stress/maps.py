"""Plan-view maps of a stress result on the shell mesh (paper Figs. 9–11): filled contours over the
element connectivity, one colour bar per quantity, with the panel outlines (joints), the rail lines
and the rail seats drawn.

Each 8-node shell element is split into six linear triangles through its mid-side nodes (nodal
output) or into two triangles through its 2 × 2 Gauss points (Gauss output), so a contour never
bridges a panel joint and the map shows the field the element computed; a result without its
connectivity falls back to a Delaunay triangulation masked at the joints.  A non-uniform bed
(docs/fe_model.md, Non-uniform support) shows as thin dashed outlines of its voids (red) and zones
(blue) under the panels; a uniform bed draws nothing more.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: quad8 (corners 0–3 counter-clockwise, mid-sides 4–7 with 4 between 0 and 1): six triangles.
_QUAD8_TRIANGLES = np.array([[0, 4, 7], [4, 1, 5], [5, 2, 6], [6, 3, 7], [4, 5, 7], [5, 6, 7]])
#: 2 × 2 Gauss points in counter-clockwise order (``shell8.GAUSS2_XI``): two triangles.
_GAUSS4_TRIANGLES = np.array([[0, 1, 2], [0, 2, 3]])

#: Variable → (figure title, unit, scale from SI) of the three paper maps.
MAP_QUANTITIES = {
    "max_Mxx": ("Fig. 9: max longitudinal bending moment M$_{xx}$", "kNm/m", 1e-3),
    "max_Myy": ("Fig. 10: max lateral bending moment M$_{yy}$", "kNm/m", 1e-3),
    "max_sigma1": ("Fig. 11: max principal stress σ$_I$", "MPa", 1e-6),
}


@dataclass(frozen=True)
class MapGeometry:
    """What a map needs of the mesh: point coordinates (n_pts, 2) m, the point connectivity per
    element (n_el, 8) for nodal or (n_el, 4) for Gauss points (None: unknown), the panel of each
    point (−1: roadbed), the rail-seat positions and rail lines (None: not drawn), and the rectangles
    (x_min, x_max, y_min, y_max) m of the bed's voids and zones (empty: a uniform bed; see
    :func:`bed_outlines`)."""

    xy: np.ndarray
    cells: np.ndarray | None
    point_panel: np.ndarray
    seat_x: np.ndarray | None = None
    rail_y: np.ndarray | None = None
    voids: tuple[tuple[float, float, float, float], ...] = ()
    zones: tuple[tuple[float, float, float, float], ...] = ()

    def triangles(self, points: np.ndarray) -> np.ndarray:
        """Triangles (local to ``points``, the selected point ids) of the elements whose points are
        all selected."""
        local = -np.ones(self.xy.shape[0], dtype=np.int64)
        local[points] = np.arange(points.size)
        if self.cells is None:
            return np.zeros((0, 3), dtype=np.int64)
        cells = np.asarray(self.cells, dtype=np.int64)
        cells = cells[(local[cells] >= 0).all(axis=1)]
        split = _QUAD8_TRIANGLES if cells.shape[1] == 8 else _GAUSS4_TRIANGLES
        return local[cells[:, split].reshape(-1, 3)]


def bed_outlines(support) -> tuple[tuple[tuple[float, float, float, float], ...], tuple]:
    """The void and zone rectangles of a bed, for ``MapGeometry(voids=..., zones=...)``.

    Parameters
    ----------
    support : slabtrack.fe.foundation.FoundationSupport or None
        The model's non-uniform bed (``parts3d.foundation``); None: the uniform bed.

    Returns
    -------
    voids, zones : tuple of (x_min, x_max, y_min, y_max)
        Rectangles in m (model frame); both empty for a uniform bed.
    """
    if support is None:
        return (), ()
    return (tuple(tuple(float(a) for a in v) for v in support.voids),
            tuple(tuple(float(a) for a in z[:4]) for z in support.zones))


def _triangulation(geom: MapGeometry, points: np.ndarray):
    import matplotlib.tri as mtri

    xy = geom.xy[points]
    tris = geom.triangles(points)
    if tris.size:
        return mtri.Triangulation(xy[:, 0], xy[:, 1], tris)
    tri = mtri.Triangulation(xy[:, 0], xy[:, 1])
    pid = geom.point_panel[points]
    tri.set_mask(~(pid[tri.triangles] == pid[tri.triangles[:, :1]]).all(axis=1))  # no concrete at a joint
    return tri


def _outlines(ax, geom: MapGeometry, points: np.ndarray) -> None:
    """Panel outlines (the joints show as the double edges between panels), rails and seats."""
    from matplotlib.patches import Rectangle

    xy, pid = geom.xy[points], geom.point_panel[points]
    for p in np.unique(pid):
        q = xy[pid == p]
        x0, y0 = q.min(axis=0)
        x1, y1 = q.max(axis=0)
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="k", lw=1.2))
    xlo, xhi = xy[:, 0].min(), xy[:, 0].max()
    if geom.rail_y is not None:
        for y in geom.rail_y:
            ax.plot([xlo, xhi], [y, y], color="0.15", lw=0.9, ls="--")
    if geom.seat_x is not None and geom.rail_y is not None:
        xs = geom.seat_x[(geom.seat_x >= xlo) & (geom.seat_x <= xhi)]
        for y in geom.rail_y:
            ax.plot(xs, np.full(xs.size, y), "s", mfc="none", mec="k", ms=3.5, mew=0.6)
    for rects, colour, gid in ((geom.voids, "tab:red", "bed_void"), (geom.zones, "tab:blue", "bed_zone")):
        for r in rects:  # dashed: the bed below the slab, not an edge of the concrete; clipped to the map
            x0, x1 = max(r[0], xlo), min(r[1], xhi)
            y0, y1 = max(r[2], xy[:, 1].min()), min(r[3], xy[:, 1].max())
            if x1 <= x0 or y1 <= y0:
                continue
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=colour, lw=0.7, ls="--", gid=gid))


def draw_map(ax, fig, geom: MapGeometry, values: np.ndarray, points: np.ndarray, title: str, unit: str,
             levels: int = 20, cmap: str = "viridis") -> None:
    """One filled-contour map of ``values`` (at ``points``, display units) with its colour bar."""
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    tri = _triangulation(geom, points)
    cs = ax.tricontourf(tri, values, levels=levels, cmap=cmap)
    cax = make_axes_locatable(ax).append_axes("right", size="1.5%", pad=0.08)  # as tall as the map
    cb = fig.colorbar(cs, cax=cax, label=unit)
    cb.locator = MaxNLocator(4)
    cb.update_ticks()
    _outlines(ax, geom, points)
    j = int(np.argmax(values))
    ax.plot(geom.xy[points[j], 0], geom.xy[points[j], 1], "w*", ms=10, mec="k", mew=0.6)
    ax.set_title(f"{title}; maximum {values[j]:.3g} {unit}", fontsize=9)
    ax.set_xlabel("x along the track [m]")
    ax.set_ylabel("y lateral [m]")
    ax.set_aspect("equal")


def map_figures(geom: MapGeometry, fields: dict[str, np.ndarray], *, panel_only: bool = True,
                names: Sequence[str] | None = None):
    """One figure per quantity of ``fields`` (SI values per point, keys of :data:`MAP_QUANTITIES`):
    list of (name, matplotlib figure)."""
    from slabtrack.io.figures import subplots

    points = np.flatnonzero(geom.point_panel >= 0) if panel_only else np.arange(geom.xy.shape[0])
    span = np.ptp(geom.xy[points], axis=0)
    out = []
    for name in names or list(fields):
        title, unit, scale = MAP_QUANTITIES[name]
        fig, ax = subplots(figsize=(11, max(2.0, 10 * span[1] / max(span[0], 1e-9) + 1.1)))
        draw_map(ax, fig, geom, np.asarray(fields[name])[points] * scale, points, title, unit)
        out.append((name, fig))
    return out


def stacked_map_figure(geom: MapGeometry, fields: dict[str, np.ndarray], *, panel_only: bool = True,
                       width: float = 10.0, axes=None):
    """Figs. 9–11 stacked in one figure (one row and one colour bar per quantity).

    Parameters
    ----------
    geom : MapGeometry
        Mesh (m), panels, seats and rails.
    fields : dict of str to numpy.ndarray
        SI values per point (N·m/m, Pa), keys of :data:`MAP_QUANTITIES`, one row each in this order.
    panel_only : bool
        Draw the panel points only (True) or the roadbed too.
    width : float
        Width of a new figure, inches.
    axes : sequence of matplotlib.axes.Axes, optional
        One axes per quantity to draw into (e.g. ``plt.subplots(3, 1)[1]`` in a notebook); None: a
        new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn (that of ``axes[0]`` when ``axes`` is given); nothing is written and the
        backend is never switched.
    """
    from slabtrack.io.figures import subplots

    points = np.flatnonzero(geom.point_panel >= 0) if panel_only else np.arange(geom.xy.shape[0])
    if axes is None:
        span = np.ptp(geom.xy[points], axis=0)
        row = max(1.6, 0.9 * width * span[1] / max(span[0], 1e-9) + 0.9)
        fig, grid = subplots(len(fields), 1, figsize=(width, row * len(fields)), squeeze=False)
        axes = list(grid[:, 0])
    else:
        axes = list(np.ravel(np.asarray(axes, dtype=object)))
        if len(axes) != len(fields):
            raise ValueError(f"axes: {len(fields)} axes needed (one per map), got {len(axes)}")
        fig = axes[0].figure
    for ax, (name, v) in zip(axes, fields.items(), strict=True):
        title, unit, scale = MAP_QUANTITIES[name]
        draw_map(ax, ax.figure, geom, np.asarray(v)[points] * scale, points, title, unit)
    return fig


def save_map_figures(geom: MapGeometry, fields: dict[str, np.ndarray], folder: str | Path,
                     *, panel_only: bool = True) -> list[Path]:
    """``fig9_max_Mxx.png``, ``fig10_max_Myy.png``, ``fig11_max_sigma1.png`` in ``folder``."""
    from slabtrack.io.figures import save_png

    order = list(MAP_QUANTITIES)
    return [save_png(fig, Path(folder) / f"fig{9 + order.index(name)}_{name}.png")
            for name, fig in map_figures(geom, fields, panel_only=panel_only)]
