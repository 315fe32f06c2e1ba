"""Vehicle model (paper Eq. 4, Table 2) and Hertz contact (Eq. 5): docs/verification.md V1–V6."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.dynamics.vehicle import (
    bogie_frequencies_fixed_wheelsets,
    build_bogie,
    build_half_bogie_2d,
    car_body_mass,
    eq4_matrices,
    hertz_constant_circular,
    hertz_constant_elliptic,
    hertz_deflection,
    hertz_force,
    hertz_stiffness,
    static_primary_deflection,
    static_wheel_load,
)
from slabtrack.errors import SlabtrackInputError

CFG = VehicleConfig()


def test_v1_table2_defaults():
    """V1: paper Table 2 values as config defaults (exact)."""
    c = CFG
    assert (c.bogie_mass, c.wheelset_mass, c.car_body_mass) == (2600.0, 1800.0, 28000.0)
    assert (c.bogie_roll_inertia, c.bogie_pitch_inertia, c.wheelset_roll_inertia) == (1700.0, 1500.0, 1100.0)
    assert (c.half_gauge, c.half_wheelbase, c.suspension_half_span) == (0.75, 1.28, 1.00)
    assert (c.primary_stiffness, c.primary_damping) == (1.2e6, 4.0e3)


def test_v2_static_wheel_load():
    """V2: P_0 = (M_0 + M_b + 2M_w) g / 4 = 83.876 kN, axle load 17.1 t (derived, 1e-4)."""
    assert static_wheel_load(CFG) == pytest.approx(83.876e3, rel=1e-4)
    assert build_bogie(CFG).static_wheel_load == pytest.approx(83.876e3, rel=1e-4)
    assert build_half_bogie_2d(CFG).static_wheel_load == pytest.approx(83.876e3, rel=1e-4)


def test_axle_load_option():
    """Axle load sets M_0 so that (M_0 + M_b + 2M_w)/2 = axle load (paper: 17 t by modifying M_0)."""
    cfg = VehicleConfig(axle_load=25000.0)
    assert car_body_mass(cfg) == pytest.approx(2 * 25000 - 2600 - 3600)
    assert static_wheel_load(cfg) == pytest.approx(25000 * 9.81 / 2)
    with pytest.raises(SlabtrackInputError, match="vehicle.axle_load"):
        car_body_mass(VehicleConfig(axle_load=1000.0))


def test_v3_bogie_frequencies_closed_form_and_eigen():
    """V3: bounce 6.84, roll 8.46, pitch 11.52 Hz with the wheelsets fixed (closed form, 1e-3);
    cross-checked with the generalized eigenvalues of the bogie block of our matrices."""
    f = bogie_frequencies_fixed_wheelsets(CFG)
    assert f["bounce"] == pytest.approx(6.84, rel=1e-3)
    assert f["roll"] == pytest.approx(8.46, rel=1e-3)
    assert f["pitch"] == pytest.approx(11.52, rel=1e-3)
    veh = build_bogie(CFG)
    w2 = la.eigh(veh.K[4:, 4:], veh.M[4:, 4:], eigvals_only=True)
    assert np.sqrt(w2) / (2 * np.pi) == pytest.approx(sorted([6.84, 8.46, 11.52]), rel=1e-3)


def test_v4_static_primary_deflection():
    """V4: (M_0 + M_b) g / 4k = 62.5 mm (closed form, 1e-3)."""
    assert static_primary_deflection(CFG) == pytest.approx(62.5e-3, rel=1e-3)


def test_matrices_symmetric_and_statics():
    """Statics check (docs/dynamics.md, Model): K, C symmetric; the rigid vehicle on fixed contacts carries its weight with
    F_j = P_0 (statically determinate bogie) and the static spring compression is V4."""
    veh = build_bogie(CFG)
    assert np.allclose(veh.K, veh.K.T) and np.allclose(veh.C, veh.C.T)
    assert np.allclose(veh.C, CFG.primary_damping / CFG.primary_stiffness * veh.K)
    # wheel points held at 0: solve [K Hᵀ; H 0][x; F] = [f; 0]
    n, nc = veh.n_dofs, veh.n_contacts
    A = np.block([[veh.K, veh.H.T], [veh.H, np.zeros((nc, nc))]])
    sol = np.linalg.solve(A, np.concatenate([veh.f_ext, np.zeros(nc)]))
    assert sol[n:] == pytest.approx(np.full(nc, static_wheel_load(CFG)), rel=1e-12)
    assert sol[4] == pytest.approx(static_primary_deflection(CFG), rel=1e-12)


def test_eq4_full_matrices():
    """Eq. (4) with the secant Hertz stiffness: at δ_0 = (P_0/C_H)^{2/3} the static solution of the
    11-DOF system with the contact points fixed has Hertz forces P_0 (consistency of the assembly)."""
    veh = build_bogie(CFG)
    P0 = veh.static_wheel_load
    d0 = float(hertz_deflection(P0, veh.hertz_constant))
    M, C, K, f = eq4_matrices(veh, np.full(4, d0))
    assert M.shape == (11, 11) and np.allclose(K, K.T)
    assert np.all(M[:4, :4] == 0)
    # fix x_a = 0: K_bb x_b = f_b  → the springs carry the load, compression δ_0 at each wheel
    xb = np.linalg.solve(K[4:, 4:], f[4:])
    assert veh.H @ xb == pytest.approx(np.full(4, d0), rel=1e-9)


def test_v5_hertz_at_static_load():
    """V5: C_H 93.7 GN/m^1.5 at P_0: δ_0 92.9 µm, secant 0.903 GN/m, tangent 1.355 GN/m (closed form, 1e-3)."""
    P0 = static_wheel_load(CFG)
    assert float(hertz_deflection(P0, 93.7e9)) == pytest.approx(92.9e-6, rel=1e-3)
    ks, kt = hertz_stiffness(P0, 93.7e9)
    assert ks == pytest.approx(0.903e9, rel=1e-3)
    assert kt == pytest.approx(1.355e9, rel=1e-3)


def test_hertz_contact_loss_and_inverse():
    """Eq. (5) with the Macaulay bracket: F = 0 for δ ≤ 0; F(δ(F)) = F."""
    assert np.all(hertz_force(np.array([-1e-5, 0.0]), 93.7e9) == 0.0)
    F = np.array([1e3, 8e4, 2e5])
    assert hertz_force(hertz_deflection(F, 93.7e9), 93.7e9) == pytest.approx(F, rel=1e-12)


def test_v6_hertz_constant():
    """V6: E 210 GPa, ν 0.3, R_w 0.46, R_r 0.30 m → 94.1 (elliptical) and 93.8 (circular) GN/m^1.5
    (closed form, Johnson 1985, 1e-2); with R_w = 0.45 the circular value is 93.3 (docs/dynamics.md, Model)."""
    assert hertz_constant_elliptic(210e9, 0.3, 0.46, 0.30) == pytest.approx(94.1e9, rel=1e-2)
    assert hertz_constant_circular(210e9, 0.3, 0.46, 0.30) == pytest.approx(93.8e9, rel=1e-2)
    assert hertz_constant_circular(210e9, 0.3, 0.45, 0.30) == pytest.approx(93.3e9, rel=1e-2)
    # equal radii: the elliptic solution reduces to the circular one
    assert hertz_constant_elliptic(210e9, 0.3, 0.4, 0.4) == pytest.approx(hertz_constant_circular(210e9, 0.3, 0.4, 0.4))
