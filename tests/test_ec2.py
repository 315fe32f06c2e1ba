"""EC2 clause functions (slabtrack.codes.ec2).

References: rc_model.md T4 (= structuralcodes' own ec2_2004 test values), T9 (paper Eq. 24 / 3.67 MPa),
R3 (EC2 Eq. B.11), R27 (EC2 Eq. 7.1 closed form), and an independent cross-check against the fib
``structuralcodes`` package (test-only dependency, MPa/mm units) over grids of inputs.
"""

import itertools
import math

import numpy as np
import pytest
from structuralcodes.codes import ec2_2004 as sc

from slabtrack.codes import ec2

MPa = 1e6
T_LONG = 18263.0  # 50 years, the evaluation age of the T4 vectors


# --- creep and shrinkage: T4 / R10 / R11 --------------------------------------------------------


@pytest.mark.parametrize(
    "h0_mm, fcm, RH, cement, t0, expected",
    [(138.5, 43, 50, "R", 7, 2.5671), (136.5, 38, 55, "N", 7, 3.0827), (136.5, 28, 55, "N", 7, 3.7480)],
)
def test_creep_T4(h0_mm, fcm, RH, cement, t0, expected):
    """RC case T4 / docs/verification.md R10 (structuralcodes test values), tolerance 1e-4."""
    got = ec2.phi(h0_mm * 1e-3, fcm * MPa, RH, t0, T_LONG, cement)
    assert got == pytest.approx(expected, abs=1e-4)


@pytest.mark.parametrize(
    "h0_mm, fcm, RH, cement, expected",
    [(138.5, 43, 50, "R", 6.560211e-4), (600, 43, 50, "N", 3.704814e-4), (136.8, 38, 55, "N", 4.825589e-4)],
)
def test_shrinkage_T4(h0_mm, fcm, RH, cement, expected):
    """RC case T4 / docs/verification.md R11: ε_cs at t = 18 263 d, t_s = 28 d, f_ck = f_cm − 8; tolerance 1e-6 relative."""
    h0 = h0_mm * 1e-3
    eps_cd = ec2.eps_cd(ec2.beta_ds(T_LONG, 28, h0), ec2.k_h(h0), ec2.eps_cd_0(fcm * MPa, RH, cement))
    eps_ca = ec2.eps_ca(ec2.beta_as(T_LONG), ec2.eps_ca_inf((fcm - 8) * MPa))
    assert float(ec2.eps_cs(eps_cd, eps_ca)) == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("cement", ["S", "N", "R"])
def test_creep_matches_structuralcodes(cement):
    """Independent cross-check: φ(t, t0) against structuralcodes.ec2_2004 (B.1–B.9) over h0, f_cm, RH, t0."""
    for h0_mm, fcm, RH, t0 in itertools.product([50, 100, 250, 331.5, 800], [28, 33, 48, 58], [50, 80], [3, 28, 90]):
        _creep_case(h0_mm, fcm, RH, float(t0), cement)


def _creep_case(h0_mm, fcm, RH, t0, cement):
    t0a = sc.t0_adj(t0, sc.alpha_cement(cement))
    phi0 = sc.phi_0(sc.phi_RH(h0_mm, fcm, RH, sc.alpha_1(fcm), sc.alpha_2(fcm)), sc.beta_fcm(fcm), sc.beta_t0(t0a))
    bc = sc.beta_c(t0, T_LONG, sc.beta_H(h0_mm, fcm, RH, sc.alpha_3(fcm)))
    assert ec2.phi(h0_mm * 1e-3, fcm * MPa, RH, t0, T_LONG, cement) == pytest.approx(sc.phi(phi0, bc), rel=1e-10)
    # final value: β_c → 1
    assert ec2.phi(h0_mm * 1e-3, fcm * MPa, RH, t0, None, cement) == pytest.approx(phi0, rel=1e-10)


@pytest.mark.parametrize("RH", [40, 60, 80, 95])
def test_shrinkage_matches_structuralcodes(RH):
    """Independent cross-check: ε_cd,0 (B.11), k_h (Table 3.3), β_ds (3.10), ε_ca (3.11–3.13) and ε_cs (3.8)."""
    for h0_mm, fcm in itertools.product([80, 100, 150, 300, 331.5, 500, 700], [28, 33, 48, 58]):
        _shrinkage_case(h0_mm, fcm, RH)


def _shrinkage_case(h0_mm, fcm, RH):
    for cement in ("S", "N", "R"):
        ref0 = sc.eps_cd_0(sc.alpha_ds1(cement), sc.alpha_ds2(cement), fcm, sc.beta_RH(RH))
        assert ec2.eps_cd_0(fcm * MPa, RH, cement) == pytest.approx(ref0, rel=1e-12)
    h0 = h0_mm * 1e-3
    assert ec2.k_h(h0) == pytest.approx(sc.k_h(h0_mm), rel=1e-12)
    for t in (60.0, 365.0, T_LONG):
        assert ec2.beta_ds(t, 7.0, h0) == pytest.approx(sc.beta_ds(t, 7.0, h0_mm), rel=1e-12)
        assert ec2.beta_as(t) == pytest.approx(sc.beta_as(t), rel=1e-12)
    ref = sc.eps_cs(
        sc.eps_cd(sc.beta_ds(T_LONG, 28, h0_mm), sc.k_h(h0_mm), sc.eps_cd_0(4, 0.12, fcm, sc.beta_RH(RH))),
        sc.eps_ca(sc.beta_as(T_LONG), sc.eps_ca_inf(fcm - 8)),
    )
    eps = ec2.eps_cs(
        ec2.eps_cd(ec2.beta_ds(T_LONG, 28, h0), ec2.k_h(h0), ec2.eps_cd_0(fcm * MPa, RH, "N")),
        ec2.eps_ca(ec2.beta_as(T_LONG), ec2.eps_ca_inf((fcm - 8) * MPa)),
    )
    assert float(eps) == pytest.approx(ref, rel=1e-12)


def test_eps_cd0_R3():
    """docs/verification.md R3: EC2 Eq. B.11 at RH 80 %, cement N gives 2.856/2.385/2.116e-4 (10⁻³), within 2 % of
    the paper's Table 3 values 2.9/2.4/2.1e-4."""
    for fcm, derived, table3 in ((33, 2.856e-4, 2.9e-4), (48, 2.385e-4, 2.4e-4), (58, 2.116e-4, 2.1e-4)):
        got = ec2.eps_cd_0(fcm * MPa, 80.0, "N")
        assert got == pytest.approx(derived, rel=1e-3)
        assert got == pytest.approx(table3, rel=0.02)


def test_creep_R4_shrinkage_R5():
    """docs/verification.md R4/R5: φ(∞, 28) = 1.8413/1.3736/1.1747 and ε_cs,∞ = 2.5271/2.5403/2.5665e-4 at
    h0 = 2A_c/u = 331.5/316.2/316.2 mm, RH 80 %, cement N, ε_cd,0 from paper Table 3; tolerance 1e-3."""
    cases = [(0.19, 33, 25, 2.9e-4, 1.8413, 2.5271e-4), (0.18, 48, 40, 2.4e-4, 1.3736, 2.5403e-4), (0.18, 58, 50, 2.1e-4, 1.1747, 2.5665e-4)]
    for t1, fcm, fck, e0, phi_ref, eps_ref in cases:
        h0 = float(ec2.h_0(2.6 * t1, 2.6 + 2 * t1))
        assert ec2.phi(h0, fcm * MPa, 80.0, 28.0) == pytest.approx(phi_ref, rel=1e-3)
        eps = ec2.eps_cs(ec2.eps_cd(1.0, ec2.k_h(h0), e0), ec2.eps_ca(1.0, ec2.eps_ca_inf(fck * MPa)))
        assert float(eps) == pytest.approx(eps_ref, rel=1e-3)


def test_effective_modulus_and_modular_ratio():
    """Paper Eqs. 9–10 with T5 inputs: E_c,eff = 10 910.7 MPa, β = 6.7742 (short) and 19.2472 (long)."""
    E = ec2.E_c_eff(31e9, 1.8413)
    assert E == pytest.approx(10910.7e6, rel=1e-4)
    assert ec2.modular_ratio(210e9, 31e9) == pytest.approx(6.7742, rel=1e-4)
    assert ec2.modular_ratio(210e9, E) == pytest.approx(19.2472, rel=1e-4)
    assert ec2.E_c_eff(31e9) == 31e9


# --- f_ctm,fl: T9 -----------------------------------------------------------------------------


def test_flexural_tensile_strength_T9():
    """RC case T9 (paper Eq. 24, paper value 3.67 MPa for C25/30 at 0.19 m): 3.666, 3.90 MPa, f_ctm at ≥ 0.6 m."""
    assert ec2.f_ctm_fl(2.6e6, 0.19) == pytest.approx(3.666e6, rel=1e-6)
    assert round(float(ec2.f_ctm_fl(2.6e6, 0.19)) / 1e6, 2) == 3.67
    assert ec2.f_ctm_fl(2.6e6, 0.10) == pytest.approx(3.90e6, rel=1e-6)
    assert ec2.f_ctm_fl(2.6e6, 0.6) == pytest.approx(2.6e6)
    assert ec2.f_ctm_fl(2.6e6, 1.2) == pytest.approx(2.6e6)


# --- crack width clause functions: cross-check with structuralcodes ------------------------------


def test_strain_difference_matches_structuralcodes():
    """EC2 Eq. 7.9 (E_s in the denominator) against structuralcodes.eps_sm_eps_cm (MPa), both branches."""
    for sigma_s, rho, kt, ae in itertools.product([20.0, 113.41, 250.0, 400.0], [0.005, 0.0333, 0.0555], [0.4, 0.6], [6.09, 19.25]):
        ref = sc.eps_sm_eps_cm(sigma_s, ae, rho, kt, 2.9, 200000.0)
        assert ec2.eps_sm_minus_eps_cm(sigma_s * MPa, ae, rho, kt, 2.9 * MPa, 200e9) == pytest.approx(ref, rel=1e-12)


def test_crack_spacing_and_width_match_structuralcodes():
    """EC2 Eqs. 7.8, 7.11, 7.14, h_c,ef and ρ_p,eff against structuralcodes (mm in, mm out)."""
    for c, phi, h, d, x in ((30, 20, 250, 210, 61.54), (20, 20, 190, 160, 68.69), (45, 12, 300, 249, 80.0)):
        hce = sc.hc_eff(h, d, x)
        assert ec2.h_c_ef(h * 1e-3, d * 1e-3, x * 1e-3) == pytest.approx(hce * 1e-3, rel=1e-12)
        rho = sc.rho_p_eff(math.pi * phi**2 / 4 * 1000 / 150, 0.0, 0.0, hce * 1000)
        assert ec2.rho_p_eff(math.pi * (phi * 1e-3) ** 2 / 4 / 0.150, hce * 1e-3) == pytest.approx(rho, rel=1e-12)
        sr = sc.sr_max_close(c, phi, rho, sc.k1("bond"), sc.k2(0.0))
        assert ec2.s_r_max_bonded(c * 1e-3, phi * 1e-3, rho) == pytest.approx(sr * 1e-3, rel=1e-12)
        assert ec2.s_r_max_wide(h * 1e-3, x * 1e-3) == pytest.approx(sc.sr_max_far(h, x) * 1e-3, rel=1e-12)
        assert ec2.wide_spacing_threshold(c * 1e-3, phi * 1e-3) == pytest.approx(sc.w_spacing(c, phi) * 1e-3, rel=1e-12)
        assert ec2.w_k(sr * 1e-3, 3.5e-4) == pytest.approx(sc.wk(sr, 3.5e-4) * 1e-3, rel=1e-12)
    assert (ec2.K1_HIGH_BOND, ec2.K2_BENDING, ec2.K3, ec2.K4) == (sc.k1("bond"), sc.k2(0.0), sc.k3(), sc.k4())
    assert ec2.k_t("short") == sc.kt("short") and ec2.k_t("long") == sc.kt("long")


def test_paper_typo_denominator_gives_larger_strain():
    """rc_model §6: dividing by E_c (paper's printed Eq. 16) makes the strain E_s/E_c ≈ 6.8 times larger."""
    a = ec2.eps_sm_minus_eps_cm(130e6, 19.25, 0.0555, 0.4, 2.6e6, 210e9)
    b = ec2.eps_sm_minus_eps_cm(130e6, 19.25, 0.0555, 0.4, 2.6e6, 31e9)
    assert b / a == pytest.approx(210 / 31, rel=1e-12)


def test_crack_width_limit_R28():
    """docs/verification.md R28: 0.3 mm for the prefabricated panel."""
    assert ec2.W_MAX_PANEL == 0.3e-3


# --- minimum steel EC2 7.1 -------------------------------------------------------------------


def test_minimum_steel_R27():
    """docs/verification.md R27 (EC2 Eq. 7.1 closed form): C25/30, h 190, k_c 0.4, k 1, σ_s 500 → 197.6 mm²/m;
    cross-checked with structuralcodes.As_min."""
    kc = ec2.k_c_bending_rectangular(0.0, 0.19, 2.6e6)
    k = ec2.k_size(0.19)
    assert (kc, k) == (0.4, 1.0)
    got = ec2.A_s_min(kc, k, 2.6e6, 0.19 / 2 * 1.0, 500e6)
    assert got * 1e6 == pytest.approx(197.6, rel=1e-3)
    assert got * 1e6 == pytest.approx(sc.As_min(95000.0, 500.0, 2.6, 1.0, 0.4), rel=1e-12)
    assert ec2.k_size(0.8) == pytest.approx(0.65) and ec2.k_size(0.55) == pytest.approx(0.825)


# --- fatigue EC2 6.8 -------------------------------------------------------------------------


def test_rebar_fatigue_sn_curve():
    """EC2 Table 6.3N straight bars: Δσ_Rsk(10⁶) = 162.5 MPa, slopes k1 = 5 below and k2 = 9 above N*;
    6.8.4 design resistance 162.5/1.15 = 141.3 MPa."""
    assert ec2.delta_sigma_Rsk(1e6) == pytest.approx(162.5e6)
    assert ec2.delta_sigma_Rsk(1e5) == pytest.approx(162.5e6 * 10 ** (1 / 5))
    assert ec2.delta_sigma_Rsk(1e8) == pytest.approx(162.5e6 * 100 ** (-1 / 9))
    assert ec2.fatigue_limit_6_8_4() == pytest.approx(141.30e6, rel=1e-4)
    assert ec2.DELTA_SIGMA_SIMPLIFIED == 70e6


def test_bad_cement_class():
    with pytest.raises(ValueError):
        ec2.eps_cd_0(33e6, 80, "X")
    assert np.isfinite(ec2.phi(0.2, 33e6, 80, 28, None, "s"))
