"""Clause functions of the reconstructed EN 16432-2 static method for the concrete parts.

The standard's text is not public; each function implements one step of the reconstruction documented in
``docs/static_method.md`` (§1 calculation chain, §2 method model) with classical formulas.  All functions are pure and
broadcast over NumPy arrays (the design grid of Fig. 6 is evaluated in one call).  SI units; sign
conventions: loads and deflections positive downward, sagging moments positive, tensile stresses positive,
``z`` measured upward from the bottom of the roadbed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import special

Array = NDArray[np.float64]


# --------------------------------------------------------------------------------------------- loads (§4.1)
def design_wheel_load(axle_load_kg: ArrayLike, g: float = 9.81, daf: float = 1.5) -> Array:
    """Q_dyn = φ_dyn · m_ax g / 2 (docs/static_method.md, §1 design wheel load; DAF 1.5 [paper §2.1]), N."""
    return daf * np.asarray(axle_load_kg, dtype=float) * g / 2.0


# ---------------------------------------------------------------------------------- rail (§4.2, Zimmermann)
def zimmermann_eta(xi: ArrayLike) -> Array:
    """η(ξ) = e^(−ξ) (cos ξ + sin ξ), deflection influence line of a beam on Winkler springs (docs/static_method.md, §1 rail seat loads)."""
    xi = np.abs(np.asarray(xi, dtype=float))
    return np.exp(-xi) * (np.cos(xi) + np.sin(xi))


def zimmermann_mu(xi: ArrayLike) -> Array:
    """μ(ξ) = e^(−ξ) (cos ξ − sin ξ), moment influence line of a beam on Winkler springs (docs/static_method.md, §1 rail seat loads)."""
    xi = np.abs(np.asarray(xi, dtype=float))
    return np.exp(-xi) * (np.cos(xi) - np.sin(xi))


def rail_support_stiffness(pad_stiffness: float, support_stiffness: float | None = None) -> float:
    """Seat stiffness: the pad, optionally in series with a support stiffness 1/k = 1/k_p + 1/k_s (docs/static_method.md, §1 rail seat loads)."""
    if support_stiffness is None:
        return float(pad_stiffness)
    return 1.0 / (1.0 / pad_stiffness + 1.0 / support_stiffness)


def rail_characteristic_length(EI_r: float, seat_spacing: float, seat_stiffness: float) -> float:
    """L_r = (4 EI_r a / k_p)^(1/4), smeared supports (docs/static_method.md, §1 rail seat loads, Zimmermann)."""
    return float((4.0 * EI_r * seat_spacing / seat_stiffness) ** 0.25)


def rail_seat_loads(
    wheel_loads: ArrayLike, wheel_x: ArrayLike, seat_x: ArrayLike, L_r: float, seat_spacing: float
) -> Array:
    """Seat loads F_j = a/(2 L_r) Σ_i Q_i η(|x_j − x_i|/L_r) (docs/static_method.md, §1 rail seat loads), N, one per seat position."""
    Q = np.atleast_1d(np.asarray(wheel_loads, dtype=float))
    xw = np.atleast_1d(np.asarray(wheel_x, dtype=float))
    xs = np.asarray(seat_x, dtype=float)
    eta = zimmermann_eta((xs[:, None] - xw[None, :]) / L_r)
    return seat_spacing / (2.0 * L_r) * (eta @ Q)


def rail_moment(wheel_loads: ArrayLike, wheel_x: ArrayLike, x: ArrayLike, L_r: float) -> Array:
    """Rail bending moment M_r(x) = L_r/4 Σ_i Q_i μ(|x − x_i|/L_r) (docs/static_method.md, §1 rail seat loads), N·m (sagging positive)."""
    Q = np.atleast_1d(np.asarray(wheel_loads, dtype=float))
    xw = np.atleast_1d(np.asarray(wheel_x, dtype=float))
    xx = np.atleast_1d(np.asarray(x, dtype=float))
    return L_r / 4.0 * (zimmermann_mu((xx[:, None] - xw[None, :]) / L_r) @ Q)


def rail_deflection(
    wheel_loads: ArrayLike, wheel_x: ArrayLike, x: ArrayLike, L_r: float, seat_spacing: float, seat_stiffness: float
) -> Array:
    """Rail deflection w(x) = a/(2 k_p L_r) Σ_i Q_i η(|x − x_i|/L_r) (docs/static_method.md, §1 rail seat loads), m."""
    Q = np.atleast_1d(np.asarray(wheel_loads, dtype=float))
    xw = np.atleast_1d(np.asarray(wheel_x, dtype=float))
    xx = np.atleast_1d(np.asarray(x, dtype=float))
    return seat_spacing / (2.0 * seat_stiffness * L_r) * (zimmermann_eta((xx[:, None] - xw[None, :]) / L_r) @ Q)


# --------------------------------------------------------------------------------- composite section (§5.1)
def composite_neutral_axis(
    E1: ArrayLike, w1: ArrayLike, t1: ArrayLike, E2: ArrayLike, w2: ArrayLike, t2: ArrayLike
) -> Array:
    """z_na = [A1 (t2 + t1/2) + A2 t2/2] / (A1 + A2), A_k = E_k w_k t_k, from the roadbed bottom (docs/static_method.md, §1 composite section)."""
    A1 = np.asarray(E1) * np.asarray(w1) * np.asarray(t1)
    A2 = np.asarray(E2) * np.asarray(w2) * np.asarray(t2)
    t1 = np.asarray(t1, dtype=float)
    t2 = np.asarray(t2, dtype=float)
    return (A1 * (t2 + t1 / 2.0) + A2 * t2 / 2.0) / (A1 + A2)


def composite_bending_stiffness(
    E1: ArrayLike, w1: ArrayLike, t1: ArrayLike, E2: ArrayLike, w2: ArrayLike, t2: ArrayLike
) -> Array:
    """EI_c of the fully bonded two-layer rectangle about z_na (docs/static_method.md, §1 composite section, parallel-axis theorem), N·m²."""
    E1, w1, t1, E2, w2, t2 = (np.asarray(v, dtype=float) for v in (E1, w1, t1, E2, w2, t2))
    z = composite_neutral_axis(E1, w1, t1, E2, w2, t2)
    A1, A2 = E1 * w1 * t1, E2 * w2 * t2
    return (
        E1 * w1 * t1**3 / 12.0
        + A1 * (t2 + t1 / 2.0 - z) ** 2
        + E2 * w2 * t2**3 / 12.0
        + A2 * (t2 / 2.0 - z) ** 2
    )


def unbonded_bending_stiffness(
    E1: ArrayLike, w1: ArrayLike, t1: ArrayLike, E2: ArrayLike, w2: ArrayLike, t2: ArrayLike
) -> Array:
    """Σ E_k I_k of two layers bending independently (no bond, docs/static_method.md, §1 composite section), N·m²."""
    return (
        np.asarray(E1) * np.asarray(w1) * np.asarray(t1) ** 3 / 12.0
        + np.asarray(E2) * np.asarray(w2) * np.asarray(t2) ** 3 / 12.0
    )


def fibre_stress(M: ArrayLike, z_na: ArrayLike, z: ArrayLike, E: ArrayLike, EI: ArrayLike) -> Array:
    """Navier: σ(z) = M (z_na − z) E(z)/EI, tension positive, sagging M positive (docs/static_method.md, §1 composite section), Pa."""
    return np.asarray(M) * (np.asarray(z_na) - np.asarray(z)) * np.asarray(E) / np.asarray(EI)


# ------------------------------------------------------------------------------- longitudinal beam (§5.2)
def beam_characteristic_length(EI: ArrayLike, bed_modulus: float, width: ArrayLike) -> Array:
    """L_s = (4 EI / (k w))^(1/4) of a beam of width w on Winkler modulus k (docs/static_method.md, §1 beam model), m."""
    return (4.0 * np.asarray(EI, dtype=float) / (bed_modulus * np.asarray(width, dtype=float))) ** 0.25


# ------------------------------------------------------------------------------------- slab model (§5.3 b)
def westergaard_equivalent_radius(pad_length: float, pad_width: float, h: ArrayLike) -> Array:
    """Westergaard's equivalent radius b: a = √(A/π); b = √(1.6 a² + h²) − 0.675 h if a < 1.724 h, else a.

    [standard] Westergaard (1926) interior-load correction; docs/static_method.md, §1 slab model."""
    a = np.sqrt(pad_length * pad_width / np.pi)
    h = np.asarray(h, dtype=float)
    b = np.sqrt(1.6 * a**2 + h**2) - 0.675 * h
    return np.where(a < 1.724 * h, b, a)


def plate_radius_of_stiffness(D: ArrayLike, bed_modulus: float) -> Array:
    """ℓ = (D/k)^(1/4), radius of relative stiffness of a plate on a Winkler foundation (docs/static_method.md, §1 slab model), m."""
    return (np.asarray(D, dtype=float) / bed_modulus) ** 0.25


def plate_point_load_moments(P: ArrayLike, dx: ArrayLike, dy: ArrayLike, ell: ArrayLike, nu: float) -> tuple[Array, Array]:
    """Plate moments (m_xx, m_yy) per unit width at offset (dx, dy) ≠ 0 from a point load P on an infinite
    plate on Winkler springs: w = −P ℓ²/(2πD) kei(r/ℓ), so [standard, Hertz/Westergaard]

    M_r = P/(2π) [ker ρ − (1−ν) kei'(ρ)/ρ], M_t = P/(2π) [ν ker ρ + (1−ν) kei'(ρ)/ρ], ρ = r/ℓ,

    rotated to x, y (docs/static_method.md, §1 slab model, Kelvin-function superposition), N·m/m, sagging positive."""
    dx = np.asarray(dx, dtype=float)
    dy = np.asarray(dy, dtype=float)
    r = np.hypot(dx, dy)
    rho = r / np.asarray(ell, dtype=float)
    ker = special.ker(rho)
    keip_rho = special.keip(rho) / rho
    P = np.asarray(P, dtype=float)
    Mr = P / (2.0 * np.pi) * (ker - (1.0 - nu) * keip_rho)
    Mt = P / (2.0 * np.pi) * (nu * ker + (1.0 - nu) * keip_rho)
    c2 = (dx / r) ** 2
    s2 = 1.0 - c2
    return Mr * c2 + Mt * s2, Mr * s2 + Mt * c2


def westergaard_interior_moment(P: ArrayLike, ell: ArrayLike, b: ArrayLike, nu: float) -> Array:
    """Moment under the centre of a circular load: m = (1+ν) P/(4π) [ln(ℓ/b) + 0.6159] (Westergaard 1926,
    interior case; docs/static_method.md, §1 slab model), N·m/m, both directions."""
    return (1.0 + nu) * np.asarray(P) / (4.0 * np.pi) * (np.log(np.asarray(ell) / np.asarray(b)) + 0.6159)


# ------------------------------------------------------------------------------------ lateral beam (§5.4)
def winkler_transfer_matrix(beta: ArrayLike, EI: ArrayLike, length: ArrayLike) -> Array:
    """Field transfer matrix of a uniform beam on Winkler springs for the state (w, w', EI w'', EI w''').

    EI w'''' + k_s w = 0 with β = (k_s/(4 EI))^(1/4); Krylov functions F1 = cosh cos, F2 = cosh sin + sinh cos,
    F3 = sinh sin, F4 = cosh sin − sinh cos of βx [standard, Hetényi 1946].  Shape (..., 4, 4)."""
    beta = np.asarray(beta, dtype=float)
    EI = np.asarray(EI, dtype=float)
    u = beta * np.asarray(length, dtype=float)
    ch, sh, c, s = np.cosh(u), np.sinh(u), np.cos(u), np.sin(u)
    F1, F2, F3, F4 = ch * c, ch * s + sh * c, sh * s, ch * s - sh * c
    b = beta
    # columns: responses to unit w, w', w'', w''' at the start (fundamental solutions Y1..Y4)
    T = np.empty(np.broadcast(u, EI).shape + (4, 4))
    T[..., 0, 0], T[..., 1, 0], T[..., 2, 0], T[..., 3, 0] = F1, -b * F4, -2 * b**2 * F3, -2 * b**3 * F2
    T[..., 0, 1], T[..., 1, 1], T[..., 2, 1], T[..., 3, 1] = F2 / (2 * b), F1, -b * F4, -2 * b**2 * F3
    T[..., 0, 2], T[..., 1, 2], T[..., 2, 2], T[..., 3, 2] = F3 / (2 * b**2), F2 / (2 * b), F1, -b * F4
    T[..., 0, 3], T[..., 1, 3], T[..., 2, 3], T[..., 3, 3] = F4 / (4 * b**3), F3 / (2 * b**2), F2 / (2 * b), F1
    # to physical state (w, θ, m = EI w'', v = EI w'''): T_phys = D T D^-1, D = diag(1, 1, EI, EI)
    T[..., 2:, :2] *= EI[..., None, None]
    T[..., :2, 2:] /= EI[..., None, None]
    return T


def lateral_beam_moments(
    P: ArrayLike,
    k_s: ArrayLike,
    EI_inner: ArrayLike,
    EI_outer: ArrayLike,
    load_half_spacing: float,
    inner_half_width: ArrayLike,
    outer_half_width: ArrayLike,
) -> tuple[Array, Array]:
    """Free-free lateral beam on Winkler springs k_s (per unit length), symmetric about the track centre,
    stiffness EI_inner over |y| ≤ w1/2 (composite) and EI_outer beyond (roadbed alone), two loads P at
    ±s_g/2 (docs/static_method.md, §1 lateral model).  Exact transfer-matrix solution of the half beam with symmetry at y = 0 and a free end.

    Returns (M under the load, M at the centre), sagging positive, N·m (per the beam's width)."""
    P = np.asarray(P, dtype=float)
    k_s = np.asarray(k_s, dtype=float)
    EI_i = np.asarray(EI_inner, dtype=float)
    EI_o = np.asarray(EI_outer, dtype=float)
    beta_i = (k_s / (4.0 * EI_i)) ** 0.25
    beta_o = (k_s / (4.0 * EI_o)) ** 0.25
    T1 = winkler_transfer_matrix(beta_i, EI_i, load_half_spacing)
    T2 = winkler_transfer_matrix(beta_i, EI_i, np.asarray(inner_half_width) - load_half_spacing)
    # a very flexible outer strip (thin roadbed) has decayed completely after βL ≈ 30; truncating it there is
    # exact to e^-30 and keeps cosh(βL) finite
    L3 = np.minimum(np.asarray(outer_half_width) - np.asarray(inner_half_width), 30.0 / beta_o)
    T3 = winkler_transfer_matrix(beta_o, EI_o, L3)
    T32 = T3 @ T2
    T = T32 @ T1
    # s0 = (w0, 0, m0, 0); end conditions m = v = 0:  T[2:, [0, 2]] (w0, m0) = -P T32[2:, 3]
    A = T[..., 2:, :][..., :, [0, 2]]
    rhs = -P[..., None] * T32[..., 2:, 3]
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    w0, m0 = sol[..., 0], sol[..., 1]
    m_load = T1[..., 2, 0] * w0 + T1[..., 2, 2] * m0
    return -m_load, -m0


# ------------------------------------------------------------------------------------- temperature (§5.5)
def bradbury_coefficient(lam: ArrayLike) -> Array:
    """C(λ) = 1 − 2 cos λ cosh λ (tan λ + tanh λ)/(sin 2λ + sinh 2λ) (Bradbury 1938; docs/static_method.md, §1 temperature)."""
    lam = np.asarray(lam, dtype=float)
    lam_c = np.minimum(lam, 30.0)  # C → 1 for long slabs; avoid overflow of cosh
    num = 2.0 * (np.cos(lam_c) * np.cosh(lam_c)) * (np.tan(lam_c) + np.tanh(lam_c))
    den = np.sin(2.0 * lam_c) + np.sinh(2.0 * lam_c)
    return np.where(lam > 30.0, 1.0, 1.0 - num / den)


def bradbury_lambda(length: ArrayLike, ell: ArrayLike) -> Array:
    """λ = L/(√8 ℓ) (Bradbury; docs/static_method.md, §1 temperature)."""
    return np.asarray(length, dtype=float) / (np.sqrt(8.0) * np.asarray(ell, dtype=float))


def curling_stress(
    E: ArrayLike,
    alpha_T: float,
    delta_T: ArrayLike,
    nu: float,
    C_main: ArrayLike = 1.0,
    C_cross: ArrayLike = 1.0,
) -> Array:
    """Curling stress of a slab with a linear temperature difference ΔT over its depth (docs/static_method.md, §1 temperature):
    σ = E α_T ΔT/2 · (C_main + ν C_cross)/(1 − ν²) (Bradbury); with C = 1 it is the restrained-plate value
    E α_T ΔT/(2(1−ν)).  Pa, tension at the cooler face."""
    return (
        np.asarray(E) * alpha_T * np.asarray(delta_T) / 2.0
        * (np.asarray(C_main) + nu * np.asarray(C_cross)) / (1.0 - nu**2)
    )


def composite_restrained_temperature_stress(
    E: ArrayLike, alpha_T: float, gradient: float, z_na: ArrayLike, z: ArrayLike, nu: float
) -> Array:
    """σ_T(z) = E(z) α_T g (z_na − z)/(1 − ν): restrained curling of the full-bond composite with a linear
    gradient g over its whole depth (top warmer for g > 0; docs/static_method.md, §1 temperature), Pa."""
    return np.asarray(E) * alpha_T * gradient * (np.asarray(z_na) - np.asarray(z)) / (1.0 - nu)


# ------------------------------------------------------------------------- strength, fatigue, SF (§6, §7)
def size_effect_flexural_strength(f_ctm: ArrayLike, h: ArrayLike) -> Array:
    """f_ctm,fl = max((1.6 − h) f_ctm, f_ctm), h in m (EN 1992-1-1 Eq. 3.23; docs/static_method.md, §1 strength), Pa."""
    return np.maximum((1.6 - np.asarray(h)) * np.asarray(f_ctm), np.asarray(f_ctm))


def goodman_fatigue_limit(f: ArrayLike, sigma_min: ArrayLike, a: float = 0.5, b: float = 0.45, c: float = 0.9) -> Array:
    """f_lim = f (a + b σ_min/f) ≤ c f (docs/static_method.md, §1 fatigue and safety factors, by analogy with EN 1992-1-1 6.8.7), Pa."""
    f = np.asarray(f, dtype=float)
    return np.minimum(f * a + b * np.maximum(np.asarray(sigma_min, dtype=float), 0.0), c * f)


def safety_factor(f_lim: ArrayLike, sigma_max: ArrayLike, cap: float = 99.0) -> Array:
    """SF = f_lim/σ_max (docs/static_method.md, §1 fatigue and safety factors); a fibre that is not in tension gets ``cap`` (the check cannot govern)."""
    f_lim = np.asarray(f_lim, dtype=float)
    s = np.asarray(sigma_max, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        sf = np.where(s > 0, f_lim / np.where(s > 0, s, 1.0), cap)
    return np.minimum(sf, cap)
