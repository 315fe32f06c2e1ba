"""Inputs of the 3D track builder (``fe.track3d``): the checked section and layout properties,
the rail node grid, and the DOF count and memory estimate made before anything is built."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError, require_positive
from slabtrack.fe.mesh import TrackLayout, divisions, track_layout


@dataclass(frozen=True)
class TrackProperties:
    """Checked panel and roadbed properties of one build (SI)."""

    layout: TrackLayout
    element_size: float
    E_p: float
    t_p: float
    nu_p: float
    rho_p: float  # effective density (gross mass if cracked)
    E_r: float
    t_r: float
    nu_r: float
    rho_r: float
    w1: float
    w2: float


def track_properties(config: SlabtrackConfig, panel_E: float | None, panel_t: float | None) -> TrackProperties:
    """The properties of the 3D build of ``config`` (overrides: cracked panel states), checked."""
    d, trk = config.design, config.track
    if d.single_layer:
        raise SlabtrackInputError("design.t2", "the 3D track model needs a roadbed (t2 > 0)")
    if d.w2 < d.w1:
        raise SlabtrackInputError("design.w2", f"roadbed width {d.w2} m is narrower than the panel ({d.w1} m)")
    lay = trk.layout
    layout = track_layout(lay.seat_spacing, lay.n_seats, lay.seats_per_panel, lay.shell_panels)
    h = require_positive("track.mesh.element_size", trk.mesh.element_size)
    if h > min(layout.panel_length, d.w1):
        raise SlabtrackInputError(
            "track.mesh.element_size", f"{h} m is larger than the panel ({layout.panel_length} × {d.w1} m)"
        )
    rail_y = trk.rail.lateral_position
    half = 0.5 * trk.pad.footprint_y
    if rail_y + half > 0.5 * d.w1:
        raise SlabtrackInputError("track.rail.lateral_position", f"rail pad at |y| = {rail_y} m is off the panel")
    if trk.pad.footprint_x >= lay.seat_spacing:
        raise SlabtrackInputError("track.pad.footprint_x", "pad footprint longer than the seat spacing")
    cc = config.materials.concrete_class(d.panel_class, field="design.panel_class")
    E_p = cc.E_cm if panel_E is None else require_positive("panel_E", panel_E)
    t_p = d.t1 if panel_t is None else require_positive("panel_t", panel_t)
    rho_p = cc.density
    if panel_t is not None and trk.cracked_panel_mass == "gross":
        rho_p = cc.density * d.t1 / t_p  # cracking removes stiffness, not concrete
    rb = config.materials.roadbed
    E_r = rb.E if trk.roadbed_E is None else trk.roadbed_E
    return TrackProperties(layout, h, E_p, t_p, cc.poisson, rho_p, E_r, d.t2, rb.poisson, rb.density, d.w1, d.w2)


def rail_grid(layout: TrackLayout, per_bay: int) -> np.ndarray:
    """Rail node x: ``per_bay`` equal elements per seat bay plus a node at every seat."""
    grid = np.linspace(0.0, layout.length, layout.n_seats * per_bay + 1)
    x = np.concatenate([grid, layout.seat_x])
    return np.unique(np.round(x, 9))


def estimate_track3d(config: SlabtrackConfig, element_size: float | None = None) -> dict[str, float]:
    """DOF counts and a memory estimate of the 3D model, without building it.

    ``bytes_assembly``: COO entries of K, C, M (int32 indices + float64, with the CSR conversion);
    ``bytes_factor``: a sparse LDLᵀ of K − σM with profile ≈ the DOFs of one cross-section of the
    two shell layers (the slab is a long narrow strip, so nested dissection cuts across it)."""
    if element_size is not None:
        config = config.updated({"track": {"mesh": {"element_size": element_size}}})
    p = track_properties(config, None, None)
    lay = p.layout
    nxp = divisions(lay.panel_length, p.element_size)
    nyp = divisions(p.w1, p.element_size)
    side = 0.5 * (p.w2 - p.w1)
    nys = divisions(side, p.element_size) if side > 1e-12 else 0
    nyr = nyp + 2 * nys
    nx_r = nxp * lay.shell_panels
    n_pe = nxp * nyp * lay.shell_panels
    n_re = nx_r * nyr
    n_pn = lay.shell_panels * ((2 * nxp + 1) * (2 * nyp + 1) - nxp * nyp)
    n_rn = (2 * nx_r + 1) * (2 * nyr + 1) - nx_r * nyr if lay.shell_panels else 0
    n_shell_dofs = 5 * (n_pn + n_rn)
    per_bay = config.track.mesh.rail_elements_per_bay
    n_rail = rail_grid(lay, per_bay).size
    beam_len = lay.length - lay.shell_panels * lay.panel_length
    n_beam_nodes = 2 * int(round(beam_len / lay.seat_spacing * per_bay)) + 2 * lay.n_panels
    n_dofs = n_shell_dofs + 6 * n_beam_nodes + 4 * n_rail
    shell_k = (n_pe + n_re) * (16 * 16 + 24 * 24)
    mat_k = n_pe * (32 * 32 * 2 + 16 * 16)
    found_k = n_re * 64
    mass = (n_pe + n_re) * 5 * 64
    entries = 2 * (shell_k + mat_k + found_k) + mass + n_beam_nodes * 24 * 24 * 3
    bytes_assembly = entries * 16 * 2.5
    profile = 5 * ((2 * nyp + 1) + (2 * nyr + 1)) * 2
    bytes_factor = n_shell_dofs * profile * 8.0 * 1.5
    return {
        "n_shell_elements": n_pe + n_re,
        "n_shell_nodes": n_pn + n_rn,
        "n_shell_dofs": n_shell_dofs,
        "n_dofs_full": n_dofs,
        "coo_entries": entries,
        "bytes_assembly": bytes_assembly,
        "bytes_factor": bytes_factor,
        "bytes_total": bytes_assembly + bytes_factor,
    }


def check_memory(config: SlabtrackConfig) -> dict[str, float]:
    """The estimate of ``config``; an input error if it exceeds ``track.mesh.max_memory_bytes``."""
    est = estimate_track3d(config)
    limit = config.track.mesh.max_memory_bytes
    if est["bytes_total"] > limit:
        raise SlabtrackInputError(
            "track.mesh.element_size",
            f"element size {config.track.mesh.element_size} m gives ~{est['n_dofs_full']:.3g} DOFs and an estimated "
            f"{est['bytes_total'] / 2**30:.1f} GiB, above track.mesh.max_memory_bytes = {limit / 2**30:.1f} GiB",
        )
    return est
