"""Crack width of the panel (slabtrack.rc.crack, EC2 7.3.4 / paper Eqs. 16–19).

References: RC case T3 (public EC2 slab worked example, every step recomputed; docs/verification.md R9),
RC case T5 (R20, R21, derived by hand), EC2 7.3.4 (3) switch to Eq. 7.14.
"""

import numpy as np
import pytest

from slabtrack.codes import ec2
from slabtrack.config import load_config
from slabtrack.rc import panel_materials
from slabtrack.rc.check import evaluate
from slabtrack.rc.section import PanelGeometry, transformed_section


def test_T3_worked_example():
    """R9: C30/37 slab h 250, φ20/150 (2094 mm²/m), c 30, d 210, M 45 kNm/m, E_cm 32 837, E_s 200 GPa,
    f_ctm 2.90, k_t 0.4 → x 61.54, I_cr 358.8e6, σ_s 113.41, h_c,ef 62.82, ρ 0.033333, Δε 3.5773e-4,
    s_r,max 204.0 mm, w_k 0.0730 mm (tolerance 1e-3)."""
    n = 200000 / 32837
    assert n == pytest.approx(6.0907, rel=1e-4)
    s = transformed_section(250, 1000, [(2094, 210)], n, cracked=True)
    assert (s.x, s.I) == pytest.approx((61.54, 358.8e6), rel=1e-3)
    sigma = s.steel_stress(45e6, 210, n)
    assert sigma == pytest.approx(113.41, rel=1e-3)
    hce = ec2.h_c_ef(0.250, 0.210, s.x * 1e-3)
    assert hce * 1e3 == pytest.approx(62.82, rel=1e-3)
    rho = ec2.rho_p_eff(2094e-6, hce)
    assert rho == pytest.approx(0.033333, rel=1e-3)
    eps = ec2.eps_sm_minus_eps_cm(sigma * 1e6, n, rho, 0.4, 2.90e6, 200e9)
    assert eps == pytest.approx(3.5773e-4, rel=1e-3)
    assert 0.6 * sigma / 200000 == pytest.approx(3.402e-4, rel=1e-3)
    assert 0.150 <= ec2.wide_spacing_threshold(0.030, 0.020)  # Eq. 7.11 applies
    sr = ec2.s_r_max_bonded(0.030, 0.020, rho)
    assert sr * 1e3 == pytest.approx(204.0, rel=1e-3)
    assert ec2.w_k(sr, eps) * 1e3 == pytest.approx(0.0730, rel=1e-3)


@pytest.fixture(scope="module")
def paper():
    cfg = load_config()
    return cfg, PanelGeometry.from_design(cfg.design), panel_materials(cfg)


def test_T5_long_term_crack_width_R20(paper):
    """R20: M = 40 kNm/m, long term, k_t 0.4: t1,eff 40.436 mm, ρ 0.055495, s_r,max 129.27 mm,
    w_k 0.0565 mm (α_e = β) and 0.0645 mm (α_e = E_s/E_c)."""
    cfg, geom, mat = paper
    r = evaluate(geom, mat, cfg.rc, 40e3, "none", "long", "II")
    assert float(r.rho_p_eff) == pytest.approx(0.055495, rel=1e-3)
    assert float(r.s_r_max) * 1e3 == pytest.approx(129.27, rel=1e-3)
    assert float(r.w) * 1e3 == pytest.approx(0.0565, rel=1e-3)
    cfg2 = load_config(None, {"rc": {"alpha_e": "Es/Ecm"}})
    r2 = evaluate(geom, mat, cfg2.rc, 40e3, "none", "long", "II")
    assert float(r2.w) * 1e3 == pytest.approx(0.0645, rel=1e-3)
    assert float(ec2.h_c_ef(0.19, 0.16, float(r.x))) * 1e3 == pytest.approx(40.436, rel=1e-3)


def test_crack_width_at_paper_moment_R21(paper):
    """R21: M = 9.72 kNm/m: short term σ_s 30.339 MPa, ρ 0.048803, s_r,max 137.67 mm, w_k 0.0119 mm;
    long term w_k 0.0111 mm; both on the 0.6 σ_s/E_s floor."""
    cfg, geom, mat = paper
    s = evaluate(geom, mat, cfg.rc, 9720.0, "none", "short", "II")
    assert float(s.sigma_s_max) / 1e6 == pytest.approx(30.339, rel=1e-3)
    assert float(s.rho_p_eff) == pytest.approx(0.048803, rel=1e-3)
    assert float(s.s_r_max) * 1e3 == pytest.approx(137.67, rel=1e-3)
    # printed 0.0119 (rounding ±5e-5 mm); hand value from the printed ingredients 137.67 · 0.6 · 30.339/210 000
    assert float(s.w) * 1e3 == pytest.approx(0.0119, abs=5e-5)
    assert float(s.w) * 1e3 == pytest.approx(137.67 * 0.6 * 30.339 / 210000, rel=1e-3)
    assert float(s.w) == pytest.approx(float(s.s_r_max) * 0.6 * float(s.sigma_s_max) / 210e9, rel=1e-12)
    lt = evaluate(geom, mat, cfg.rc, 9720.0, "none", "long", "II")
    assert float(lt.w) * 1e3 == pytest.approx(0.0111, abs=5e-5)
    assert float(lt.w) * 1e3 == pytest.approx(129.27 * 0.6 * 29.990 / 210000, rel=1e-3)


def test_paper_literal_denominator_option(paper):
    """rc_model §6: the paper's printed E_c denominator (comparison option) multiplies w_k by E_s/E_c on
    the floor branch."""
    cfg, geom, mat = paper
    lit = load_config(None, {"rc": {"crack_strain_denominator": "Ec"}})
    a = evaluate(geom, mat, cfg.rc, 9720.0, "none", "long", "II")
    b = evaluate(geom, mat, lit.rc, 9720.0, "none", "long", "II")
    assert float(b.w) / float(a.w) == pytest.approx(210 / 31, rel=1e-9)


def test_wide_spacing_switch(paper):
    """EC2 7.3.4 (3): for s > 5 (c + φ/2) = 150 mm (c 20, φ 20) s_r,max = 1.3 (t1 − x); option off keeps Eq. 7.11."""
    cfg, _, mat = paper
    geom = PanelGeometry(0.19, 0.02, 0.02, np.array([0.145, 0.155]))
    r = evaluate(geom, mat, cfg.rc, 20e3, "none", "long", "II")
    assert float(r.s_r_max[1]) == pytest.approx(1.3 * (0.19 - float(r.x[1])), rel=1e-12)
    assert float(r.s_r_max[0]) < float(r.s_r_max[1])
    off = load_config(None, {"rc": {"wide_spacing_rule": False}})
    r2 = evaluate(geom, mat, off.rc, 20e3, "none", "long", "II")
    rho = float(r2.rho_p_eff[1])
    assert float(r2.s_r_max[1]) == pytest.approx(3.4 * 0.02 + 0.8 * 0.5 * 0.425 * 0.02 / rho, rel=1e-12)


def test_no_crack_in_state1_and_compression(paper):
    """State I: no crack width; a compressive steel stress never opens a crack."""
    cfg, geom, mat = paper
    r = evaluate(geom, mat, cfg.rc, 0.0, "none", "long", "II")
    assert float(r.sigma_s_max) < 0 and float(r.w) == 0.0
    r = evaluate(geom, mat, cfg.rc, 9720.0, "none", "long", "I")
    assert float(r.w) == 0.0
