"""Builder of the 3D finite-element slab-track model (docs/fe_model.md; paper Section 3, Table 1,
Figs. 2–3).

Model: two Rayleigh–Timoshenko rails at y = ±0.75 m (DOFs w, θ) on rail pads, each pad n_x × n_y
parallel vertical spring–dampers over its footprint, joining the rail node through a rigid offset to
the panel (shell points through the shell shape functions; beam nodes through a rigid section);
discrete panels of ``seats_per_panel`` seats on a 3-direction slab mat; a continuous roadbed on a
vertical Winkler foundation.  Shells (``fe.elements.shell8``) only in the middle ``shell_panels``
panels, 3D beams (``fe.elements.frame``) elsewhere; the roadbed shell edges are tied to the roadbed
beam ends by a rigid-section MPC (docs/fe_model.md "Constraints"), eliminated master–slave
(q_full = T q).  The shell zone starts and ends on panel joints, so the panel needs no MPC.  Clamped
ends by default.

Frame: x along the track from the clamped end, y lateral, z **downward** with z = 0 at the
panel–roadbed interface (panel mid-surface at z = −t1/2, roadbed mid-surface at z = +t2/2); w and
wheel loads positive downward.

Full DOF numbering (the columns of ``T``):
    [rail 0 | rail 1 | panel beams | roadbed beams | panel shells | roadbed shell]
rails 2 DOFs/node (w, θ; θ with the sign of dw/dx), beams 6 DOFs/node (u, v, w, φx, θy, θz), shells
5 DOFs/node (u, v, w, θx, θy), all node-major.  The typed parts (:class:`slabtrack.fe.model.Track3DParts`)
document every array.

The build runs in steps over one :class:`slabtrack.fe.assembly.SystemAssembler`: number the rails,
beams and shells; collect the constraints (MPC and supports) into ``T``; then add the rails, beams
(with their foundation and slab mat), shells (with theirs) and pads.

To recover shell stress resultants of reduced vectors φ (n_dofs[, n_modes]): q = T φ, then
``shell8.recover_resultants(op, shell8.element_vectors(q, model.shell.element_dofs))`` with
``op = shell8.resultant_operator(nodes[elements][..., :2], thickness, E, nu)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from slabtrack.config import SlabtrackConfig
from slabtrack.fe.assembly import SystemAssembler, transformation_matrix
from slabtrack.fe.elements import frame, interface, shell8
from slabtrack.fe.elements.beam import BEAM_ELEMENT_VERSION, GAUSS6_XI, rayleigh_timoshenko_matrices
from slabtrack.fe.foundation import FoundationSupport, foundation_inputs, foundation_support, section_moments
from slabtrack.fe.mesh import SlabShellMeshes, slab_shell_meshes
from slabtrack.fe.model import (
    BeamZone,
    DofMap,
    ModelLayout,
    Pads,
    RailLine,
    Rails,
    RailSection,
    ShellZone,
    Track3DParts,
    TrackModel,
)
from slabtrack.fe.track3d_inputs import (  # noqa: F401  (estimate_track3d is part of this module's API)
    TrackProperties,
    check_memory,
    estimate_track3d,
    rail_grid,
    track_properties,
)

TRACK3D_BUILDER_VERSION = 1

_TOL = 1e-9  # m: coordinate tolerance of the node searches


# ----------------------------------------------------------------------------------------------------
# builder steps
# ----------------------------------------------------------------------------------------------------

def _cat(xs: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64)


def rigid_section_mpc(
    shell_dofs: np.ndarray, y: np.ndarray, z: np.ndarray, beam_dofs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rigid-section MPC (docs/fe_model.md "Constraints") as (slave, master, coefficient) triples
    for ``fe.assembly.transformation_matrix``.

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


@dataclass
class _BeamMesh:
    """The outer-zone beams while building: one beam per non-shell panel, roadbed segments."""

    x: np.ndarray
    z: np.ndarray
    elements: np.ndarray
    is_panel: np.ndarray
    panel_id: np.ndarray
    node_dofs: np.ndarray
    panel_first_node: np.ndarray  # (n_panels,) first beam node of each beam panel (−1: shell panel)
    road_segments: list[np.ndarray]  # node ids of each roadbed beam segment


@dataclass
class _ShellMesh:
    """The shell zone while building (``meshes`` keeps the structured grids for the pad search)."""

    meshes: SlabShellMeshes
    xy: np.ndarray  # (n_sn, 2)
    z: np.ndarray
    elements: np.ndarray
    node_dofs: np.ndarray
    element_dofs: np.ndarray
    n_panel_nodes: int
    n_panel_elements: int
    shell_panel_ids: np.ndarray
    t: np.ndarray
    E: np.ndarray
    nu: np.ndarray
    rho: np.ndarray
    panel_id: np.ndarray

    @cached_property
    def xy_el(self) -> np.ndarray:
        return self.xy[self.elements]

    @property
    def is_panel(self) -> np.ndarray:
        return np.arange(self.elements.shape[0]) < self.n_panel_elements


def _number_beams(p: TrackProperties, xr: np.ndarray, n_full: int) -> _BeamMesh:
    """Beam nodes on the rail grid: one beam per panel outside the shell zone, roadbed segments
    before and after it; DOFs numbered from ``n_full``."""
    lay = p.layout
    xs0, xs1 = lay.shell_x
    nodes_x, elems, is_panel, panel_id, zs = [], [], [], [], []
    n_bn = 0

    def add_beam(x: np.ndarray, panel: int) -> np.ndarray:
        nonlocal n_bn
        ids = n_bn + np.arange(x.size)
        nodes_x.append(x)
        zs.append(np.full(x.size, -0.5 * p.t_p if panel >= 0 else 0.5 * p.t_r))
        elems.append(np.stack([ids[:-1], ids[1:]], axis=1))
        is_panel.append(np.full(x.size - 1, panel >= 0))
        panel_id.append(np.full(x.size - 1, panel))
        n_bn += x.size
        return ids

    panel_first_node = -np.ones(lay.n_panels, dtype=np.int64)
    for k in np.flatnonzero(~lay.is_shell_panel()):  # one beam per panel (a handful), not per element
        x0 = lay.panel_x0[k]
        sel = (xr >= x0 - _TOL) & (xr <= x0 + lay.panel_length + _TOL)
        panel_first_node[k] = add_beam(xr[sel], int(k))[0]
    road = []
    if lay.shell_panels == 0:
        road.append(add_beam(xr, -1))
    else:
        if xs0 > _TOL:
            road.append(add_beam(xr[xr <= xs0 + _TOL], -1))
        if xs1 < lay.length - _TOL:
            road.append(add_beam(xr[xr >= xs1 - _TOL], -1))
    return _BeamMesh(
        x=np.concatenate(nodes_x) if nodes_x else np.zeros(0),
        z=np.concatenate(zs) if zs else np.zeros(0),
        elements=np.concatenate(elems) if elems else np.zeros((0, 2), dtype=np.int64),
        is_panel=np.concatenate(is_panel) if is_panel else np.zeros(0, dtype=bool),
        panel_id=np.concatenate(panel_id) if panel_id else np.zeros(0, dtype=np.int64),
        node_dofs=n_full + np.arange(6 * n_bn).reshape(n_bn, 6),
        panel_first_node=panel_first_node,
        road_segments=road,
    )


def _number_shells(p: TrackProperties, n_full: int) -> _ShellMesh | None:
    """Shell meshes of the shell-zone panels and the roadbed below them; DOFs from ``n_full``."""
    lay = p.layout
    if lay.shell_panels == 0:
        return None
    meshes = slab_shell_meshes(lay, p.w1, p.w2, p.element_size)
    pn_offsets = np.concatenate([[0], np.cumsum([m.nodes.shape[0] for m in meshes.panels])])
    n_pn = int(pn_offsets[-1])
    n_rdn = meshes.roadbed.nodes.shape[0]
    xy = np.concatenate([m.nodes for m in meshes.panels] + [meshes.roadbed.nodes])
    z = np.concatenate([np.full(n_pn, -0.5 * p.t_p), np.full(n_rdn, 0.5 * p.t_r)])
    p_elems = np.concatenate([m.elements + pn_offsets[i] for i, m in enumerate(meshes.panels)])
    elems = np.concatenate([p_elems, meshes.roadbed.elements + n_pn])
    n_pe, n_se = p_elems.shape[0], elems.shape[0]
    node_dofs = n_full + np.arange(5 * xy.shape[0]).reshape(-1, 5)
    is_panel = np.arange(n_se) < n_pe
    shell_ids = np.flatnonzero(lay.is_shell_panel())
    n_pe_each = meshes.panels[0].elements.shape[0]
    return _ShellMesh(
        meshes=meshes, xy=xy, z=z, elements=elems, node_dofs=node_dofs,
        element_dofs=node_dofs[elems].reshape(n_se, 40), n_panel_nodes=n_pn, n_panel_elements=n_pe,
        shell_panel_ids=shell_ids,
        t=np.where(is_panel, p.t_p, p.t_r), E=np.where(is_panel, p.E_p, p.E_r),
        nu=np.where(is_panel, p.nu_p, p.nu_r), rho=np.where(is_panel, p.rho_p, p.rho_r),
        panel_id=np.concatenate([np.repeat(shell_ids, n_pe_each), np.full(n_se - n_pe, -1)]),
    )


def _constraints(
    p: TrackProperties, clamped: bool, rail_dofs: np.ndarray, beams: _BeamMesh, shells: _ShellMesh | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(slaves, masters, coefficients, fixed): the rigid-section MPC of the roadbed shell edges on
    the roadbed beam ends, and the end supports."""
    L = p.layout.length
    xs0, xs1 = p.layout.shell_x
    bx, bz, bdofs = beams.x, beams.z, beams.node_dofs
    slaves, masters, coefs, fixed = [], [], [], []
    if shells is not None:
        road = shells.meshes.roadbed
        for side, x_b in (("x0", xs0), ("x1", xs1)):
            seg = [s for s in beams.road_segments if abs(bx[s[-1 if side == "x0" else 0]] - x_b) < _TOL]
            if not seg:
                continue
            mnode = seg[0][-1 if side == "x0" else 0]
            en = road.edge_nodes(side) + shells.n_panel_nodes
            z = shells.z[en] - bz[mnode]  # 0: the roadbed shell and beam share the mid-surface
            sl, ma, co = rigid_section_mpc(shells.node_dofs[en], shells.xy[en, 1], z, bdofs[mnode])
            slaves.append(sl)
            masters.append(ma)
            coefs.append(co)
    end_nodes_beam = [] if bx.size == 0 else np.flatnonzero((bx < _TOL) | (bx > L - _TOL))
    if clamped:
        fixed.append(rail_dofs[:, [0, -1], :].ravel())
        if len(end_nodes_beam):
            fixed.append(bdofs[end_nodes_beam].ravel())
    elif len(end_nodes_beam):
        # free ends [assumption]: hold only the in-plane rigid-body motion (u, v, θz) of the roadbed
        rb_end = [n for n in end_nodes_beam if bz[n] > 0]
        fixed.append(bdofs[rb_end][:, [0, 1, 5]].ravel())
    if shells is not None and (xs0 < _TOL or xs1 > L - _TOL):
        # the shell zone reaches a track end: clamp the roadbed shell edge there
        road = shells.meshes.roadbed
        for side, x_b in (("x0", xs0), ("x1", xs1)):
            if (side == "x0" and x_b < _TOL) or (side == "x1" and x_b > L - _TOL):
                en = road.edge_nodes(side) + shells.n_panel_nodes
                d = shells.node_dofs[en]
                fixed.append((d if clamped else d[:, [0, 1]]).ravel())
    return _cat(slaves), _cat(masters), _cat(coefs), _cat(fixed)


def _add_rails(asm: SystemAssembler, xr: np.ndarray, rail_dofs: np.ndarray, rail) -> None:
    """Rails: EI, κGA, m, m r² (docs/fe_model.md "Rail")."""
    Kr, Mr = rayleigh_timoshenko_matrices(np.diff(xr), rail.EI, rail.kappa_GA, rail.mass_per_length,
                                          rail.rotary_inertia)
    for r in range(2):
        d = rail_dofs[r]
        asm.add(np.concatenate([d[:-1], d[1:]], axis=1), K=Kr, M=Mr)


def _add_beams(asm: SystemAssembler, p: TrackProperties, beams: _BeamMesh, trk,
               support: FoundationSupport | None = None) -> None:
    """Panel and roadbed beams, the foundation under the roadbed beams (a non-uniform ``support``
    integrated over the section, docs/fe_model.md "Non-uniform support") and the slab mat between
    each panel-beam element and the roadbed-beam element below it."""
    be, bx = beams.elements, beams.x
    if not be.shape[0]:
        return
    beta = trk.concrete_damping
    sec_p = frame.rect_section(p.w1, p.t_p, p.E_p, p.nu_p, p.rho_p)
    sec_r = frame.rect_section(p.w2, p.t_r, p.E_r, p.nu_r, p.rho_r)
    Le = bx[be[:, 1]] - bx[be[:, 0]]
    el_d = beams.node_dofs[be].reshape(-1, 12)
    for mask, sec in ((beams.is_panel, sec_p), (~beams.is_panel, sec_r)):
        if mask.any():
            Kb, Mb = frame.frame_matrices(Le[mask], sec)
            asm.add(el_d[mask], K=Kb, M=Mb, damping=beta)
    kf, cf = trk.foundation.stiffness, trk.foundation.damping
    road_el = np.flatnonzero(~beams.is_panel)
    if road_el.size and support is None:
        Kf = frame.beam_layer_matrices(Le[road_el], p.w2, (0.0, 0.0, kf), (sec_r, p.t_r))
        asm.add(el_d[road_el], K=Kf, damping=cf / kf)
    elif road_el.size:
        xg = bx[be[road_el, 0]][:, None] + Le[road_el][:, None] * GAUSS6_XI[None, :]
        mk, mc = section_moments(support, xg, p.w2)
        asm.K.add(frame.beam_foundation_matrices(Le[road_el], sec_r, mk), el_d[road_el])
        asm.C.add(frame.beam_foundation_matrices(Le[road_el], sec_r, mc), el_d[road_el])
    pan_el = np.flatnonzero(beams.is_panel)
    if pan_el.size:
        x_mid_p = 0.5 * (bx[be[pan_el, 0]] + bx[be[pan_el, 1]])
        x_mid_r = 0.5 * (bx[be[road_el, 0]] + bx[be[road_el, 1]])
        order = np.argsort(x_mid_r)
        below = road_el[order[np.searchsorted(x_mid_r[order], x_mid_p)]]
        km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
        Km = frame.beam_layer_matrices(Le[pan_el], p.w1, (sr * km, sr * km, km), (sec_p, p.t_p), (sec_r, p.t_r))
        asm.add(np.concatenate([el_d[pan_el], el_d[below]], axis=1), K=Km, damping=cm / km)


def _add_shells(asm: SystemAssembler, p: TrackProperties, sh: _ShellMesh, trk,
                support: FoundationSupport | None = None) -> None:
    """Panel and roadbed shells, the Winkler foundation under the roadbed shell and the slab mat
    between each panel element and its coincident roadbed element (offsets ±t/2)."""
    beta = trk.concrete_damping
    xy_el, el_dofs, n_pe = sh.xy_el, sh.element_dofs, sh.n_panel_elements
    sm = shell8.shell8_matrices(xy_el, sh.t, sh.E, sh.nu, sh.rho)
    asm.add(el_dofs[:, shell8.MEMBRANE_DOFS], K=sm.K_membrane, damping=beta)
    asm.add(el_dofs[:, shell8.PLATE_DOFS], K=sm.K_plate, damping=beta)
    for comp in range(5):
        fac = sm.rho_t if comp < 3 else sm.rho_t3
        asm.add(el_dofs[:, np.arange(8) * 5 + comp], M=sm.mass_gram * fac[:, None, None])
    gram = sm.mass_gram
    kf, cf = trk.foundation.stiffness, trk.foundation.damping
    r_sel = slice(n_pe, el_dofs.shape[0])
    if support is None:
        loc, Kw = interface.winkler_block(xy_el[r_sel], kf, gram=gram[r_sel])
        asm.add(el_dofs[r_sel][:, loc], K=Kw, damping=cf / kf)
    else:  # k_f, c_f at the 3 × 3 Gauss points of each roadbed element
        pts, N3, wdet = shell8.gauss3_points(xy_el[r_sel])
        k, c = support.at(pts[..., 0], pts[..., 1])
        for A, val in ((asm.K, k), (asm.C, c)):
            loc, Kw = interface.winkler_block_varying(N3, wdet, val)
            A.add(Kw, el_dofs[r_sel][:, loc])
    km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
    pair = np.concatenate([el_dofs[:n_pe], el_dofs[n_pe + sh.meshes.panel_to_roadbed]], axis=1)
    for loc, Kb in interface.slab_mat_blocks(xy_el[:n_pe], (sr * km, sr * km, km), p.t_p, p.t_r, gram=gram[:n_pe]):
        asm.add(pair[:, loc], K=Kb, damping=cm / km)


def _add_pads(
    asm: SystemAssembler, p: TrackProperties, trk, xr: np.ndarray, rail_y: np.ndarray, rail_dofs: np.ndarray,
    beams: _BeamMesh, shells: _ShellMesh | None,
) -> Pads:
    """Rail pads: n_x × n_y springs per seat, rail node (rigid offset) → panel (shell points through
    the shell shape functions, beam nodes through a rigid section)."""
    lay = p.layout
    pad = trk.pad
    offs = interface.footprint_offsets(pad.footprint_x, pad.footprint_y, pad.springs_x, pad.springs_y)
    ns = offs.shape[0]
    seat_x = lay.seat_x
    seat_panel = (seat_x // lay.panel_length).astype(np.int64)
    seat_in_shell = lay.is_shell_panel()[seat_panel]
    seat_node = np.searchsorted(xr, seat_x - _TOL)
    panel_first_rail = np.searchsorted(xr, lay.panel_x0 - _TOL)
    k_s, c_s = pad.stiffness / ns, pad.damping / ns
    s_idx, b_idx = np.flatnonzero(seat_in_shell), np.flatnonzero(~seat_in_shell)
    for r in range(2):
        if s_idx.size:
            px = (seat_x[s_idx, None] + offs[None, :, 0]).ravel()
            py = np.broadcast_to(rail_y[r] + offs[None, :, 1], (s_idx.size, ns)).ravel()
            dx = np.broadcast_to(offs[None, :, 0], (s_idx.size, ns)).ravel()
            pid = np.repeat(seat_panel[s_idx], ns)
            loc_panel = np.searchsorted(shells.shell_panel_ids, pid)
            m0 = shells.meshes.panels[0]
            hx, hy = np.diff(m0.x_lines)[0], np.diff(m0.y_lines)[0]
            ei = np.clip(((px - lay.panel_x0[pid]) // hx).astype(np.int64), 0, m0.nx - 1)
            ej = np.clip(((py - m0.y_lines[0]) // hy).astype(np.int64), 0, m0.ny - 1)
            el = loc_panel * m0.elements.shape[0] + ei * m0.ny + ej
            Nw = shell8.point_weights(shells.xy_el[el], np.stack([px, py], axis=1))
            a = interface.pad_coefficients_shell(dx, Nw)
            rn = np.repeat(seat_node[s_idx], ns)
            dofs = np.concatenate([rail_dofs[r, rn], shells.element_dofs[el][:, np.arange(8) * 5 + 2]], axis=1)
            asm.add(dofs, K=interface.point_springs(k_s, a), damping=c_s / k_s)
        if b_idx.size:
            # panel beams have contiguous node ids on the rail grid: offset of the seat from the panel start
            sp_ = seat_panel[b_idx]
            bnode = np.repeat(beams.panel_first_node[sp_] + seat_node[b_idx] - panel_first_rail[sp_], ns)
            dx = np.tile(offs[:, 0], b_idx.size)
            dy = np.tile(offs[:, 1], b_idx.size) + rail_y[r]
            Rw = frame.rigid_point_rows(dx, dy)[:, 2, :]
            a = np.concatenate([np.ones((dx.size, 1)), dx[:, None], -Rw], axis=1)
            rn = np.repeat(seat_node[b_idx], ns)
            dofs = np.concatenate([rail_dofs[r, rn], beams.node_dofs[bnode]], axis=1)
            asm.add(dofs, K=interface.point_springs(k_s, a), damping=c_s / k_s)
    return Pads(seat_x=seat_x, in_shell=seat_in_shell, offsets=offs)


def _parts(
    p: TrackProperties, xr: np.ndarray, rail_y: np.ndarray, rail_dofs: np.ndarray, beams: _BeamMesh,
    shells: _ShellMesh | None, pads: Pads, n_full: int, retained: np.ndarray, est: dict,
    support: FoundationSupport | None = None,
) -> Track3DParts:
    lay = p.layout
    full_x = np.empty(n_full)
    full_x[rail_dofs] = xr[None, :, None]
    if beams.x.size:
        full_x[beams.node_dofs] = beams.x[:, None]
    shell = None
    if shells is not None:
        full_x[shells.node_dofs] = shells.xy[:, :1]
        shell = ShellZone(
            nodes=np.column_stack([shells.xy, shells.z]), elements=shells.elements, node_dofs=shells.node_dofs,
            element_dofs=shells.element_dofs, thickness=shells.t, E=shells.E, nu=shells.nu, density=shells.rho,
            is_panel=shells.is_panel, panel_id=shells.panel_id, n_panel_elements=shells.n_panel_elements,
        )
    sizes = {
        "n_dofs": int(retained.size),
        "n_full_dofs": int(n_full),
        "n_shell_dofs": int(shells.node_dofs.size) if shells is not None else 0,
        "n_shell_elements": int(shells.elements.shape[0]) if shells is not None else 0,
        "n_beam_elements": int(beams.elements.shape[0]),
        "n_rail_nodes": int(xr.size),
        "n_pad_springs": int(2 * lay.n_seats * pads.offsets.shape[0]),
        "estimate": est,
    }
    return Track3DParts(
        rails=Rails(x=xr, y=rail_y, node_dofs=rail_dofs),
        beams=BeamZone(
            nodes=np.stack([beams.x, np.zeros_like(beams.x), beams.z], axis=1), elements=beams.elements,
            node_dofs=beams.node_dofs, is_panel=beams.is_panel, panel_id=beams.panel_id,
        ),
        shell=shell,
        pads=pads,
        layout=ModelLayout(
            length=lay.length, panel_length=lay.panel_length, seat_spacing=lay.seat_spacing,
            n_panels=lay.n_panels, shell_x=(float(lay.shell_x[0]), float(lay.shell_x[1])),
            shell_panel_ids=tuple(int(i) for i in np.flatnonzero(lay.is_shell_panel())),
            panel_x0=tuple(float(x) for x in lay.panel_x0),
        ),
        dofs=DofMap(n_full_dofs=int(n_full), retained=retained, dof_x=full_x[retained]),
        sizes=sizes,
        foundation=support,
    )


def build_track3d(
    config: SlabtrackConfig, *, panel_E: float | None = None, panel_t: float | None = None
) -> TrackModel:
    """Assemble the reduced K, C, M of the 3D slab track (docs/fe_model.md).

    ``panel_E``, ``panel_t`` override the panel modulus and thickness (cracked states, docs/stress.md
    "Panel states": (ii) E_c with the equivalent thickness, (iii) E_c,eff with the long-term
    equivalent thickness); whether the mass follows the equivalent thickness is
    ``track.cracked_panel_mass``."""
    p = track_properties(config, panel_E, panel_t)
    trk = config.track
    support = foundation_support(trk.foundation, p.layout.length, p.w2)
    est = check_memory(config)

    # numbering: rails, beams, shells
    xr = rail_grid(p.layout, trk.mesh.rail_elements_per_bay)
    rail_y = np.array([-trk.rail.lateral_position, trk.rail.lateral_position])
    rail_dofs = np.arange(2 * xr.size * 2).reshape(2, xr.size, 2)
    beams = _number_beams(p, xr, rail_dofs.size)
    shells = _number_shells(p, rail_dofs.size + beams.node_dofs.size)
    n_full = rail_dofs.size + beams.node_dofs.size + (shells.node_dofs.size if shells is not None else 0)

    # constraints, then one assembly in the reduced numbering
    slaves, masters, coefs, fixed = _constraints(p, trk.layout.end_condition == "clamped", rail_dofs, beams, shells)
    T, retained = transformation_matrix(n_full, slaves, masters, coefs, fixed)
    asm = SystemAssembler(n_full, retained, slaves)
    _add_rails(asm, xr, rail_dofs, trk.rail)
    _add_beams(asm, p, beams, trk, support)
    if shells is not None:
        _add_shells(asm, p, shells, trk, support)
    pads = _add_pads(asm, p, trk, xr, rail_y, rail_dofs, beams, shells)
    K, C, M = asm.matrices(T)

    red = asm.K.red
    rails = tuple(
        RailLine(y=float(rail_y[r]), x=xr.copy(), w_dofs=red[rail_dofs[r, :, 0]].astype(np.int64),
                 theta_dofs=red[rail_dofs[r, :, 1]].astype(np.int64))
        for r in range(2)
    )
    parts = _parts(p, xr, rail_y, rail_dofs, beams, shells, pads, n_full, retained, est, support)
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
    if support is not None:  # absent for the uniform bed: its keys do not move
        inputs["foundation"] = foundation_inputs(support)
    return TrackModel(K=K, C=C, M=M, rails=rails, T=T, parts=parts, inputs=inputs,
                      rail_section=RailSection(EI=float(trk.rail.EI), kappa_GA=float(trk.rail.kappa_GA)))
