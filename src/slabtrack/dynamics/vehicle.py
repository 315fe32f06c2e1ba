"""The vehicle: the 11-DOF bogie of paper Eq. (4) and Table 2, and the Hertzian wheel–rail contact (Eq. 5).

Paper Eqs. 4–5, Table 2; docs/dynamics.md, Model.  z is positive downward.  DOFs with mass (paper x_b):
``[z_w1, φ_w1, z_w2, φ_w2, z_b, φ_b, θ_b]``; wheelset 1 leads at x = +d; s = +1 is the left wheel,
−1 the right one; roll is positive when the left side goes down; pitch θ with z(x) = z_c − x θ.
The four massless contact DOFs (paper x_a = [z_c1L, z_c1R, z_c2L, z_c2R]) are constrained to the rails.
In the coupled simulation they are eliminated (docs/dynamics.md, Model): the contact force of contact j is
F_j = C_H ⟨h_j x_b − w_rail,j − r_j⟩^{3/2}, where h_j is the wheel-point row.  The full 11-DOF
matrices of Eq. (4) with the secant Hertz stiffness are available from :func:`eq4_matrices`.

The half car body is a constant vertical load M_0 g at the bogie centroid (the secondary suspension
filters the track frequencies [paper]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ellipe, ellipk

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.errors import SlabtrackInputError

BOGIE_DOFS = ("z_w1", "phi_w1", "z_w2", "phi_w2", "z_b", "phi_b", "theta_b")
CONTACTS = ("1L", "1R", "2L", "2R")


@dataclass(frozen=True)
class VehicleModel:
    """Linear multibody vehicle with point contacts (the massless contact DOFs eliminated).

    ``M ẍ + C ẋ + K x = f_ext − Hᵀ F`` where F (n_contacts,) are the compressive Hertz forces and
    row j of ``H`` gives the vertical displacement of wheel point j."""

    M: np.ndarray  # (n, n)
    C: np.ndarray  # (n, n)
    K: np.ndarray  # (n, n), primary suspension only
    f_ext: np.ndarray  # (n,) gravity loads (downward positive)
    H: np.ndarray  # (n_contacts, n)
    contact_rail_side: np.ndarray  # (n_contacts,) +1 left, -1 right, 0 for a one-rail (2D) model
    contact_offset: np.ndarray  # (n_contacts,) x of the contact relative to the bogie centre, m
    hertz_constant: float  # C_H, N/m^1.5
    dof_names: tuple[str, ...]
    contact_names: tuple[str, ...]

    @property
    def n_dofs(self) -> int:
        return int(self.M.shape[0])

    @property
    def n_contacts(self) -> int:
        return int(self.H.shape[0])

    @property
    def static_wheel_load(self) -> float:
        """P_0: total weight shared equally by the contacts (the bogie is statically determinate), N."""
        return float(self.f_ext.sum() / self.n_contacts)


def car_body_mass(cfg: VehicleConfig) -> float:
    """M_0; if ``axle_load`` (kg) is given, M_0 = 2·axle_load − M_b − 2 M_w (so the axle load is met)."""
    if cfg.axle_load is None:
        return float(cfg.car_body_mass)
    m0 = 2.0 * cfg.axle_load - cfg.bogie_mass - 2.0 * cfg.wheelset_mass
    if m0 < 0:
        raise SlabtrackInputError("vehicle.axle_load", f"too small for the bogie and wheelset masses ({cfg.axle_load} kg)")
    return float(m0)


def static_wheel_load(cfg: VehicleConfig) -> float:
    """P_0 = (M_0 + M_b + 2 M_w) g / 4 (docs/dynamics.md, Model; 83.876 kN for Table 2)."""
    return (car_body_mass(cfg) + cfg.bogie_mass + 2 * cfg.wheelset_mass) * cfg.gravity / 4.0


def _spring_rows(cfg: VehicleConfig) -> np.ndarray:
    """(4, 7) compression rows T of the primary springs (i, s): (z_b + sΔφ_b − x_iθ_b) − (z_wi + sΔφ_wi)."""
    d, dl = cfg.half_wheelbase, cfg.suspension_half_span
    rows = []
    for i, xi in ((0, d), (1, -d)):
        for s in (1.0, -1.0):
            t = np.zeros(7)
            t[4], t[5], t[6] = 1.0, s * dl, -xi
            t[2 * i] -= 1.0
            t[2 * i + 1] -= s * dl
            rows.append(t)
    return np.array(rows)


def build_bogie(cfg: VehicleConfig) -> VehicleModel:
    """The 3D bogie of paper Eq. (4) with Table 2 data (docs/dynamics.md, Model), contacts in the order 1L, 1R, 2L, 2R."""
    m0 = car_body_mass(cfg)
    M = np.diag(
        [cfg.wheelset_mass, cfg.wheelset_roll_inertia, cfg.wheelset_mass, cfg.wheelset_roll_inertia,
         cfg.bogie_mass, cfg.bogie_roll_inertia, cfg.bogie_pitch_inertia]
    )
    T = _spring_rows(cfg)
    K = cfg.primary_stiffness * T.T @ T
    C = cfg.primary_damping * T.T @ T
    g = cfg.gravity
    f_ext = g * np.array([cfg.wheelset_mass, 0, cfg.wheelset_mass, 0, cfg.bogie_mass + m0, 0, 0])
    H = np.zeros((4, 7))
    sides = np.array([1.0, -1.0, 1.0, -1.0])
    for j, (i, s) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
        H[j, 2 * i] = 1.0
        H[j, 2 * i + 1] = s * cfg.half_gauge
    offsets = np.array([cfg.half_wheelbase, cfg.half_wheelbase, -cfg.half_wheelbase, -cfg.half_wheelbase])
    return VehicleModel(M, C, K, f_ext, H, sides, offsets, cfg.hertz_constant, BOGIE_DOFS, CONTACTS)


def build_half_bogie_2d(cfg: VehicleConfig) -> VehicleModel:
    """One-rail (2D) half bogie of the 2D regression case (docs/verification.md): DOFs [z_w1, z_w2, z_b, θ_b]; each
    wheel carries half a wheelset (M_w/2 = 900 kg), the bogie M_b/2 and J_bp/2, one primary spring
    (k, c) per wheel, and half of the car-body load (M_0/2) g = 14 t·g; P_0 = 83.876 kN."""
    m0 = car_body_mass(cfg)
    d = cfg.half_wheelbase
    mw, mb, jb = cfg.wheelset_mass / 2, cfg.bogie_mass / 2, cfg.bogie_pitch_inertia / 2
    M = np.diag([mw, mw, mb, jb])
    T = np.array([[-1.0, 0.0, 1.0, -d], [0.0, -1.0, 1.0, d]])
    K = cfg.primary_stiffness * T.T @ T
    C = cfg.primary_damping * T.T @ T
    g = cfg.gravity
    f_ext = g * np.array([mw, mw, mb + m0 / 2, 0.0])
    H = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
    return VehicleModel(M, C, K, f_ext, H, np.zeros(2), np.array([d, -d]), cfg.hertz_constant,
                        ("z_w1", "z_w2", "z_b", "theta_b"), ("1", "2"))


def bogie_frequencies_fixed_wheelsets(cfg: VehicleConfig) -> dict[str, float]:
    """Bounce, roll and pitch frequencies of the bogie on its primary springs with the wheelsets fixed, Hz
    (closed form √(4k/M_b), √(4kΔ²/J_br), √(4kd²/J_bp); V3)."""
    veh = build_bogie(cfg)
    kb = veh.K[4:, 4:]
    mb = veh.M[4:, 4:]
    w = np.sqrt(np.diag(kb) / np.diag(mb))  # kb is diagonal for the symmetric bogie
    return {"bounce": w[0] / (2 * np.pi), "roll": w[1] / (2 * np.pi), "pitch": w[2] / (2 * np.pi)}


def static_primary_deflection(cfg: VehicleConfig) -> float:
    """(M_0 + M_b) g / (4k), m (V4: 62.5 mm)."""
    return (car_body_mass(cfg) + cfg.bogie_mass) * cfg.gravity / (4 * cfg.primary_stiffness)


# --------------------------------------------------------------------------------------------------
# Hertz contact (paper Eq. 5, docs/dynamics.md, Model)


def hertz_force(delta: np.ndarray | float, c_h: float) -> np.ndarray:
    """F = C_H ⟨δ⟩^{3/2} (compression positive; contact loss gives 0)."""
    d = np.maximum(np.asarray(delta, dtype=float), 0.0)
    return c_h * d * np.sqrt(d)


def hertz_deflection(force: np.ndarray | float, c_h: float) -> np.ndarray:
    """δ = (F / C_H)^{2/3} for F ≥ 0."""
    return (np.maximum(np.asarray(force, dtype=float), 0.0) / c_h) ** (2.0 / 3.0)


def hertz_stiffness(force: float, c_h: float) -> tuple[float, float]:
    """(secant k_H = C_H δ^{1/2}, tangent 1.5 C_H δ^{1/2}) at the load ``force`` (V5)."""
    d = float(hertz_deflection(force, c_h))
    return c_h * np.sqrt(d), 1.5 * c_h * np.sqrt(d)


def hertz_constant_circular(E: float, nu: float, r_wheel: float, r_rail: float) -> float:
    """C_H ≈ (4/3) E* (R_w R_r)^{1/4}, with 1/E* = 2(1 − ν²)/E (same material; docs/dynamics.md, Model, V6)."""
    e_star = E / (2.0 * (1.0 - nu**2))
    return 4.0 / 3.0 * e_star * (r_wheel * r_rail) ** 0.25


def hertz_constant_elliptic(E: float, nu: float, r_wheel: float, r_rail: float) -> float:
    """Exact elliptical Hertz constant C_H = P/δ^{3/2} (Johnson, Contact Mechanics §4.2, Eq. 3.64).

    Relative curvatures A = 1/(2R_1), B = 1/(2R_2) with B ≥ A; the contact ellipse semi-axes a ≥ b
    (b along the larger curvature) and e² = 1 − b²/a² satisfy
    B/A = ((a/b)² E(e) − K(e)) / (K(e) − E(e)); a³ = 3P (K − E) / (2π E* e² A); δ = p_0 b K(e)/E*."""
    e_star = E / (2.0 * (1.0 - nu**2))
    A, B = sorted((0.5 / r_wheel, 0.5 / r_rail))
    ratio = B / A
    if ratio == 1.0:
        return hertz_constant_circular(E, nu, r_wheel, r_rail)

    def f(m: float) -> float:  # m = e²
        k, e = ellipk(m), ellipe(m)
        return (e / (1.0 - m) - k) / (k - e) - ratio

    lo, hi = 1e-12, 1.0 - 1e-12
    for _ in range(200):  # bisection: f increases monotonically with m
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            hi = mid
        else:
            lo = mid
    m = 0.5 * (lo + hi)
    k, e = ellipk(m), ellipe(m)
    P = 1.0
    a = (3 * P * (k - e) / (2 * np.pi * e_star * m * A)) ** (1.0 / 3.0)
    b = a * np.sqrt(1.0 - m)
    p0 = 3 * P / (2 * np.pi * a * b)
    delta = p0 * b * k / e_star
    return float(P / delta**1.5)


# --------------------------------------------------------------------------------------------------
# Paper Eq. (4) in full (11 DOFs), for completeness and checks


def eq4_matrices(veh: VehicleModel, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping, stiffness and load of paper Eq. (4) with x = [x_a; x_b] and the secant Hertz
    stiffness k_H,j = C_H ⟨δ_j⟩^{1/2} (docs/dynamics.md, Model): diag(0, M_bb) ẍ + diag(0, C_bb) ẋ + K x = [F_a; F_b]."""
    nc, nb = veh.n_contacts, veh.n_dofs
    kh = veh.hertz_constant * np.sqrt(np.maximum(np.asarray(delta, dtype=float), 0.0))
    n = nc + nb
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    M[nc:, nc:] = veh.M
    C[nc:, nc:] = veh.C
    K[nc:, nc:] = veh.K + veh.H.T @ (kh[:, None] * veh.H)
    K[:nc, :nc] = np.diag(kh)
    K[:nc, nc:] = -(kh[:, None] * veh.H)
    K[nc:, :nc] = K[:nc, nc:].T
    f = np.concatenate([np.zeros(nc), veh.f_ext])
    return M, C, K, f


#: Mass of the carrier of a moving load, kg: small enough that F stays within a few per cent of the
#: load over a random irregularity (F − P = m r̈), large enough that the carrier–Hertz resonance
#: (√(k_H/m)/2π ≈ 1.8 kHz) is resolved by the default step (≈ 27 steps per period).
MOVING_LOAD_CARRIER_MASS = 10.0


def build_moving_load(cfg: VehicleConfig, n_rails: int) -> VehicleModel:
    """A constant vertical load per rail (``vehicle.moving_load``, default the bogie's P_0) moving at the
    run's speed, carried by a light mass (:data:`MOVING_LOAD_CARRIER_MASS`) on the Hertz contact so that
    the same integrators apply; at rest and on a smooth rail the contact force equals the load."""
    if n_rails not in (1, 2):
        raise SlabtrackInputError("track", f"a moving load needs 1 or 2 rails, got {n_rails}")
    P = float(cfg.moving_load) if cfg.moving_load is not None else build_half_bogie_2d(cfg).static_wheel_load
    n = n_rails
    m = MOVING_LOAD_CARRIER_MASS
    side = np.zeros(1) if n == 1 else np.array([1.0, -1.0])
    names = ("1",) if n == 1 else ("L", "R")
    return VehicleModel(np.eye(n) * m, np.zeros((n, n)), np.zeros((n, n)), np.full(n, P),
                        np.eye(n), side, np.zeros(n), cfg.hertz_constant, tuple(f"z_{s}" for s in names), names)
