"""2D (vertical-plane) track model: rail, panel and roadbed as Rayleigh–Timoshenko beams on springs.

This is the paper's predecessor model (Section 3), built from the same design description as the 3D
model, for fast screening and as a cross-check of the 3D model.  It represents **one rail** and the
half of the slab under it (the track is symmetric about its centre line; in-phase loading of both
rails), so the concrete beams have half the layer widths [assumption, documented in docs/modal.md]:

* rail: RT beam (EI, κGA, m, m r² of one rail), ``rail_elements_per_bay`` elements per seat bay;
* rail pads: one discrete spring–damper per seat at x = (j + ½) l between the rail node and the panel
  beam node at the same x;
* panel: RT beam of width w1/2 and thickness t1 (E, ρ, ν of the panel class), discontinuous at the
  panel joints every ``seats_per_panel`` seats (duplicated nodes, no coupling across the joint);
* slab mat: consistent distributed spring–damper (k_s · w1/2 per metre) between panel and roadbed,
  interpolated with each beam's N_w;
* roadbed: continuous RT beam of width w2/2 and thickness t2 on a consistent Winkler foundation
  (k_f · w2/2 per metre).  A single-layer design (t2 = 0) puts the panel on the foundation directly;
* ends: every beam clamped (w = θ = 0) at both ends, or free (``layout.end_condition``).

:func:`build_regression_track2d` builds the fully specified regression track of docs/verification.md
(The 2D regression case; 40 bays, one continuous concrete beam on Winkler, 636 free DOFs).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.assembly import SystemAssembler, transformation_matrix
from slabtrack.fe.elements.beam import (
    BEAM_ELEMENT_VERSION,
    GAUSS6_XI,
    coupling_gram,
    gauss_weighted_gram,
    rayleigh_timoshenko_matrices,
    shear_parameter,
    weighted_shape_gram,
)
from slabtrack.fe.foundation import foundation_inputs, foundation_support, section_moments
from slabtrack.fe.model import BeamLine2D, RailLine, RailSection, Track2DParts, TrackModel

#: Version of this builder; part of the modal-cache key through ``TrackModel.inputs``.
TRACK2D_VERSION = 1


@dataclass(frozen=True)
class BeamLayer:
    """One concrete layer as an RT beam.  ``joint_every`` > 0: discontinuous every that many seats."""

    name: str
    EI: float
    kappa_GA: float
    m: float
    m_r2: float
    joint_every: int = 0
    stiffness_damping: float = 0.0  # β of C = β K (concrete material damping), s
    #: bending stiffness per element (n_el,), N·m², replacing ``EI`` in the element matrices (a partly
    #: cracked zone); ``EI`` stays the nominal value the model records
    EI_elements: np.ndarray | None = None

    @classmethod
    def rectangle(
        cls, name: str, E: float, nu: float, rho: float, b: float, h: float, kappa: float = 5.0 / 6.0,
        joint_every: int = 0, stiffness_damping: float = 0.0,
    ) -> BeamLayer:
        """A rectangular b × h section: EI = E b h³/12, κGA = κ E/(2(1+ν)) b h, m = ρ b h, m r² = ρ b h³/12."""
        inertia = b * h**3 / 12.0
        G = E / (2.0 * (1.0 + nu))
        return cls(name, E * inertia, kappa * G * b * h, rho * b * h, rho * inertia, joint_every, stiffness_damping)


@dataclass(frozen=True)
class Support:
    """A distributed spring–damper per metre of track (interface between layers, or foundation)."""

    k: float
    c: float


def build_beam_track(
    *,
    n_bays: int,
    seat_spacing: float,
    elements_per_bay: int,
    rail: BeamLayer,
    pad_k: float,
    pad_c: float,
    layers: list[BeamLayer],
    interfaces: list[Support],
    foundation: Support,
    clamped: bool = True,
    rail_y: float = 0.75,
    inputs: dict | None = None,
    foundation_profile: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
) -> TrackModel:
    """Assemble a rail on discrete pads on a stack of beams; ``interfaces[i]`` joins layers i and i+1.

    ``foundation_profile``: a foundation varying along x instead of the uniform ``foundation``, the
    function (k, c) per metre (N/m², N·s/m²) of x (n_el, 6) at the Gauss points of each element.

    Vectorised: each beam's element matrices in one call, one COO assembly per matrix."""
    if n_bays < 1:
        raise SlabtrackInputError("track.layout.n_seats", "must be ≥ 1")
    if elements_per_bay < 2 or elements_per_bay % 2:
        raise SlabtrackInputError(
            "track.mesh.rail_elements_per_bay", f"the 2D model needs an even number ≥ 2 (a node at each seat), got {elements_per_bay}"
        )
    if len(interfaces) != len(layers) - 1:
        raise ValueError("need one interface between consecutive layers")
    n_el = n_bays * elements_per_bay
    n_nodes = n_el + 1
    Le = seat_spacing / elements_per_bay
    x = np.arange(n_nodes) * Le
    L = np.full(n_el, Le)
    seat_nodes = np.arange(n_bays) * elements_per_bay + elements_per_bay // 2

    # Node numbering: rail nodes, then per layer its nodes (+ one duplicate per panel joint).
    node_base = [0]
    beam_elem_nodes = []  # (n_el, 2) node ids per beam
    beam_node_at = []  # (n_nodes,) node id per x position (the left-side node at a joint)
    for beam in [rail, *layers]:
        base = node_base[-1]
        ids = base + np.arange(n_nodes)
        left = ids[:-1].copy()
        right = ids[1:].copy()
        n_beam_nodes = n_nodes
        if beam.joint_every > 0:
            joint_pos = np.arange(beam.joint_every, n_bays, beam.joint_every) * elements_per_bay
            dup = base + n_nodes + np.arange(joint_pos.size)
            left[joint_pos] = dup  # elements starting at a joint use the duplicated node
            n_beam_nodes += joint_pos.size
        beam_elem_nodes.append(np.stack([left, right], axis=1))
        beam_node_at.append(ids)
        node_base.append(base + n_beam_nodes)
    n_full = 2 * node_base[-1]

    def elem_dofs(en: np.ndarray) -> np.ndarray:
        return np.stack([2 * en[:, 0], 2 * en[:, 0] + 1, 2 * en[:, 1], 2 * en[:, 1] + 1], axis=1)

    # Supports first (no MPC here), then one assembly directly in the reduced numbering.
    fixed = []
    if clamped:
        for en in beam_elem_nodes:
            for node in (en[0, 0], en[-1, 1]):
                fixed += [2 * node, 2 * node + 1]
    T, retained = transformation_matrix(n_full, [], [], [], fixed_dofs=np.array(fixed, dtype=np.int64))
    asm = SystemAssembler(n_full, retained)
    Phis = []
    for beam, en in zip([rail, *layers], beam_elem_nodes, strict=True):
        EI = beam.EI if beam.EI_elements is None else np.asarray(beam.EI_elements, dtype=float)
        Ke, Me = rayleigh_timoshenko_matrices(L, EI, beam.kappa_GA, beam.m, beam.m_r2)
        asm.add(elem_dofs(en), K=Ke, M=Me, damping=beam.stiffness_damping)
        Phis.append(shear_parameter(L, EI, beam.kappa_GA))
    # Distributed interfaces between consecutive layers (consistent, each beam with its own N_w).
    for i, sup in enumerate(interfaces):
        a, b = i + 1, i + 2
        d = np.concatenate([elem_dofs(beam_elem_nodes[a]), elem_dofs(beam_elem_nodes[b])], axis=1)
        G = coupling_gram(L, Phis[a], Phis[b], 1.0)
        asm.K.add(G, d, sup.k)
        asm.C.add(G, d, sup.c)
    # Winkler foundation under the last layer.
    d = elem_dofs(beam_elem_nodes[-1])
    if foundation_profile is None:
        G = weighted_shape_gram(L, Phis[-1], 1.0)
        asm.K.add(G, d, foundation.k)
        asm.C.add(G, d, foundation.c)
    else:
        kx, cx = foundation_profile(x[:-1, None] + L[:, None] * GAUSS6_XI[None, :])
        asm.K.add(gauss_weighted_gram(L, Phis[-1], kx), d)
        asm.C.add(gauss_weighted_gram(L, Phis[-1], cx), d)
    # Discrete pads between the rail and the first layer at each seat.
    pad = np.broadcast_to(np.array([[1.0, -1.0], [-1.0, 1.0]]), (n_bays, 2, 2))
    d = np.stack([2 * beam_node_at[0][seat_nodes], 2 * beam_node_at[1][seat_nodes]], axis=1)
    asm.K.add(pad, d, pad_k)
    asm.C.add(pad, d, pad_c)
    K, C, M = asm.matrices(T)
    for A in (K, C, M):
        A.eliminate_zeros()  # cancelling joint entries: keep the sparsity of a plain sum
    reduced = asm.K.red.astype(np.int64)

    rail_nodes = beam_node_at[0]
    rail_line = RailLine(
        y=rail_y, x=x, w_dofs=reduced[2 * rail_nodes], theta_dofs=reduced[2 * rail_nodes + 1]
    )
    beams = {
        beam.name: BeamLine2D(
            node_at_x=ids, element_nodes=en, w_dofs=reduced[2 * ids], theta_dofs=reduced[2 * ids + 1],
            all_w_dofs=reduced[2 * np.unique(en)],  # including the duplicated joint nodes
            EI=beam.EI, kappa_GA=beam.kappa_GA,
        )
        for beam, ids, en in zip([rail, *layers], beam_node_at, beam_elem_nodes, strict=True)
    }
    parts = Track2DParts(x=x, seat_x=x[seat_nodes], beams=beams, full_dof_map=reduced)
    return TrackModel(K=K, C=C, M=M, rails=(rail_line,), T=T, parts=parts, inputs=dict(inputs or {}),
                      rail_section=RailSection(EI=float(rail.EI), kappa_GA=float(rail.kappa_GA)))


# ----------------------------------------------------------------------------------------------------
def build_regression_track2d() -> TrackModel:
    """The fully specified 2D regression track of docs/verification.md (The 2D regression case).

    40 bays × 0.65 m, 4 RT rail elements per bay; discrete pads (34 MN/m, 5.8 kN·s/m) at
    x = (j + ½)·0.65 m to a continuous concrete RT beam (E 31 GPa, ν 0.15, b 1.3 m, h 0.26 m,
    κ = 5/6, ρ 2400 kg/m³, same mesh) on a consistent Winkler foundation (130 MN/m², 106.6 kN·s/m²);
    both beams clamped at both ends → 636 free DOFs."""
    rail = BeamLayer("rail", EI=6.4e6, kappa_GA=250e6, m=60.0, m_r2=0.24)
    slab = BeamLayer.rectangle("slab", E=31e9, nu=0.15, rho=2400.0, b=1.3, h=0.26)
    inputs = {
        "builder": "track2d.regression",
        "version": TRACK2D_VERSION,
        "element_version": BEAM_ELEMENT_VERSION,
        "reference": "docs/verification.md, The 2D regression case",
    }
    return build_beam_track(
        n_bays=40, seat_spacing=0.65, elements_per_bay=4, rail=rail, pad_k=34e6, pad_c=5.8e3,
        layers=[slab], interfaces=[], foundation=Support(130e6, 106.6e3), clamped=True, inputs=inputs,
    )


def build_track2d(config) -> TrackModel:
    """The 2D beam variant of the design in ``config`` (a :class:`slabtrack.config.SlabtrackConfig`).

    Uses ``config.design`` (t1, w1, t2, w2, panel class), ``config.materials`` (panel class E and
    density, roadbed modulus) and ``config.track`` (rail, pad, slab mat, foundation, layout, mesh).
    The model is half the track (one rail, half widths); see the module docstring."""
    design = config.design
    track = config.track
    concrete = config.materials.concrete_class(design.panel_class, field="design.panel_class")
    roadbed = config.materials.roadbed
    E2 = track.roadbed_E if track.roadbed_E is not None else roadbed.E
    r = track.rail
    rail = BeamLayer("rail", EI=r.EI, kappa_GA=r.kappa_GA, m=r.mass_per_length, m_r2=r.rotary_inertia)
    beta = track.concrete_damping
    panel = BeamLayer.rectangle(
        "panel", E=concrete.E_cm, nu=concrete.poisson, rho=concrete.density, b=design.w1 / 2, h=design.t1,
        joint_every=track.layout.seats_per_panel, stiffness_damping=beta,
    )
    layers = [panel]
    interfaces: list[Support] = []
    if design.single_layer:
        foundation_width = design.w1 / 2
    else:
        bed = BeamLayer.rectangle(
            "roadbed", E=E2, nu=roadbed.poisson, rho=roadbed.density, b=design.w2 / 2, h=design.t2,
            stiffness_damping=beta,
        )
        layers.append(bed)
        # The mat acts over the panel footprint (the narrower layer).
        mat_width = min(design.w1, design.w2) / 2
        interfaces.append(Support(track.slab_mat.stiffness * mat_width, track.slab_mat.damping * mat_width))
        foundation_width = design.w2 / 2
    foundation = Support(track.foundation.stiffness * foundation_width, track.foundation.damping * foundation_width)
    width = 2 * foundation_width
    support = foundation_support(track.foundation, track.layout.n_seats * track.layout.seat_spacing, width)
    profile = None
    if support is not None:
        # the half-track model takes the section average of the bed (docs/fe_model.md, Non-uniform support)
        def profile(xg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            mk, mc = section_moments(support, xg, width)
            return 0.5 * mk[0], 0.5 * mc[0]
    inputs = {
        "builder": "track2d",
        "version": TRACK2D_VERSION,
        "element_version": BEAM_ELEMENT_VERSION,
        "design": design.model_dump(),
        "panel_concrete": concrete.model_dump(),
        "roadbed_E": E2,
        "roadbed": roadbed.model_dump(),
        "track": track.model_dump(),
    }
    if support is not None:  # absent for the uniform bed: its keys do not move
        inputs["foundation"] = foundation_inputs(support)
    return build_beam_track(
        n_bays=track.layout.n_seats,
        seat_spacing=track.layout.seat_spacing,
        elements_per_bay=track.mesh.rail_elements_per_bay,
        rail=rail,
        pad_k=track.pad.stiffness,
        pad_c=track.pad.damping,
        layers=layers,
        interfaces=interfaces,
        foundation=foundation,
        clamped=track.layout.end_condition == "clamped",
        rail_y=r.lateral_position,
        inputs=inputs,
        foundation_profile=profile,
    )
