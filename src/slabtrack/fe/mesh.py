"""Structured 8-node meshes of the panels and the roadbed, and the track layout (docs/fe_model.md, Track data).

Layout [paper]: ``n_seats`` rail seats at x = (j + ½)·l, discrete panels of ``seats_per_panel`` seats
(5.2 m for 8 × 0.65 m) with joints between them, a continuous roadbed, shells for the
``shell_panels`` panels in the middle of the track and beams elsewhere.  Panel and roadbed share
the x grid, and the roadbed y grid contains the panel edges, so each panel element lies exactly on
one roadbed element (the slab-mat interface integrates over coincident element pairs).

Everything here is index arithmetic on numpy grids; there are no loops over nodes or elements.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slabtrack.errors import SlabtrackInputError


@dataclass(frozen=True)
class ShellMesh:
    """A structured quad8 mesh on the rectangle spanned by ``x_lines`` × ``y_lines``.

    ``nodes`` (n, 2) x, y; ``elements`` (n_el, 8) in the shell8 node order; ``grid`` (2nx+1, 2ny+1)
    node id of each point of the half-step grid (−1 at element centres); element (i, j) is row
    ``i·ny + j``."""

    nodes: np.ndarray
    elements: np.ndarray
    grid: np.ndarray
    x_lines: np.ndarray
    y_lines: np.ndarray

    @property
    def nx(self) -> int:
        return self.x_lines.size - 1

    @property
    def ny(self) -> int:
        return self.y_lines.size - 1

    def edge_nodes(self, side: str) -> np.ndarray:
        """Node ids on one edge, ordered along it: ``side`` in {"x0", "x1", "y0", "y1"}."""
        g = {"x0": self.grid[0, :], "x1": self.grid[-1, :], "y0": self.grid[:, 0], "y1": self.grid[:, -1]}[side]
        return g[g >= 0]

    def element_xy(self) -> np.ndarray:
        return self.nodes[self.elements]


def structured_quad8(x_lines: np.ndarray, y_lines: np.ndarray) -> ShellMesh:
    """Quad8 mesh with element edges on ``x_lines`` × ``y_lines`` (both ascending)."""
    x_lines = np.asarray(x_lines, dtype=float)
    y_lines = np.asarray(y_lines, dtype=float)
    nx, ny = x_lines.size - 1, y_lines.size - 1
    xh = np.empty(2 * nx + 1)
    xh[0::2] = x_lines
    xh[1::2] = 0.5 * (x_lines[:-1] + x_lines[1:])
    yh = np.empty(2 * ny + 1)
    yh[0::2] = y_lines
    yh[1::2] = 0.5 * (y_lines[:-1] + y_lines[1:])
    I, J = np.meshgrid(np.arange(2 * nx + 1), np.arange(2 * ny + 1), indexing="ij")
    present = ~((I % 2 == 1) & (J % 2 == 1))
    grid = np.full(I.shape, -1, dtype=np.int64)
    grid[present] = np.arange(int(present.sum()))
    nodes = np.stack([xh[I[present]], yh[J[present]]], axis=-1)
    ei, ej = np.meshgrid(2 * np.arange(nx), 2 * np.arange(ny), indexing="ij")
    ei, ej = ei.ravel(), ej.ravel()
    offsets = np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 0], [2, 1], [1, 2], [0, 1]])
    elements = grid[ei[:, None] + offsets[None, :, 0], ej[:, None] + offsets[None, :, 1]]
    return ShellMesh(nodes, elements, grid, x_lines, y_lines)


def divisions(length: float, size: float) -> int:
    """Number of elements of about ``size`` on ``length`` (at least 1)."""
    return max(1, int(round(length / size)))


@dataclass(frozen=True)
class TrackLayout:
    """Geometry of the track along x (docs/fe_model.md, Track data)."""

    seat_spacing: float
    n_seats: int
    seats_per_panel: int
    n_panels: int
    shell_first_panel: int  # index of the first shell panel
    shell_panels: int

    @property
    def length(self) -> float:
        return self.n_seats * self.seat_spacing

    @property
    def panel_length(self) -> float:
        return self.seats_per_panel * self.seat_spacing

    @property
    def seat_x(self) -> np.ndarray:
        return (np.arange(self.n_seats) + 0.5) * self.seat_spacing

    @property
    def panel_x0(self) -> np.ndarray:
        return np.arange(self.n_panels) * self.panel_length

    @property
    def shell_x(self) -> tuple[float, float]:
        """x range of the shell zone (both ends on panel joints)."""
        x0 = self.shell_first_panel * self.panel_length
        return x0, x0 + self.shell_panels * self.panel_length

    def is_shell_panel(self) -> np.ndarray:
        p = np.arange(self.n_panels)
        return (p >= self.shell_first_panel) & (p < self.shell_first_panel + self.shell_panels)


def track_layout(seat_spacing: float, n_seats: int, seats_per_panel: int, shell_panels: int) -> TrackLayout:
    """Check and centre the shell zone; the track must hold a whole number of panels."""
    if n_seats % seats_per_panel:
        raise SlabtrackInputError(
            "track.layout.n_seats", f"{n_seats} seats is not a whole number of {seats_per_panel}-seat panels"
        )
    n_panels = n_seats // seats_per_panel
    if shell_panels > n_panels:
        raise SlabtrackInputError("track.layout.shell_panels", f"{shell_panels} > {n_panels} panels on the track")
    first = (n_panels - shell_panels) // 2
    return TrackLayout(seat_spacing, n_seats, seats_per_panel, n_panels, first, shell_panels)


@dataclass(frozen=True)
class SlabShellMeshes:
    """Shell meshes of the shell zone: one mesh per shell panel (discrete panels: no shared nodes at
    the joints) and one continuous roadbed mesh.

    ``panel_to_roadbed`` (n_panel_el,) gives for each panel element (panels concatenated in order) the
    coincident roadbed element."""

    panels: tuple[ShellMesh, ...]
    roadbed: ShellMesh
    panel_to_roadbed: np.ndarray


def slab_shell_meshes(layout: TrackLayout, w1: float, w2: float, element_size: float) -> SlabShellMeshes:
    """Structured quad8 meshes of the shell zone (docs/fe_model.md, Shells, interfaces and joints; average element length ``element_size``)."""
    Lp = layout.panel_length
    nxp = divisions(Lp, element_size)
    nyp = divisions(w1, element_size)
    side = 0.5 * (w2 - w1)
    nys = divisions(side, element_size) if side > 1e-12 else 0
    x0, _ = layout.shell_x
    y_panel = np.linspace(-0.5 * w1, 0.5 * w1, nyp + 1)
    panels = tuple(
        structured_quad8(x0 + k * Lp + np.linspace(0.0, Lp, nxp + 1), y_panel) for k in range(layout.shell_panels)
    )
    x_road = np.concatenate(
        [x0 + k * Lp + np.linspace(0.0, Lp, nxp + 1)[(1 if k else 0):] for k in range(layout.shell_panels)]
    )
    if nys:
        y_side = np.linspace(-0.5 * w2, -0.5 * w1, nys + 1)
        y_road = np.concatenate([y_side[:-1], y_panel, -y_side[::-1][1:]])
    else:
        y_road = y_panel
    roadbed = structured_quad8(x_road, y_road)
    # panel element (k, i, j) sits on roadbed element (k·nxp + i, j + nys)
    k, i, j = np.meshgrid(np.arange(layout.shell_panels), np.arange(nxp), np.arange(nyp), indexing="ij")
    p2r = ((k * nxp + i) * roadbed.ny + j + nys).ravel()
    return SlabShellMeshes(panels, roadbed, p2r)
