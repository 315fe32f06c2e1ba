"""Builder of the 3D finite-element slab-track model (spec dynamic_model.md §2; paper Section 3,
Table 1, Figs. 2–3).

Model: two Rayleigh–Timoshenko rails at y = ±0.75 m (DOFs w, θ) on rail pads, each pad n_x × n_y
parallel vertical spring–dampers over its footprint, joining the rail node through a rigid offset to
the panel (shell points through the shell shape functions; beam nodes through a rigid section);
discrete panels of ``seats_per_panel`` seats on a 3-direction slab mat; a continuous roadbed on a
vertical Winkler foundation.  Shells (``fe.elements.shell8``) only in the middle ``shell_panels``
panels, 3D beams (``fe.elements.frame``) elsewhere; the roadbed shell edges are tied to the roadbed
beam ends by the rigid-section MPC of spec §2.3, eliminated master–slave (q_full = T q).  The shell
zone starts and ends on panel joints, so the panel needs no MPC.  Clamped ends by default.

Frame: x along the track from the clamped end, y lateral, z **downward** with z = 0 at the
panel–roadbed interface (panel mid-surface at z = −t1/2, roadbed mid-surface at z = +t2/2); w and
wheel loads positive downward.

Full DOF numbering (the columns of ``T``):
    [rail 0 | rail 1 | panel beams | roadbed beams | panel shells | roadbed shell]
rails 2 DOFs/node (w, θ; θ with the sign of dw/dx), beams 6 DOFs/node (u, v, w, φx, θy, θz), shells
5 DOFs/node (u, v, w, θx, θy), all node-major.

``TrackModel.parts`` keys (all numpy arrays unless stated; "full" = full DOF numbering):
* ``"shell"`` — shell mesh of the shell zone, panels first (in x order) then the roadbed:
    - ``nodes`` (n_sn, 3): x, y, z of the mid-surface node;
    - ``elements`` (n_se, 8): node ids (rows of ``nodes``), shell8 node order (= VTK quad8);
    - ``node_dofs`` (n_sn, 5): full DOF numbers of (u, v, w, θx, θy) of each node;
    - ``element_dofs`` (n_se, 40): full DOF numbers of each element's 40-vector (node-major);
    - ``thickness``, ``E``, ``nu``, ``density`` (n_se,): section data per element (``density`` is the
      mass density used, which for a cracked panel with gross mass is ρ·t_gross/t);
    - ``is_panel`` (n_se,) bool; ``panel_id`` (n_se,) panel index along the track (−1: roadbed);
    - ``n_panel_elements`` int: the panel elements are rows [0, n_panel_elements).
* ``"beams"`` — beam parts of the outer zones: ``nodes`` (n_bn, 3), ``elements`` (n_be, 2),
  ``node_dofs`` (n_bn, 6) full DOFs of (u, v, w, φx, θy, θz), ``is_panel`` (n_be,), ``panel_id`` (n_be,).
* ``"rails"`` — ``x`` (n_rn,), ``y`` (2,), ``node_dofs`` (2, n_rn, 2) full DOFs of (w, θ).
* ``"pads"`` — ``seat_x`` (n_seats,), ``in_shell`` (n_seats,) bool, ``offsets`` (n_springs, 2).
* ``"layout"`` — dict: ``length``, ``panel_length``, ``seat_spacing``, ``n_panels``, ``shell_x``
  (x0, x1), ``shell_panel_ids`` (list), ``panel_x0`` (list, panel start positions).
* ``"n_full_dofs"`` int; ``"retained"`` (n_dofs,) full DOF number of each reduced DOF;
  ``"dof_x"`` (n_dofs,) x of the node of each reduced DOF (substructuring, ``modal.cms``).
* ``"sizes"`` — dict of counts (DOFs per part, elements) and the memory estimate used.

To recover shell stress resultants of reduced vectors φ (n_dofs[, n_modes]): q = T φ, then
``shell8.recover_resultants(op, shell8.element_vectors(q, parts["shell"]["element_dofs"]))`` with
``op = shell8.resultant_operator(nodes[elements][..., :2], thickness, E, nu)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError, require_positive
from slabtrack.fe.assembly import transformation_matrix
from slabtrack.fe.elements import frame, interface, shell8
from slabtrack.fe.elements.beam import BEAM_ELEMENT_VERSION, rayleigh_timoshenko_matrices
from slabtrack.fe.mesh import TrackLayout, divisions, slab_shell_meshes, track_layout
from slabtrack.fe.model import RailLine, TrackModel

TRACK3D_BUILDER_VERSION = 1


# ----------------------------------------------------------------------------------------------------
# sparse accumulation (one COO build per system matrix)
# ----------------------------------------------------------------------------------------------------

class _Coo:
    """COO accumulation directly in the reduced numbering (one build per system matrix).

    Elements whose DOFs are all retained or fixed are mapped through ``red`` (full → reduced, −1 for
    a fixed DOF, dropped); only the few elements touching an MPC slave are kept in full numbering
    and reduced as Tᵀ K_s T (master–slave elimination, spec §2.3)."""

    def __init__(self, n_red: int, red: np.ndarray, slave_mask: np.ndarray):
        self.n = n_red
        self.red = red.astype(np.int32)
        self.slave = slave_mask
        self.parts: dict[bool, tuple[list, list, list]] = {False: ([], [], []), True: ([], [], [])}

    def add(self, mats: np.ndarray, dofs: np.ndarray, scale: float = 1.0) -> None:
        """Stacked element matrices (n_el, m, m) on full DOFs (n_el, m)."""
        if mats.size == 0 or scale == 0.0:
            return
        touches = self.slave[dofs].any(axis=1)
        for full, sel in ((False, ~touches), (True, touches)):
            if not sel.any():
                continue
            d = dofs[sel].astype(np.int32) if full else self.red[dofs[sel]]
            n_el, m = d.shape
            rows, cols, vals = self.parts[full]
            rows.append(np.broadcast_to(d[:, :, None], (n_el, m, m)).ravel())
            cols.append(np.broadcast_to(d[:, None, :], (n_el, m, m)).ravel())
            vals.append((mats[sel] * scale).ravel())

    def _build(self, full: bool, n: int) -> sp.csr_matrix:
        rows, cols, vals = self.parts[full]
        if not vals:
            return sp.csr_matrix((n, n))
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        rows.clear()
        cols.clear()
        vals.clear()
        keep = (v != 0.0) & (r >= 0) & (c >= 0)
        return sp.csr_matrix((v[keep], (r[keep], c[keep])), shape=(n, n))

    def csr(self, T: sp.csr_matrix) -> sp.csr_matrix:
        A = self._build(False, self.n)
        S = self._build(True, T.shape[0])
        if S.nnz:
            A = A + (T.T @ S @ T)
        return A.tocsr()


# ----------------------------------------------------------------------------------------------------
# inputs and size estimate
# ----------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Props:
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


def _properties(config: SlabtrackConfig, panel_E: float | None, panel_t: float | None) -> _Props:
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
    return _Props(layout, h, E_p, t_p, cc.poisson, rho_p, E_r, d.t2, rb.poisson, rb.density, d.w1, d.w2)


def _rail_grid(layout: TrackLayout, per_bay: int) -> np.ndarray:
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
    p = _properties(config, None, None)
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
    n_rail = _rail_grid(lay, per_bay).size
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


def _check_memory(config: SlabtrackConfig) -> dict[str, float]:
    est = estimate_track3d(config)
    limit = config.track.mesh.max_memory_bytes
    if est["bytes_total"] > limit:
        raise SlabtrackInputError(
            "track.mesh.element_size",
            f"element size {config.track.mesh.element_size} m gives ~{est['n_dofs_full']:.3g} DOFs and an estimated "
            f"{est['bytes_total'] / 2**30:.1f} GiB, above track.mesh.max_memory_bytes = {limit / 2**30:.1f} GiB",
        )
    return est


# ----------------------------------------------------------------------------------------------------
# builder
# ----------------------------------------------------------------------------------------------------

def _cat(xs: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64)


def rigid_section_mpc(
    shell_dofs: np.ndarray, y: np.ndarray, z: np.ndarray, beam_dofs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rigid-section MPC of spec §2.3 as (slave, master, coefficient) triples for
    ``fe.assembly.transformation_matrix``.

    ``shell_dofs`` (n, 5) full DOFs (u, v, w, θx, θy) of the slave shell nodes at offsets (y, z) from
    the beam axis; ``beam_dofs`` (6,) the master (u, v, w, φx, θy, θz):
        u_k = u_b + z_k θy − y_k θz,  v_k = v_b − z_k φx,  w_k = w_b + y_k φx,  θx_k = φx,  θy_k = θy."""
    y = np.asarray(y, dtype=float)
    z = np.broadcast_to(np.asarray(z, dtype=float), y.shape)
    one = np.ones_like(y)
    md = beam_dofs
    rows = [
        (0, md[0], one), (0, md[4], z), (0, md[5], -y),
        (1, md[1], one), (1, md[3], -z),
        (2, md[2], one), (2, md[3], y),
        (3, md[3], one),
        (4, md[4], one),
    ]
    keep = [(c, m, k) for c, m, k in rows if np.any(k != 0)]  # zero offsets add no coupling
    slaves = np.concatenate([shell_dofs[:, c] for c, _, _ in keep])
    masters = np.concatenate([np.full(y.size, m) for _, m, _ in keep])
    coefs = np.concatenate([k for _, _, k in keep])
    return slaves, masters, coefs


def build_track3d(
    config: SlabtrackConfig, *, panel_E: float | None = None, panel_t: float | None = None
) -> TrackModel:
    """Assemble the reduced K, C, M of the 3D slab track (spec §2).

    ``panel_E``, ``panel_t`` override the panel modulus and thickness (cracked states of spec §8:
    (ii) E_c with the equivalent thickness, (iii) E_c,eff with the long-term equivalent thickness);
    whether the mass follows the equivalent thickness is ``track.cracked_panel_mass``."""
    p = _properties(config, panel_E, panel_t)
    est = _check_memory(config)
    trk = config.track
    lay = p.layout
    L = lay.length
    clamped = trk.layout.end_condition == "clamped"

    # ---------------- rails
    xr = _rail_grid(lay, trk.mesh.rail_elements_per_bay)
    n_rn = xr.size
    rail_y = np.array([-trk.rail.lateral_position, trk.rail.lateral_position])
    rail_dofs = np.arange(2 * n_rn * 2).reshape(2, n_rn, 2)
    n_full = rail_dofs.size

    # ---------------- beams (outer zones)
    xs0, xs1 = lay.shell_x
    is_shell_panel = lay.is_shell_panel()
    sec_p = frame.rect_section(p.w1, p.t_p, p.E_p, p.nu_p, p.rho_p)
    sec_r = frame.rect_section(p.w2, p.t_r, p.E_r, p.nu_r, p.rho_r)
    tol = 1e-9
    beam_nodes_x: list[np.ndarray] = []
    beam_elems: list[np.ndarray] = []
    beam_is_panel: list[np.ndarray] = []
    beam_panel_id: list[np.ndarray] = []
    beam_z: list[np.ndarray] = []
    n_bn = 0

    def add_beam(x: np.ndarray, panel: int) -> np.ndarray:
        nonlocal n_bn
        ids = n_bn + np.arange(x.size)
        beam_nodes_x.append(x)
        beam_z.append(np.full(x.size, -0.5 * p.t_p if panel >= 0 else 0.5 * p.t_r))
        beam_elems.append(np.stack([ids[:-1], ids[1:]], axis=1))
        beam_is_panel.append(np.full(x.size - 1, panel >= 0))
        beam_panel_id.append(np.full(x.size - 1, panel))
        n_bn += x.size
        return ids

    panel_first_node = -np.ones(lay.n_panels, dtype=np.int64)
    panel_first_rail = np.searchsorted(xr, lay.panel_x0 - tol)
    for k in np.flatnonzero(~is_shell_panel):  # one beam per panel (a handful), not per element
        x0 = lay.panel_x0[k]
        sel = (xr >= x0 - tol) & (xr <= x0 + lay.panel_length + tol)
        panel_first_node[k] = add_beam(xr[sel], int(k))[0]
    road_segments = []
    if lay.shell_panels == 0:
        road_segments.append(add_beam(xr, -1))
    else:
        if xs0 > tol:
            road_segments.append(add_beam(xr[xr <= xs0 + tol], -1))
        if xs1 < L - tol:
            road_segments.append(add_beam(xr[xr >= xs1 - tol], -1))
    bx = np.concatenate(beam_nodes_x) if beam_nodes_x else np.zeros(0)
    bz = np.concatenate(beam_z) if beam_z else np.zeros(0)
    be = np.concatenate(beam_elems) if beam_elems else np.zeros((0, 2), dtype=np.int64)
    be_is_panel = np.concatenate(beam_is_panel) if beam_is_panel else np.zeros(0, dtype=bool)
    be_panel_id = np.concatenate(beam_panel_id) if beam_panel_id else np.zeros(0, dtype=np.int64)
    beam_dofs = n_full + np.arange(6 * n_bn).reshape(n_bn, 6)
    n_full += 6 * n_bn

    # ---------------- shells (shell zone)
    has_shells = lay.shell_panels > 0
    if has_shells:
        meshes = slab_shell_meshes(lay, p.w1, p.w2, p.element_size)
        pn_counts = [m.nodes.shape[0] for m in meshes.panels]
        pn_offsets = np.concatenate([[0], np.cumsum(pn_counts)])
        n_pn = int(pn_offsets[-1])
        n_rdn = meshes.roadbed.nodes.shape[0]
        s_nodes_xy = np.concatenate([m.nodes for m in meshes.panels] + [meshes.roadbed.nodes])
        s_z = np.concatenate([np.full(n_pn, -0.5 * p.t_p), np.full(n_rdn, 0.5 * p.t_r)])
        p_elems = np.concatenate([m.elements + pn_offsets[i] for i, m in enumerate(meshes.panels)])
        r_elems = meshes.roadbed.elements + n_pn
        s_elems = np.concatenate([p_elems, r_elems])
        n_pe = p_elems.shape[0]
        n_se = s_elems.shape[0]
        s_node_dofs = n_full + np.arange(5 * s_nodes_xy.shape[0]).reshape(-1, 5)
        n_full += s_node_dofs.size
        s_el_dofs = s_node_dofs[s_elems].reshape(n_se, 40)
        is_panel_el = np.arange(n_se) < n_pe
        shell_ids = np.flatnonzero(is_shell_panel)
        n_pe_each = meshes.panels[0].elements.shape[0]
        panel_id_el = np.concatenate([np.repeat(shell_ids, n_pe_each), np.full(n_se - n_pe, -1)])
        t_el = np.where(is_panel_el, p.t_p, p.t_r)
        E_el = np.where(is_panel_el, p.E_p, p.E_r)
        nu_el = np.where(is_panel_el, p.nu_p, p.nu_r)
        rho_el = np.where(is_panel_el, p.rho_p, p.rho_r)
        xy_el = s_nodes_xy[s_elems]

    # ---------------- constraints: rigid-section MPC roadbed shell edge → roadbed beam end, ends
    slaves, masters, coefs = [], [], []
    if has_shells:
        road = meshes.roadbed
        for side, x_b in (("x0", xs0), ("x1", xs1)):
            seg = [s for s in road_segments if abs(bx[s[-1 if side == "x0" else 0]] - x_b) < tol]
            if not seg:
                continue
            mnode = seg[0][-1 if side == "x0" else 0]
            en = road.edge_nodes(side) + n_pn
            y = s_nodes_xy[en, 1]
            z = s_z[en] - bz[mnode]  # 0: the roadbed shell and beam share the mid-surface
            sl, ma, co = rigid_section_mpc(s_node_dofs[en], y, z, beam_dofs[mnode])
            slaves.append(sl)
            masters.append(ma)
            coefs.append(co)
    fixed = []
    end_nodes_beam = [] if bx.size == 0 else np.flatnonzero((bx < tol) | (bx > L - tol))
    if clamped:
        fixed.append(rail_dofs[:, [0, -1], :].ravel())
        if len(end_nodes_beam):
            fixed.append(beam_dofs[end_nodes_beam].ravel())
    elif len(end_nodes_beam):
        # free ends [assumption]: hold only the in-plane rigid-body motion (u, v, θz) of the roadbed
        rb_end = [n for n in end_nodes_beam if bz[n] > 0]
        fixed.append(beam_dofs[rb_end][:, [0, 1, 5]].ravel())
    if has_shells and (xs0 < tol or xs1 > L - tol):
        # the shell zone reaches a track end: clamp the roadbed shell edge there
        road = meshes.roadbed
        for side, x_b in (("x0", xs0), ("x1", xs1)):
            if (side == "x0" and x_b < tol) or (side == "x1" and x_b > L - tol):
                en = road.edge_nodes(side) + n_pn
                fixed.append((s_node_dofs[en] if clamped else s_node_dofs[en][:, [0, 1]]).ravel())
    T, retained = transformation_matrix(n_full, _cat(slaves), _cat(masters), _cat(coefs), _cat(fixed))
    red = -np.ones(n_full, dtype=np.int64)
    red[retained] = np.arange(retained.size)
    slave_mask = np.zeros(n_full, dtype=bool)
    slave_mask[_cat(slaves)] = True

    Kc, Cc, Mc = (_Coo(retained.size, red, slave_mask) for _ in range(3))
    beta = trk.concrete_damping

    # rails: EI, κGA, m, m r² of spec §2.1
    rr = trk.rail
    Kr, Mr = rayleigh_timoshenko_matrices(np.diff(xr), rr.EI, rr.kappa_GA, rr.mass_per_length, rr.rotary_inertia)
    for r in range(2):
        d = rail_dofs[r]
        el_d = np.concatenate([d[:-1], d[1:]], axis=1)
        Kc.add(Kr, el_d)
        Mc.add(Mr, el_d)

    # beams and their layers
    if be.shape[0]:
        Le = bx[be[:, 1]] - bx[be[:, 0]]
        el_d = beam_dofs[be].reshape(-1, 12)
        for mask, sec in ((be_is_panel, sec_p), (~be_is_panel, sec_r)):
            if not mask.any():
                continue
            Kb, Mb = frame.frame_matrices(Le[mask], sec)
            Kc.add(Kb, el_d[mask])
            Mc.add(Mb, el_d[mask])
            Cc.add(Kb, el_d[mask], beta)
        # foundation under the roadbed beams
        kf, cf = trk.foundation.stiffness, trk.foundation.damping
        road_el = np.flatnonzero(~be_is_panel)
        if road_el.size:
            Kf = frame.beam_layer_matrices(Le[road_el], p.w2, (0.0, 0.0, kf), (sec_r, p.t_r))
            Kc.add(Kf, el_d[road_el])
            Cc.add(Kf, el_d[road_el], cf / kf)
        # slab mat between each panel-beam element and the roadbed-beam element below it
        pan_el = np.flatnonzero(be_is_panel)
        if pan_el.size:
            x_mid_p = 0.5 * (bx[be[pan_el, 0]] + bx[be[pan_el, 1]])
            x_mid_r = 0.5 * (bx[be[road_el, 0]] + bx[be[road_el, 1]])
            order = np.argsort(x_mid_r)
            below = road_el[order[np.searchsorted(x_mid_r[order], x_mid_p)]]
            km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
            Km = frame.beam_layer_matrices(Le[pan_el], p.w1, (sr * km, sr * km, km), (sec_p, p.t_p), (sec_r, p.t_r))
            pair_d = np.concatenate([el_d[pan_el], el_d[below]], axis=1)
            Kc.add(Km, pair_d)
            Cc.add(Km, pair_d, cm / km)

    # shells and their layers
    if has_shells:
        sm = shell8.shell8_matrices(xy_el, t_el, E_el, nu_el, rho_el)
        Kc.add(sm.K_membrane, s_el_dofs[:, shell8.MEMBRANE_DOFS])
        Kc.add(sm.K_plate, s_el_dofs[:, shell8.PLATE_DOFS])
        Cc.add(sm.K_membrane, s_el_dofs[:, shell8.MEMBRANE_DOFS], beta)
        Cc.add(sm.K_plate, s_el_dofs[:, shell8.PLATE_DOFS], beta)
        for comp in range(5):
            fac = sm.rho_t if comp < 3 else sm.rho_t3
            Mc.add(sm.mass_gram * fac[:, None, None], s_el_dofs[:, np.arange(8) * 5 + comp])
        gram = sm.mass_gram
        # Winkler foundation under the roadbed shell
        kf, cf = trk.foundation.stiffness, trk.foundation.damping
        r_sel = slice(n_pe, n_se)
        loc, Kw = interface.winkler_block(xy_el[r_sel], kf, gram=gram[r_sel])
        Kc.add(Kw, s_el_dofs[r_sel][:, loc])
        Cc.add(Kw, s_el_dofs[r_sel][:, loc], cf / kf)
        # slab mat: panel element over its coincident roadbed element, offsets ±t/2
        km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
        rb_el = n_pe + meshes.panel_to_roadbed
        pair = np.concatenate([s_el_dofs[:n_pe], s_el_dofs[rb_el]], axis=1)
        for loc, Kb in interface.slab_mat_blocks(
            xy_el[:n_pe], (sr * km, sr * km, km), p.t_p, p.t_r, gram=gram[:n_pe]
        ):
            Kc.add(Kb, pair[:, loc])
            Cc.add(Kb, pair[:, loc], cm / km)

    # rail pads: n_x × n_y springs per seat, rail node (rigid offset) → panel
    pad = trk.pad
    offs = interface.footprint_offsets(pad.footprint_x, pad.footprint_y, pad.springs_x, pad.springs_y)
    ns = offs.shape[0]
    seat_x = lay.seat_x
    seat_panel = (seat_x // lay.panel_length).astype(np.int64)
    seat_in_shell = is_shell_panel[seat_panel]
    seat_node = np.searchsorted(xr, seat_x - tol)
    k_s, c_s = pad.stiffness / ns, pad.damping / ns
    for r in range(2):
        # shell seats
        s_idx = np.flatnonzero(seat_in_shell)
        if s_idx.size:
            px = (seat_x[s_idx, None] + offs[None, :, 0]).ravel()
            py = np.broadcast_to(rail_y[r] + offs[None, :, 1], (s_idx.size, ns)).ravel()
            dx = np.broadcast_to(offs[None, :, 0], (s_idx.size, ns)).ravel()
            pid = np.repeat(seat_panel[s_idx], ns)
            loc_panel = np.searchsorted(shell_ids, pid)
            m0 = meshes.panels[0]
            hx = np.diff(m0.x_lines)[0]
            hy = np.diff(m0.y_lines)[0]
            xp0 = lay.panel_x0[pid]
            ei = np.clip(((px - xp0) // hx).astype(np.int64), 0, m0.nx - 1)
            ej = np.clip(((py - m0.y_lines[0]) // hy).astype(np.int64), 0, m0.ny - 1)
            el = loc_panel * n_pe_each + ei * m0.ny + ej
            Nw = shell8.point_weights(xy_el[el], np.stack([px, py], axis=1))
            a = interface.pad_coefficients_shell(dx, Nw)
            rn = np.repeat(seat_node[s_idx], ns)
            dofs = np.concatenate([rail_dofs[r, rn], s_el_dofs[el][:, np.arange(8) * 5 + 2]], axis=1)
            Kp = interface.point_springs(k_s, a)
            Kc.add(Kp, dofs)
            Cc.add(Kp, dofs, c_s / k_s)
        # beam seats
        b_idx = np.flatnonzero(~seat_in_shell)
        if b_idx.size:
            # panel beams have contiguous node ids on the rail grid: offset of the seat from the panel start
            sp_ = seat_panel[b_idx]
            first = panel_first_node[sp_]
            bnode = np.repeat(first + seat_node[b_idx] - panel_first_rail[sp_], ns)
            dx = np.tile(offs[:, 0], b_idx.size)
            dy = np.tile(offs[:, 1], b_idx.size) + rail_y[r]
            Rw = frame.rigid_point_rows(dx, dy)[:, 2, :]
            a = np.concatenate([np.ones((dx.size, 1)), dx[:, None], -Rw], axis=1)
            rn = np.repeat(seat_node[b_idx], ns)
            dofs = np.concatenate([rail_dofs[r, rn], beam_dofs[bnode]], axis=1)
            Kp = interface.point_springs(k_s, a)
            Kc.add(Kp, dofs)
            Cc.add(Kp, dofs, c_s / k_s)

    Kr_ = Kc.csr(T)
    Cr_ = Cc.csr(T)
    Mr_ = Mc.csr(T)

    rails = tuple(
        RailLine(y=float(rail_y[r]), x=xr.copy(), w_dofs=red[rail_dofs[r, :, 0]], theta_dofs=red[rail_dofs[r, :, 1]])
        for r in range(2)
    )

    full_x = np.empty(n_full)
    full_x[rail_dofs] = xr[None, :, None]
    if n_bn:
        full_x[beam_dofs] = bx[:, None]
    if has_shells:
        full_x[s_node_dofs] = s_nodes_xy[:, :1]
    parts: dict = {
        "n_full_dofs": n_full,
        "dof_x": full_x[retained],
        "retained": retained,
        "rails": {"x": xr, "y": rail_y, "node_dofs": rail_dofs},
        "beams": {
            "nodes": np.stack([bx, np.zeros_like(bx), bz], axis=1),
            "elements": be,
            "node_dofs": beam_dofs,
            "is_panel": be_is_panel,
            "panel_id": be_panel_id,
        },
        "pads": {"seat_x": seat_x, "in_shell": seat_in_shell, "offsets": offs},
        "layout": {
            "length": L,
            "panel_length": lay.panel_length,
            "seat_spacing": lay.seat_spacing,
            "n_panels": lay.n_panels,
            "shell_x": (xs0, xs1),
            "shell_panel_ids": [int(i) for i in np.flatnonzero(is_shell_panel)],
            "panel_x0": [float(x) for x in lay.panel_x0],
        },
    }
    if has_shells:
        parts["shell"] = {
            "nodes": np.column_stack([s_nodes_xy, s_z]),
            "elements": s_elems,
            "node_dofs": s_node_dofs,
            "element_dofs": s_el_dofs,
            "thickness": t_el,
            "E": E_el,
            "nu": nu_el,
            "density": rho_el,
            "is_panel": is_panel_el,
            "panel_id": panel_id_el,
            "n_panel_elements": n_pe,
        }
    n_shell_dofs = int(s_node_dofs.size) if has_shells else 0
    parts["sizes"] = {
        "n_dofs": int(retained.size),
        "n_full_dofs": int(n_full),
        "n_shell_dofs": n_shell_dofs,
        "n_shell_elements": int(n_se) if has_shells else 0,
        "n_beam_elements": int(be.shape[0]),
        "n_rail_nodes": int(n_rn),
        "n_pad_springs": int(2 * lay.n_seats * ns),
        "estimate": est,
    }
    inputs = {
        "builder": "track3d",
        "versions": {
            "builder": TRACK3D_BUILDER_VERSION,
            "shell8": shell8.SHELL8_ELEMENT_VERSION,
            "frame": frame.FRAME_ELEMENT_VERSION,
            "beam": BEAM_ELEMENT_VERSION,
        },
        "design": config.design.model_dump(mode="json"),
        "track": trk.model_dump(mode="json"),
        "panel": {"E": p.E_p, "t": p.t_p, "nu": p.nu_p, "rho": p.rho_p, "overrides": {"E": panel_E, "t": panel_t}},
        "roadbed": {"E": p.E_r, "t": p.t_r, "nu": p.nu_r, "rho": p.rho_r},
    }
    return TrackModel(K=Kr_, C=Cr_, M=Mr_, rails=rails, T=T, parts=parts, inputs=inputs)
