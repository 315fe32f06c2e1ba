"""Eurocode 2 (EN 1992-1-1:2004) clause functions used by the reinforced-concrete panel model.

Pure functions named after the code's symbols.  Every function takes and returns SI units (Pa, m,
N) unless its docstring says otherwise; the code's own empirical formulas are written in MPa and
mm, so the conversion happens inside.  By the code's convention times are in days and the
relative humidity ``RH`` in percent.  Array inputs broadcast (NumPy) where that makes sense.

Clauses: 3.1.2 (3.23) flexural tensile strength; 3.1.4 and Annex B creep and shrinkage; 7.1 and
7.3.2 minimum reinforcement; 7.3.4 crack width (7.8–7.14); 6.8.4 and 6.8.6 reinforcement fatigue.
The effective modulus and the modular ratio follow the paper (Aggestam et al. 2022, Eqs. 9–10),
which in turn follow EC2 7.4.3 (Eq. 7.20).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.units import MPa
from slabtrack.units import mm as MM

CementClass = Literal["S", "N", "R"]

#: Recommended crack-width limit for the prefabricated panel, m (paper §5.3; EN 16432-2 refers to EC2 7.3.1).
W_MAX_PANEL = 0.3e-3

#: EC2 7.3.4 (3) coefficients: k1 high-bond bars, k2 bending (1.0 pure tension), k3, k4 (recommended values).
K1_HIGH_BOND = 0.8
K1_PLAIN = 1.6
K2_BENDING = 0.5
K2_TENSION = 1.0
K3 = 3.4
K4 = 0.425

# Annex B coefficients that depend on the cement class (B.9 and B.11).
_ALPHA_CEMENT = {"S": -1.0, "N": 0.0, "R": 1.0}
_ALPHA_DS = {"S": (3.0, 0.13), "N": (4.0, 0.12), "R": (6.0, 0.11)}


def _cement(cement_class: str) -> str:
    key = str(cement_class).strip().upper()
    if key not in _ALPHA_CEMENT:
        raise ValueError(f"cement class must be S, N or R, got {cement_class!r}")
    return key


# --------------------------------------------------------------------------------------------------
# 3.1.2: flexural tensile strength
# --------------------------------------------------------------------------------------------------


def f_ctm_fl(f_ctm: ArrayLike, h: ArrayLike) -> np.ndarray | float:
    """Mean flexural tensile strength, EC2 Eq. (3.23) = paper Eq. (24).

    f_ctm,fl = max{(1.6 − h/1000) f_ctm; f_ctm}, h the total member depth (here in m, so the factor
    is 1.6 − h).  Pa in, Pa out."""
    f = np.asarray(f_ctm, dtype=float)
    return np.maximum((1.6 - np.asarray(h, dtype=float)) * f, f)


# --------------------------------------------------------------------------------------------------
# Annex B: creep
# --------------------------------------------------------------------------------------------------


def h_0(A_c: ArrayLike, u: ArrayLike) -> np.ndarray | float:
    """Notional size h0 = 2 A_c / u, EC2 Eq. (B.6); units follow the inputs (m² and m give m)."""
    return 2.0 * np.asarray(A_c, dtype=float) / np.asarray(u, dtype=float)


def alpha_1(f_cm: float) -> float:
    """(35/f_cm)^0.7, EC2 Eq. (B.8c); f_cm in Pa."""
    return (35.0 / (f_cm / MPa)) ** 0.7


def alpha_2(f_cm: float) -> float:
    """(35/f_cm)^0.2, EC2 Eq. (B.8c); f_cm in Pa."""
    return (35.0 / (f_cm / MPa)) ** 0.2


def alpha_3(f_cm: float) -> float:
    """(35/f_cm)^0.5, EC2 Eq. (B.8c); f_cm in Pa."""
    return (35.0 / (f_cm / MPa)) ** 0.5


def phi_RH(h_0: ArrayLike, f_cm: float, RH: float) -> np.ndarray | float:
    """Relative-humidity factor φ_RH, EC2 Eqs. (B.3a) (f_cm ≤ 35 MPa) and (B.3b) (f_cm > 35 MPa).

    ``h_0`` in m (the formula uses mm), ``f_cm`` in Pa, ``RH`` in percent."""
    h0_mm = np.asarray(h_0, dtype=float) / MM
    term = (1.0 - RH / 100.0) / (0.1 * np.cbrt(h0_mm))
    if f_cm / MPa <= 35.0:
        return 1.0 + term
    return (1.0 + term * alpha_1(f_cm)) * alpha_2(f_cm)


def beta_fcm(f_cm: float) -> float:
    """β(f_cm) = 16.8/√f_cm, EC2 Eq. (B.4); f_cm in Pa."""
    return 16.8 / np.sqrt(f_cm / MPa)


def beta_t0(t0: ArrayLike) -> np.ndarray | float:
    """β(t0) = 1/(0.1 + t0^0.20), EC2 Eq. (B.5); t0 in days (already corrected by B.9 if needed)."""
    return 1.0 / (0.1 + np.asarray(t0, dtype=float) ** 0.2)


def t0_adjusted(t0: float, cement_class: CementClass = "N") -> float:
    """Age at loading corrected for the cement type, EC2 Eq. (B.9):
    t0 = t0,T (9/(2 + t0,T^1.2) + 1)^α ≥ 0.5 d, α = −1 (S), 0 (N), 1 (R).  Days."""
    a = _ALPHA_CEMENT[_cement(cement_class)]
    return max(t0 * (9.0 / (2.0 + t0**1.2) + 1.0) ** a, 0.5)


def beta_H(h_0: ArrayLike, f_cm: float, RH: float) -> np.ndarray | float:
    """β_H, EC2 Eqs. (B.8a) (f_cm ≤ 35 MPa) and (B.8b); h_0 in m, result in days."""
    h0_mm = np.asarray(h_0, dtype=float) / MM
    base = 1.5 * (1.0 + (0.012 * RH) ** 18) * h0_mm
    if f_cm / MPa <= 35.0:
        return np.minimum(base + 250.0, 1500.0)
    a3 = alpha_3(f_cm)
    return np.minimum(base + 250.0 * a3, 1500.0 * a3)


def beta_c(t: float | None, t0: float, beta_H: ArrayLike) -> np.ndarray | float:
    """Development of creep with time, β_c(t, t0) = ((t − t0)/(β_H + t − t0))^0.3, EC2 Eq. (B.7).

    ``t = None`` means t → ∞ (β_c = 1).  Times in days."""
    if t is None:
        return np.ones_like(np.asarray(beta_H, dtype=float))
    dt = max(float(t) - float(t0), 0.0)
    return (dt / (np.asarray(beta_H, dtype=float) + dt)) ** 0.3


def phi_0(h_0: ArrayLike, f_cm: float, RH: float, t0: float, cement_class: CementClass = "N") -> np.ndarray | float:
    """Notional creep coefficient φ0 = φ_RH β(f_cm) β(t0), EC2 Eq. (B.2), with t0 corrected for the
    cement class by Eq. (B.9).  ``h_0`` in m, ``f_cm`` in Pa, ``RH`` in %, ``t0`` in days."""
    return phi_RH(h_0, f_cm, RH) * beta_fcm(f_cm) * beta_t0(t0_adjusted(t0, cement_class))


def phi(
    h_0: ArrayLike,
    f_cm: float,
    RH: float,
    t0: float,
    t: float | None = None,
    cement_class: CementClass = "N",
) -> np.ndarray | float:
    """Creep coefficient φ(t, t0) = φ0 β_c(t, t0), EC2 Eq. (B.1); ``t = None`` gives the final value
    φ(∞, t0) used in paper Eq. (9).

    The cement-class correction (B.9) is applied to the t0 of β(t0) only; β_c uses the actual
    loading age, as EC2 B.1 (2) prescribes the adjusted age for Eq. (B.5)."""
    phi0 = phi_0(h_0, f_cm, RH, t0, cement_class)
    return phi0 * beta_c(t, t0, beta_H(h_0, f_cm, RH))


# --------------------------------------------------------------------------------------------------
# 3.1.4 and Annex B: shrinkage
# --------------------------------------------------------------------------------------------------


def beta_RH(RH: float) -> float:
    """β_RH = 1.55 [1 − (RH/RH0)³], RH0 = 100 %, EC2 Eq. (B.12)."""
    return 1.55 * (1.0 - (RH / 100.0) ** 3)


def eps_cd_0(f_cm: float, RH: float, cement_class: CementClass = "N") -> float:
    """Basic drying shrinkage ε_cd,0 = 0.85 [(220 + 110 α_ds1) exp(−α_ds2 f_cm/f_cm0)] 10⁻⁶ β_RH,
    EC2 Eq. (B.11), f_cm0 = 10 MPa.  ``f_cm`` in Pa."""
    a1, a2 = _ALPHA_DS[_cement(cement_class)]
    return 0.85 * (220.0 + 110.0 * a1) * np.exp(-a2 * (f_cm / MPa) / 10.0) * 1e-6 * beta_RH(RH)


def k_h(h_0: ArrayLike) -> np.ndarray | float:
    """Coefficient k_h of EC2 Table 3.3 (h0 = 100, 200, 300, ≥ 500 mm → 1.0, 0.85, 0.75, 0.70), linearly
    interpolated and held constant outside the table.  ``h_0`` in m."""
    return np.interp(np.asarray(h_0, dtype=float) / MM, [100.0, 200.0, 300.0, 500.0], [1.0, 0.85, 0.75, 0.70])


def beta_ds(t: float | None, t_s: float, h_0: ArrayLike) -> np.ndarray | float:
    """β_ds(t, t_s) = (t − t_s)/((t − t_s) + 0.04 √h0³), EC2 Eq. (3.10), h0 in mm inside; ``t = None``
    is t → ∞ (β_ds = 1).  Days; ``h_0`` in m."""
    h0_mm = np.asarray(h_0, dtype=float) / MM
    if t is None:
        return np.ones_like(h0_mm)
    dt = max(float(t) - float(t_s), 0.0)
    return dt / (dt + 0.04 * h0_mm**1.5)


def eps_cd(beta_ds: ArrayLike, k_h: ArrayLike, eps_cd_0: float) -> np.ndarray | float:
    """Drying shrinkage ε_cd(t) = β_ds(t, t_s) k_h ε_cd,0, EC2 Eq. (3.9)."""
    return np.asarray(beta_ds, dtype=float) * np.asarray(k_h, dtype=float) * eps_cd_0


def eps_ca_inf(f_ck: float) -> float:
    """Final autogenous shrinkage ε_ca(∞) = 2.5 (f_ck − 10) 10⁻⁶, EC2 Eq. (3.12); ``f_ck`` in Pa."""
    return 2.5 * (f_ck / MPa - 10.0) * 1e-6


def beta_as(t: float | None) -> float:
    """β_as(t) = 1 − exp(−0.2 t^0.5), EC2 Eq. (3.13); ``t = None`` is t → ∞ (β_as = 1).  Days."""
    if t is None:
        return 1.0
    return float(1.0 - np.exp(-0.2 * float(t) ** 0.5))


def eps_ca(beta_as: float, eps_ca_inf: float) -> float:
    """Autogenous shrinkage ε_ca(t) = β_as(t) ε_ca(∞), EC2 Eq. (3.11)."""
    return beta_as * eps_ca_inf


def eps_cs(eps_cd: ArrayLike, eps_ca: ArrayLike) -> np.ndarray | float:
    """Total shrinkage ε_cs = ε_cd + ε_ca, EC2 Eq. (3.8) (positive number = contraction)."""
    return np.asarray(eps_cd, dtype=float) + np.asarray(eps_ca, dtype=float)


# --------------------------------------------------------------------------------------------------
# Effective modulus (paper Eqs. 9–10; EC2 7.4.3 Eq. 7.20)
# --------------------------------------------------------------------------------------------------


def E_c_eff(E_c: ArrayLike, phi_inf: ArrayLike = 0.0) -> np.ndarray | float:
    """Effective modulus E_c,eff = E_c/(1 + φ(∞, t0)), paper Eq. (9) = EC2 Eq. (7.20); φ = 0 gives the
    short-term value E_c.  Pa."""
    return np.asarray(E_c, dtype=float) / (1.0 + np.asarray(phi_inf, dtype=float))


def modular_ratio(E_s: ArrayLike, E_c_eff: ArrayLike) -> np.ndarray | float:
    """Effective modular ratio β = E_s/E_c,eff, paper Eq. (10) (α_e of EC2 7.3.4 when E_c,eff = E_cm)."""
    return np.asarray(E_s, dtype=float) / np.asarray(E_c_eff, dtype=float)


# --------------------------------------------------------------------------------------------------
# 7.3.4: crack width
# --------------------------------------------------------------------------------------------------


def k_t(load_duration: Literal["short", "long"]) -> float:
    """Load-duration factor of EC2 Eq. (7.9): 0.6 short-term, 0.4 long-term loading."""
    if load_duration == "short":
        return 0.6
    if load_duration == "long":
        return 0.4
    raise ValueError(f"load_duration must be 'short' or 'long', got {load_duration!r}")


def h_c_ef(h: ArrayLike, d: ArrayLike, x: ArrayLike) -> np.ndarray | float:
    """Effective tension depth h_c,ef = min[2.5 (h − d), (h − x)/3, h/2], EC2 7.3.2 (3) / Fig. 7.1
    (= t_1,eff of paper Eq. 17).  m."""
    h = np.asarray(h, dtype=float)
    return np.minimum(np.minimum(2.5 * (h - np.asarray(d, dtype=float)), (h - np.asarray(x, dtype=float)) / 3.0), h / 2.0)


def rho_p_eff(A_s: ArrayLike, A_c_eff: ArrayLike) -> np.ndarray | float:
    """ρ_p,eff = A_s/A_c,eff, EC2 Eq. (7.10) without prestressing (paper: A_s/(s A_t)).  Per unit
    width: steel area per metre over h_c,ef."""
    return np.asarray(A_s, dtype=float) / np.asarray(A_c_eff, dtype=float)


def eps_sm_minus_eps_cm(
    sigma_s: ArrayLike,
    alpha_e: ArrayLike,
    rho_p_eff: ArrayLike,
    k_t: float,
    f_ct_eff: ArrayLike,
    E_s: ArrayLike,
) -> np.ndarray | float:
    """Mean strain difference ε_sm − ε_cm, EC2 Eq. (7.9) = paper Eq. (16):

        max{[σ_s − k_t f_ct,eff/ρ_p,eff (1 + α_e ρ_p,eff)] / E_s ;  0.6 σ_s/E_s}.

    The strain difference is divided by the steel modulus E_s as in EC2 Eq. (7.9).  The paper
    prints E_c in both denominators of its Eq. (16); that is a typesetting slip (it would make the
    strain 7–20 times too large).  Pass ``E_s = E_c`` to reproduce the literal print for comparison.
    Tension positive; a compressive σ_s gives 0 (no crack opening).  Pa in, strain out."""
    s = np.asarray(sigma_s, dtype=float)
    rho = np.asarray(rho_p_eff, dtype=float)
    full = (s - k_t * np.asarray(f_ct_eff, dtype=float) / rho * (1.0 + np.asarray(alpha_e, dtype=float) * rho)) / E_s
    return np.maximum(np.maximum(full, 0.6 * s / E_s), 0.0)


def s_r_max_bonded(
    c: ArrayLike,
    phi: ArrayLike,
    rho_p_eff: ArrayLike,
    k1: float = K1_HIGH_BOND,
    k2: float = K2_BENDING,
    k3: float = K3,
    k4: float = K4,
) -> np.ndarray | float:
    """Maximum crack spacing s_r,max = k3 c + k1 k2 k4 φ/ρ_p,eff, EC2 Eq. (7.11) = paper Eq. (19).
    ``c`` cover to the longitudinal bars and ``phi`` bar diameter in m; result in m."""
    return k3 * np.asarray(c, dtype=float) + k1 * k2 * k4 * np.asarray(phi, dtype=float) / np.asarray(rho_p_eff, dtype=float)


def s_r_max_wide(h: ArrayLike, x: ArrayLike) -> np.ndarray | float:
    """Maximum crack spacing for widely spaced bars, s_r,max = 1.3 (h − x), EC2 Eq. (7.14).  m."""
    return 1.3 * (np.asarray(h, dtype=float) - np.asarray(x, dtype=float))


def wide_spacing_threshold(c: ArrayLike, phi: ArrayLike) -> np.ndarray | float:
    """Spacing 5 (c + φ/2) above which EC2 7.3.4 (3) uses Eq. (7.14) instead of (7.11).  m."""
    return 5.0 * (np.asarray(c, dtype=float) + np.asarray(phi, dtype=float) / 2.0)


def w_k(s_r_max: ArrayLike, eps_sm_minus_eps_cm: ArrayLike) -> np.ndarray | float:
    """Crack width w_k = s_r,max (ε_sm − ε_cm), EC2 Eq. (7.8) = paper Eq. (18).  m."""
    return np.asarray(s_r_max, dtype=float) * np.asarray(eps_sm_minus_eps_cm, dtype=float)


# --------------------------------------------------------------------------------------------------
# 7.3.2: minimum reinforcement
# --------------------------------------------------------------------------------------------------


def k_size(h: float) -> float:
    """Coefficient k of EC2 Eq. (7.1) for non-uniform self-equilibrating stresses: 1.0 for h ≤ 0.3 m,
    0.65 for h ≥ 0.8 m, linear in between.  ``h`` in m (web depth or flange width)."""
    return float(np.interp(h, [0.3, 0.8], [1.0, 0.65]))


def k_c_bending_rectangular(sigma_c: float = 0.0, h: float = 0.19, f_ct_eff: float = 2.6e6, k1: float = 1.5) -> float:
    """k_c for a rectangular section in bending (with axial stress σ_c, compression positive), EC2
    Eq. (7.2): k_c = 0.4 [1 − σ_c/(k1 (h/h*) f_ct,eff)] ≤ 1, h* = min(h, 1 m).  Pure bending gives 0.4."""
    h_star = min(h, 1.0)
    kc = 0.4 * (1.0 - sigma_c / (k1 * (h / h_star) * f_ct_eff))
    return float(min(max(kc, 0.0), 1.0))


def A_s_min(k_c: float, k: float, f_ct_eff: ArrayLike, A_ct: ArrayLike, sigma_s: ArrayLike) -> np.ndarray | float:
    """Minimum reinforcement in the tensile zone, A_s,min σ_s = k_c k f_ct,eff A_ct, EC2 Eq. (7.1).

    Consistent units (Pa and m² per metre give m² per metre)."""
    return k_c * k * np.asarray(f_ct_eff, dtype=float) * np.asarray(A_ct, dtype=float) / np.asarray(sigma_s, dtype=float)


# --------------------------------------------------------------------------------------------------
# 6.8: reinforcement fatigue (option; the paper uses an SWT check, see slabtrack.rc.fatigue)
# --------------------------------------------------------------------------------------------------

#: EC2 Table 6.3N, straight and bent bars: N* = 10⁶, k1 = 5, k2 = 9, Δσ_Rsk(N*) = 162.5 MPa.
N_STAR = 1.0e6
K1_SN = 5.0
K2_SN = 9.0
DELTA_SIGMA_RSK_STRAIGHT = 162.5 * MPa
#: Partial factors for fatigue (EC2 2.4.2.3 recommended values; 2.4.2.4 Table 2.1N).
GAMMA_F_FAT = 1.0
GAMMA_S_FAT = 1.15
#: EC2 6.8.6 (1): simplified check, stress range of unwelded bars ≤ k1 = 70 MPa (recommended).
DELTA_SIGMA_SIMPLIFIED = 70.0 * MPa


def delta_sigma_Rsk(
    N: ArrayLike,
    delta_sigma_Rsk_star: float = DELTA_SIGMA_RSK_STRAIGHT,
    N_star: float = N_STAR,
    k1: float = K1_SN,
    k2: float = K2_SN,
) -> np.ndarray | float:
    """Characteristic fatigue resistance of reinforcing steel at N cycles, EC2 Fig. 6.30 / Table 6.3N:
    Δσ_Rsk(N) = Δσ_Rsk(N*) (N*/N)^(1/k), k = k1 for N < N*, k2 for N ≥ N*.  Pa."""
    n = np.asarray(N, dtype=float)
    k = np.where(n < N_star, k1, k2)
    return delta_sigma_Rsk_star * (N_star / n) ** (1.0 / k)


def fatigue_limit_6_8_4(
    delta_sigma_Rsk_star: float = DELTA_SIGMA_RSK_STRAIGHT,
    gamma_s_fat: float = GAMMA_S_FAT,
) -> float:
    """Right-hand side of EC2 Eq. (6.71), γ_F,fat Δσ_S,equ(N*) ≤ Δσ_Rsk(N*)/γ_s,fat: the design fatigue
    resistance Δσ_Rsk(N*)/γ_s,fat (141.3 MPa for straight bars).  Pa."""
    return delta_sigma_Rsk_star / gamma_s_fat
