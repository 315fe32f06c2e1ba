"""The element blocks of the 3D track sorted by their dependence on the design parameters
(``fe.affine``; docs/modal.md "Parameter dependence of the operators").

The wiring (which element joins which DOFs) is that of ``fe.track3d``, read from the typed parts of
a built model; the element matrices come from the element modules, split exactly by their
parameter dependence:

* shells (``shell8.shell8_terms``): membrane and transverse shear ∝ E t, bending ∝ E t³; mass ρt
  (u, v, w) and ρt³/12 (θx, θy);
* slab mat between the shells (``fe.elements.interface`` kinematics): the relative displacement of
  the panel's bottom face and the roadbed's top face has coefficients c = c₀ + t₁ c₁ + t₂ c₂, so
  k G ⊗ c cᵀ is a quadratic in (t₁, t₂) with the cross term t₁ t₂;
* Winkler foundation under the roadbed shell: k_f G;
* rails and rail pads: independent of the parameters.

The outer-zone beams (``fe.elements.frame``) are not polynomial in t: the vertical Timoshenko shear
parameter Φ = 12 EI/(κGA L²) ∝ t²/L² enters as 1/(1 + Φ), and so does the beam interpolation of
their slab mat and foundation.  They are re-assembled exactly at each μ (:class:`BeamRemainder`).
``tests/test_affine_operators.py`` holds the sum equal to a direct ``build_track3d``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from slabtrack.config import SlabtrackConfig
from slabtrack.fe.assembly import Assembler
from slabtrack.fe.elements import frame, interface, shell8
from slabtrack.fe.elements.beam import rayleigh_timoshenko_matrices
from slabtrack.fe.mesh import slab_shell_meshes
from slabtrack.fe.model import TrackModel
from slabtrack.fe.track3d_inputs import TrackProperties

_TOL = 1e-9  # m: coordinate tolerance of the node searches (as fe.track3d)
#: Exponents of (t1, t2, E_panel, k_f, E_roadbed) of one monomial θ_q(μ).
Powers = tuple[int, int, int, int, int]
CONSTANT: Powers = (0, 0, 0, 0, 0)


@dataclass
class TermSink:
    """Accumulates element blocks per monomial: ``sinks[powers]`` = (K, C, M) assemblers."""

    n_full: int
    retained: np.ndarray
    slaves: np.ndarray
    T: sp.csr_matrix

    def __post_init__(self) -> None:
        self.sinks: dict[Powers, tuple[Assembler, Assembler, Assembler]] = {}

    def _get(self, powers: Powers) -> tuple[Assembler, Assembler, Assembler]:
        if powers not in self.sinks:
            base = Assembler.for_transformation(self.n_full, self.retained, self.slaves)
            self.sinks[powers] = (base, Assembler(base.n, base.red, base.slave), Assembler(base.n, base.red, base.slave))
        return self.sinks[powers]

    def add(self, powers: Powers, dofs: np.ndarray, *, K: np.ndarray | None = None, damping: float = 0.0,
            C: np.ndarray | None = None, M: np.ndarray | None = None) -> None:
        """Blocks on full DOFs (n_el, m): K (and β·K into C with ``damping`` = β), C, M."""
        aK, aC, aM = self._get(powers)
        if K is not None:
            aK.add(K, dofs)
            if damping:
                aC.add(K, dofs, damping)
        if C is not None:
            aC.add(C, dofs)
        if M is not None:
            aM.add(M, dofs)

    def matrices(self) -> dict[Powers, tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]]:
        return {pw: tuple(a.csr(self.T) for a in trio) for pw, trio in self.sinks.items()}


def model_sink(model: TrackModel) -> TermSink:
    """A :class:`TermSink` in the reduced numbering of ``model`` (slaves: the eliminated DOFs of ``T``
    that still follow masters)."""
    T = sp.csr_matrix(model.T)
    n_full = T.shape[0]
    retained = np.asarray(model.parts.dofs.retained)
    follows = np.diff(T.indptr) > 0
    follows[retained] = False
    return TermSink(n_full, retained, np.flatnonzero(follows), T)


def _local(comp: int, element: int) -> np.ndarray:
    """Local indices (8,) of one DOF component of element a (0) or b (1) in [a (40) | b (40)]."""
    return element * 40 + np.arange(8) * shell8.N_NODE_DOFS + comp


def _kron(gram: np.ndarray, cc: np.ndarray) -> np.ndarray:
    """G ⊗ cc per element: (n_el, 8, 8) ⊗ (m, m) → (n_el, 8m, 8m), order [component, node]."""
    n, m = gram.shape[0], cc.shape[0]
    return np.einsum("ab,eij->eaibj", cc, gram).reshape(n, 8 * m, 8 * m)


def _sym(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.outer(a, b) + np.outer(b, a)


#: Slab-mat offset coefficients per direction: (components, c₀, c₁ (per t1), c₂ (per t2)) for
#: (Δu: u_a, θy_a, u_b, θy_b) and (Δv: v_a, θx_a, v_b, θx_b) — fe.elements.interface kinematics.
_MAT_SHEAR = (
    ([(0, 0), (4, 0), (0, 1), (4, 1)], [1.0, 0.0, -1.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 0.5]),
    ([(1, 0), (3, 0), (1, 1), (3, 1)], [1.0, 0.0, -1.0, 0.0], [0.0, -0.5, 0.0, 0.0], [0.0, 0.0, 0.0, -0.5]),
)


def add_shell_terms(sink: TermSink, model: TrackModel, p: TrackProperties, config: SlabtrackConfig) -> None:
    """Shells, their slab mat and the Winkler foundation under the roadbed shell, per monomial."""
    sh = model.parts.shell
    if sh is None:
        return
    trk = config.track
    beta = trk.concrete_damping
    xy_el = sh.nodes[sh.elements][..., :2]
    el_dofs, n_pe = sh.element_dofs, sh.n_panel_elements
    terms = shell8.shell8_terms(xy_el, sh.nu)
    gram = terms.gram
    for part, sel, (e_t, e_t3) in (("panel", slice(0, n_pe), ((1, 0, 1, 0, 0), (3, 0, 1, 0, 0))),
                                    ("roadbed", slice(n_pe, None), ((0, 1, 0, 0, 1), (0, 3, 0, 0, 1)))):
        d = el_dofs[sel]
        sink.add(e_t, d[:, shell8.MEMBRANE_DOFS], K=terms.membrane[sel], damping=beta)
        sink.add(e_t, d[:, shell8.PLATE_DOFS], K=terms.shear[sel], damping=beta)
        sink.add(e_t3, d[:, shell8.PLATE_DOFS], K=terms.bending[sel], damping=beta)
        rho = p.rho_p if part == "panel" else p.rho_r
        m_t, m_t3 = e_t[:2] + (0, 0, 0), e_t3[:2] + (0, 0, 0)
        for comp in range(5):
            pw, fac = (m_t, rho) if comp < 3 else (m_t3, rho / 12.0)
            sink.add(pw, d[:, np.arange(8) * 5 + comp], M=gram[sel] * fac)
    cf = trk.foundation.damping
    r_dofs = el_dofs[n_pe:][:, _local(2, 0)]
    sink.add((0, 0, 0, 1, 0), r_dofs, K=gram[n_pe:])
    sink.add(CONSTANT, r_dofs, C=cf * gram[n_pe:])
    km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
    meshes = slab_shell_meshes(p.layout, p.w1, p.w2, p.element_size)
    pair = np.concatenate([el_dofs[:n_pe], el_dofs[n_pe + meshes.panel_to_roadbed]], axis=1)
    g_p = gram[:n_pe]
    for comps, c0, c1, c2 in _MAT_SHEAR:
        loc = np.concatenate([_local(c, e) for c, e in comps])
        c0, c1, c2 = (np.asarray(c) for c in (c0, c1, c2))
        for pw, cc in ((CONSTANT, np.outer(c0, c0)), ((1, 0, 0, 0, 0), _sym(c0, c1)), ((0, 1, 0, 0, 0), _sym(c0, c2)),
                       ((2, 0, 0, 0, 0), np.outer(c1, c1)), ((0, 2, 0, 0, 0), np.outer(c2, c2)),
                       ((1, 1, 0, 0, 0), _sym(c1, c2))):
            sink.add(pw, pair[:, loc], K=_kron(g_p, sr * km * cc), damping=cm / km)
    loc = np.concatenate([_local(2, 0), _local(2, 1)])
    sink.add(CONSTANT, pair[:, loc], K=_kron(g_p, km * np.array([[1.0, -1.0], [-1.0, 1.0]])), damping=cm / km)


def add_constant_terms(sink: TermSink, model: TrackModel, p: TrackProperties, config: SlabtrackConfig) -> None:
    """Rails and rail pads (independent of the parameters; wiring of ``fe.track3d``)."""
    trk = config.track
    rails, lay = model.parts.rails, p.layout
    xr, rail_dofs = rails.x, rails.node_dofs
    rail = trk.rail
    Kr, Mr = rayleigh_timoshenko_matrices(np.diff(xr), rail.EI, rail.kappa_GA, rail.mass_per_length,
                                          rail.rotary_inertia)
    for r in range(2):
        d = rail_dofs[r]
        sink.add(CONSTANT, np.concatenate([d[:-1], d[1:]], axis=1), K=Kr, M=Mr)
    pad = trk.pad
    offs = model.parts.pads.offsets
    ns = offs.shape[0]
    seat_x = lay.seat_x
    seat_panel = (seat_x // lay.panel_length).astype(np.int64)
    in_shell = lay.is_shell_panel()[seat_panel]
    seat_node = np.searchsorted(xr, seat_x - _TOL)
    k_s, c_s = pad.stiffness / ns, pad.damping / ns
    for r in range(2):
        for dofs, a in _pad_rows(model, p, seat_x, seat_panel, seat_node, in_shell, rails.y[r], rail_dofs[r]):
            sink.add(CONSTANT, dofs, K=interface.point_springs(k_s, a), damping=c_s / k_s)


def _pad_rows(model: TrackModel, p: TrackProperties, seat_x: np.ndarray, seat_panel: np.ndarray,
              seat_node: np.ndarray, in_shell: np.ndarray, rail_y: float, rail_dofs: np.ndarray):
    """(DOFs, elongation coefficients) of the pad springs of one rail on shell and on beam panels."""
    lay, parts = p.layout, model.parts
    offs = parts.pads.offsets
    ns = offs.shape[0]
    s_idx, b_idx = np.flatnonzero(in_shell), np.flatnonzero(~in_shell)
    if s_idx.size:
        sh = parts.shell
        m0 = slab_shell_meshes(lay, p.w1, p.w2, p.element_size).panels[0]
        px = (seat_x[s_idx, None] + offs[None, :, 0]).ravel()
        py = np.broadcast_to(rail_y + offs[None, :, 1], (s_idx.size, ns)).ravel()
        dx = np.broadcast_to(offs[None, :, 0], (s_idx.size, ns)).ravel()
        pid = np.repeat(seat_panel[s_idx], ns)
        loc_panel = np.searchsorted(np.flatnonzero(lay.is_shell_panel()), pid)
        hx, hy = np.diff(m0.x_lines)[0], np.diff(m0.y_lines)[0]
        ei = np.clip(((px - lay.panel_x0[pid]) // hx).astype(np.int64), 0, m0.nx - 1)
        ej = np.clip(((py - m0.y_lines[0]) // hy).astype(np.int64), 0, m0.ny - 1)
        el = loc_panel * m0.elements.shape[0] + ei * m0.ny + ej
        Nw = shell8.point_weights(sh.nodes[sh.elements[el]][..., :2], np.stack([px, py], axis=1))
        rn = np.repeat(seat_node[s_idx], ns)
        yield (np.concatenate([rail_dofs[rn], sh.element_dofs[el][:, np.arange(8) * 5 + 2]], axis=1),
               interface.pad_coefficients_shell(dx, Nw))
    if b_idx.size:
        beams = parts.beams
        first = -np.ones(lay.n_panels, dtype=np.int64)
        pan = np.flatnonzero(beams.is_panel)
        ids, at = np.unique(beams.panel_id[pan], return_index=True)
        first[ids] = beams.elements[pan[at], 0]  # beam nodes are numbered along each panel
        panel_first_rail = np.searchsorted(parts.rails.x, lay.panel_x0 - _TOL)
        sp_ = seat_panel[b_idx]
        bnode = np.repeat(first[sp_] + seat_node[b_idx] - panel_first_rail[sp_], ns)
        dx = np.tile(offs[:, 0], b_idx.size)
        dy = np.tile(offs[:, 1], b_idx.size) + rail_y
        Rw = frame.rigid_point_rows(dx, dy)[:, 2, :]
        a = np.concatenate([np.ones((dx.size, 1)), dx[:, None], -Rw], axis=1)
        rn = np.repeat(seat_node[b_idx], ns)
        yield np.concatenate([rail_dofs[rn], beams.node_dofs[bnode]], axis=1), a


@dataclass(frozen=True)
class BeamRemainder:
    """The outer-zone beams, their slab mat and foundation, re-assembled exactly at μ.

    ``dofs`` (n_b,) the reduced DOFs they touch; :meth:`assemble` gives their K, C, M on those DOFs
    ((n_b, n_b) sparse; n_b = 0 for a model without beams)."""

    template: TrackProperties
    config: SlabtrackConfig
    L: np.ndarray  # (n_be,) element lengths, m
    el_dofs: np.ndarray  # (n_be, 12) full DOFs
    is_panel: np.ndarray
    below: np.ndarray  # (n_panel_be,) roadbed element under each panel element
    red: np.ndarray  # full → local index into ``dofs`` (−1: not a beam DOF or fixed)
    dofs: np.ndarray

    def assemble(self, t1: float, t2: float, E_panel: float, k_f: float, E_roadbed: float
                 ) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """(K, C, M) of the beam zones at μ (SI) on :attr:`dofs`."""
        n = self.dofs.size
        asm = [Assembler(n, self.red) for _ in range(3)]
        if not self.L.size:
            return tuple(a.csr() for a in asm)
        p = replace(self.template, t_p=t1, t_r=t2, E_p=E_panel, E_r=E_roadbed)
        trk = self.config.track
        beta = trk.concrete_damping
        sec_p = frame.rect_section(p.w1, p.t_p, p.E_p, p.nu_p, p.rho_p)
        sec_r = frame.rect_section(p.w2, p.t_r, p.E_r, p.nu_r, p.rho_r)
        aK, aC, aM = asm
        for mask, sec in ((self.is_panel, sec_p), (~self.is_panel, sec_r)):
            if mask.any():
                Kb, Mb = frame.frame_matrices(self.L[mask], sec)
                aK.add(Kb, self.el_dofs[mask])
                aC.add(Kb, self.el_dofs[mask], beta)
                aM.add(Mb, self.el_dofs[mask])
        road = np.flatnonzero(~self.is_panel)
        if road.size:
            Kf = frame.beam_layer_matrices(self.L[road], p.w2, (0.0, 0.0, k_f), (sec_r, p.t_r))
            aK.add(Kf, self.el_dofs[road])
            aC.add(Kf, self.el_dofs[road], trk.foundation.damping / k_f)
        pan = np.flatnonzero(self.is_panel)
        if pan.size:
            km, cm, sr = trk.slab_mat.stiffness, trk.slab_mat.damping, trk.slab_mat.shear_stiffness_ratio
            Km = frame.beam_layer_matrices(self.L[pan], p.w1, (sr * km, sr * km, km), (sec_p, p.t_p), (sec_r, p.t_r))
            d = np.concatenate([self.el_dofs[pan], self.el_dofs[self.below]], axis=1)
            aK.add(Km, d)
            aC.add(Km, d, cm / km)
        return tuple(a.csr() for a in asm)


def beam_remainder(model: TrackModel, p: TrackProperties, config: SlabtrackConfig) -> BeamRemainder:
    """The :class:`BeamRemainder` of ``model`` (wiring of ``fe.track3d``: each panel-beam element on
    the roadbed-beam element below its midpoint)."""
    beams = model.parts.beams
    be, bx = beams.elements, beams.nodes[:, 0]
    el_d = beams.node_dofs[be].reshape(-1, 12)
    n_full = model.parts.dofs.n_full_dofs
    red_full = -np.ones(n_full, dtype=np.int64)
    red_full[model.parts.dofs.retained] = np.arange(model.parts.dofs.retained.size)
    touched = np.unique(red_full[el_d.ravel()])
    dofs = touched[touched >= 0]
    local = -np.ones(n_full, dtype=np.int64)
    local[model.parts.dofs.retained[dofs]] = np.arange(dofs.size)
    L = bx[be[:, 1]] - bx[be[:, 0]] if be.shape[0] else np.zeros(0)
    is_panel = np.asarray(beams.is_panel, dtype=bool)
    pan, road = np.flatnonzero(is_panel), np.flatnonzero(~is_panel)
    below = np.zeros(0, dtype=np.int64)
    if pan.size:
        x_mid_p = 0.5 * (bx[be[pan, 0]] + bx[be[pan, 1]])
        x_mid_r = 0.5 * (bx[be[road, 0]] + bx[be[road, 1]])
        order = np.argsort(x_mid_r)
        below = road[order[np.searchsorted(x_mid_r[order], x_mid_p)]]
    return BeamRemainder(p, config, L, el_d, is_panel, below, local, dofs)
