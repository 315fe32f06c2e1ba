"""Rail on discrete pads on a rigid base (``[track] base = "rigid"``): no panel, roadbed or soil.

For rail-on-pads checks against closed forms and other codes (e.g. the Timoshenko beam on a continuous
foundation with the pad stiffness smeared over the seat spacing, docs/dynamics.md).  Each rail is a line
of Rayleigh–Timoshenko elements (``fe.elements.beam``, the rail of the slab-track models) with one
spring–damper (pad stiffness and damping per seat, ``track.pad``) to ground at each seat, seats at
x = (j + ½)·seat spacing; ``rail_elements_per_bay`` (even) elements per bay; both rail ends clamped or
free (``track.layout.end_condition``).  One rail for the 2D model, two identical independent rails at
y = ±``rail.lateral_position`` for the 3D one.
"""

from __future__ import annotations

import numpy as np

from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.assembly import assemble, reduce_with_transformation, transformation_matrix
from slabtrack.fe.elements.beam import rayleigh_timoshenko_matrices
from slabtrack.fe.model import RailLine, RailSection, RigidBaseParts, TrackModel

RIGID_BASE_VERSION = 1


def build_rigid_base_track(config, n_rails: int = 1) -> TrackModel:
    """The rail(s) of ``config.track`` on their pads on a rigid base (module docstring)."""
    if n_rails not in (1, 2):
        raise SlabtrackInputError("simulation.model", f"the rigid-base track has 1 (2d) or 2 (3d) rails, got {n_rails}")
    tr = config.track
    lay, r, pad = tr.layout, tr.rail, tr.pad
    epb = tr.mesh.rail_elements_per_bay
    if epb < 2 or epb % 2:
        raise SlabtrackInputError("track.mesh.rail_elements_per_bay",
                                  f"the rigid-base track needs an even number ≥ 2 (a node at each seat), got {epb}")
    n_el = lay.n_seats * epb
    n_nodes = n_el + 1
    Le = lay.seat_spacing / epb
    x = np.arange(n_nodes) * Le
    seat_nodes = np.arange(lay.n_seats) * epb + epb // 2
    Ke, Me = rayleigh_timoshenko_matrices(np.full(n_el, Le), r.EI, r.kappa_GA, r.mass_per_length, r.rotary_inertia)
    n_full = 2 * n_nodes * n_rails
    K_parts, C_parts, M_parts = [], [], []
    for i in range(n_rails):
        base = i * n_nodes
        en = base + np.stack([np.arange(n_el), np.arange(1, n_el + 1)], axis=1)
        d = np.stack([2 * en[:, 0], 2 * en[:, 0] + 1, 2 * en[:, 1], 2 * en[:, 1] + 1], axis=1)
        K_parts.append(assemble(Ke, d, n_full))
        M_parts.append(assemble(Me, d, n_full))
        sd = (2 * (base + seat_nodes))[:, None]
        K_parts.append(assemble(np.full((seat_nodes.size, 1, 1), pad.stiffness), sd, n_full))
        C_parts.append(assemble(np.full((seat_nodes.size, 1, 1), pad.damping), sd, n_full))
    K_full, C_full, M_full = sum(K_parts[1:], K_parts[0]), sum(C_parts[1:], C_parts[0]), sum(M_parts[1:], M_parts[0])
    fixed = []
    if lay.end_condition == "clamped":
        for i in range(n_rails):
            for node in (i * n_nodes, i * n_nodes + n_nodes - 1):
                fixed += [2 * node, 2 * node + 1]
    T, retained = transformation_matrix(n_full, [], [], [], fixed_dofs=np.array(fixed, dtype=np.int64))
    reduced = -np.ones(n_full, dtype=np.int64)
    reduced[retained] = np.arange(retained.size)
    ys = [r.lateral_position] if n_rails == 1 else [r.lateral_position, -r.lateral_position]
    rails = tuple(RailLine(y=ys[i], x=x, w_dofs=reduced[2 * (i * n_nodes + np.arange(n_nodes))],
                           theta_dofs=reduced[2 * (i * n_nodes + np.arange(n_nodes)) + 1]) for i in range(n_rails))
    inputs = {"builder": "rigid_base", "version": RIGID_BASE_VERSION, "n_rails": n_rails,
              "track": {"rail": r.model_dump(), "pad": pad.model_dump(), "layout": lay.model_dump(),
                        "rail_elements_per_bay": epb}}
    return TrackModel(K=reduce_with_transformation(K_full, T).tocsr(), C=reduce_with_transformation(C_full, T).tocsr(),
                      M=reduce_with_transformation(M_full, T).tocsr(), rails=rails, T=T,
                      parts=RigidBaseParts(x=x, seat_x=x[seat_nodes]), inputs=inputs,
                      rail_section=RailSection(r.EI, r.kappa_GA))
