"""2D beam track models (docs/verification.md, The 2D regression case; docs/modal.md, 2D track models).

References: the §9.3 specification itself (636 free DOFs, seat positions, clamped ends), hand
computation of masses and stiffnesses from the design data, static equilibrium (sum of support
reactions equals the load)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.track2d import build_regression_track2d, build_track2d

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def test_regression_track_layout():
    """§9.3: 40 bays × 0.65 m, 4 elements per bay, seats at (j + ½)·0.65 m, 636 free DOFs."""
    m = build_regression_track2d()
    assert m.n_dofs == 636
    rail = m.rails[0]
    assert rail.x.size == 161 and rail.x[-1] == pytest.approx(26.0)
    assert np.allclose(m.parts.seat_x, (np.arange(40) + 0.5) * 0.65)
    assert rail.w_dofs[0] == -1 and rail.w_dofs[-1] == -1 and rail.theta_dofs[0] == -1
    for A in (m.K, m.C, m.M):
        assert abs(A - A.T).max() <= 1e-9 * abs(A).max()


def test_regression_track_mass_and_support():
    """Mass of a vertical translation = (60 + 2400·1.3·0.26) kg/m · 26 m (hand computation)."""
    m = build_regression_track2d()
    slab = m.parts.beams["slab"]
    rail = m.parts.beams["rail"]
    u = np.zeros(m.n_dofs)
    u[rail.w_dofs[1:-1]] = 1.0
    u[slab.w_dofs[1:-1]] = 1.0
    # Interior nodes only (the ends are clamped): the field is a unit translation except in the two
    # end elements, so the mass is the hand value within the end-element share (2 %).
    mass = u @ (m.M @ u)
    per_m = 60.0 + 2400 * 1.3 * 0.26
    assert mass == pytest.approx(per_m * 26.0, rel=0.02)


def test_static_equilibrium_point_load():
    """A point load P on the rail: the foundation reaction ∫ k w dx plus the clamped-end reactions
    equals P (statics), and the deflection is positive (downward) under the load."""
    m = build_regression_track2d()
    from slabtrack.modal.receptance import rail_point_vector

    n = rail_point_vector(m, 13.325, 0).toarray().ravel()
    P = 83.876e3
    import scipy.sparse.linalg as sla

    u = sla.spsolve(m.K.tocsc(), P * n)
    assert n @ u > 0
    slab = m.parts.beams["slab"]
    w_slab = u[slab.w_dofs[1:-1]]
    # The Winkler reaction of the slab (consistent, ≈ k Σ w Δx) carries almost all the load.
    reaction = 130e6 * np.sum(w_slab) * 0.1625
    assert reaction == pytest.approx(P, rel=0.01)


def test_config_model_layers_and_joints():
    """Default design (C25/30, t1 0.19, w1 2.6, t2 0.26, w2 3.2): panel beam of half width with joints
    every 8 seats (duplicate nodes), continuous roadbed, mass per metre from the design (hand)."""
    cfg = load_config(None, {"track": {"layout": {"n_seats": 24, "end_condition": "free"}}})
    m = build_track2d(cfg)
    n_nodes = 24 * 4 + 1
    n_joints = 24 // 8 - 1
    assert m.n_dofs == 2 * (3 * n_nodes + n_joints)
    u = np.zeros(m.n_dofs)
    for b in m.parts.beams.values():
        u[b.all_w_dofs] = 1.0
    mass = u @ (m.M @ u)
    rho = 2400.0
    per_m = 60.0 + rho * 1.3 * 0.19 + rho * 1.6 * 0.26
    assert mass == pytest.approx(per_m * 24 * 0.65, rel=0.02)
    # Rigid vertical translation of everything: only the foundation resists, k_f · w2/2 · length.
    assert u @ (m.K @ u) == pytest.approx(100e6 * 1.6 * 24 * 0.65, rel=1e-9)


def test_single_layer_and_bad_mesh():
    cfg = load_config(None, {"design": {"t2": 0.0}, "track": {"layout": {"n_seats": 16}}})
    m = build_track2d(cfg)
    assert "roadbed" not in m.parts.beams
    bad = load_config(None, {"track": {"mesh": {"rail_elements_per_bay": 3}, "layout": {"n_seats": 16}}})
    with pytest.raises(SlabtrackInputError) as err:
        build_track2d(bad)
    assert err.value.field == "track.mesh.rail_elements_per_bay"
