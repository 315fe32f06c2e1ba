"""Panel section model (slabtrack.rc.section): State I/II properties, stresses, stiffness.

References: Warner, Foster & Kilpatrick, Reinforced Concrete Basics (2007) Ex. 3.1 and 3.2 (rc_model
T1/T2, docs/verification.md R6–R8; book values at 1 %, closed forms at 1e-3); RC case T5 (R12–R14, R18, R19,
derived by hand from Eqs. 11–15); paper Table 9 percentages (R15–R17); rc_model §9 (R32); and a
cross-check of the panel closed forms against the general transformed-section solver.
"""

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.rc import equivalent_panel, panel_materials, section_stiffness
from slabtrack.rc.check import evaluate
from slabtrack.rc.parametric import table9
from slabtrack.rc.section import (
    PanelGeometry,
    panel_stresses,
    section_properties,
    shrinkage_force,
    state2_properties,
    transformed_section,
)

N_T1 = 200 / 30.1


# --- T1/T2 textbook sections --------------------------------------------------------------------


def test_T1_cracked_rectangle():
    """R6: b 300, D 450, d 390, A_s 1350, E_c 30.1, E_s 200 GPa, M 100 kNm (mm, N)."""
    s = transformed_section(450, 300, [(1350, 390)], N_T1, cracked=True)
    assert s.x == pytest.approx(125.72, rel=1e-3)
    assert s.I == pytest.approx(825.2e6, rel=1e-3)
    sc, ss = -s.concrete_stress(100e6, 0.0), s.steel_stress(100e6, 390, N_T1)
    assert sc == pytest.approx(15.23, rel=1e-3)
    assert ss == pytest.approx(212.8, rel=1e-3)
    # book values (rounded), 1 %
    assert (s.x, s.I, sc, ss) == pytest.approx((125, 821e6, 15.3, 213), rel=0.01)


def test_T1_uncracked_rectangle():
    """R7: uncracked transformed section I = 2.474e9 mm⁴, centroid 233.8 mm below the top."""
    s = transformed_section(450, 300, [(1350, 390)], N_T1, cracked=False)
    assert s.I == pytest.approx(2.474e9, rel=5e-4)
    assert s.x == pytest.approx(233.8, abs=0.05)


def test_T2_cracked_T_section():
    """R8: T-section with compression steel, M = 450 kNm: x 160.77, I 8.972e9, σ_c 8.06,
    σ_s 33.6 (compression) / 193.0 / 173.0 MPa; book x 160, I 8.9e9 (1 %)."""
    bars = [(2170, 60), (1860, 740), (1860, 680)]
    s = transformed_section(800, 300, bars, N_T1, cracked=True, b_flange=1000, h_flange=120)
    assert s.x == pytest.approx(160.77, rel=1e-3)
    assert s.I == pytest.approx(8.972e9, rel=1e-3)
    assert -s.concrete_stress(450e6, 0) == pytest.approx(8.06, rel=1e-3)
    got = [s.steel_stress(450e6, d, N_T1) for _, d in bars]
    assert got == pytest.approx([-33.6, 193.0, 173.0], rel=1e-3)
    assert s.x == pytest.approx(160, rel=0.01) and s.I == pytest.approx(8.9e9, rel=0.01)


# --- T5 panel chain ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper():
    cfg = load_config()
    return cfg, PanelGeometry.from_design(cfg.design), panel_materials(cfg)


def test_T5_materials(paper):
    """T5: h0 331.5 mm → φ 1.8413, ε_cs 2.5271e-4, E_c,eff 10 910.7 MPa, β 6.7742 / 19.2472; f_ctm,fl 3.666 MPa."""
    _, geom, mat = paper
    assert mat.h0 == pytest.approx(0.3315, rel=1e-3)
    assert mat.phi_creep == pytest.approx(1.8413, rel=1e-4)
    assert mat.eps_cs == pytest.approx(2.5271e-4, rel=1e-4)
    assert mat.E_c_eff("long") == pytest.approx(10910.7e6, rel=1e-4)
    assert (mat.beta("short"), mat.beta("long")) == pytest.approx((6.7742, 19.2472), rel=1e-4)
    assert mat.f_ctm_fl == pytest.approx(3.666e6, rel=1e-6)
    assert (float(geom.d1), float(geom.d2), float(geom.a_s)) == pytest.approx((0.030, 0.160, 2.2440e-3), rel=1e-4)


def test_T5_section_properties(paper):
    """R12–R14: State I A 215 914.5 mm²/m, I 6.81072e8 mm⁴/m; State II short x 52.058, A 80 216.8,
    I 2.30448e8; long x 68.692, A 152 829.6, I 5.29430e8 (tolerance 1e-4)."""
    _, geom, mat = paper
    p1 = section_properties(geom, mat.beta("short"), "I")
    assert (float(p1.A) * 1e6, float(p1.I) * 1e12) == pytest.approx((215914.5, 6.81072e8), rel=1e-4)
    ps = section_properties(geom, mat.beta("short"), "II")
    assert (float(ps.x) * 1e3, float(ps.A) * 1e6, float(ps.I) * 1e12) == pytest.approx((52.058, 80216.8, 2.30448e8), rel=1e-4)
    pl = section_properties(geom, mat.beta("long"), "II")
    assert (float(pl.x) * 1e3, float(pl.A) * 1e6, float(pl.I) * 1e12) == pytest.approx((68.692, 152829.6, 5.29430e8), rel=1e-4)


def test_T5_shrinkage_force_R18(paper):
    """R18: F_cs = 119 088 N/m per layer."""
    _, geom, mat = paper
    assert float(shrinkage_force(mat.E_s, mat.eps_cs, geom.a_s)) == pytest.approx(119088, rel=1e-4)


def test_T5_long_term_stresses_R19(paper):
    """R19: State II long term at M = 0/9.72/20/40 kNm/m: σ_c,top 0.746/−0.516/−1.850/−4.444,
    σ_s,bottom −2.275/29.990/64.114/130.503, σ_s,top −31.888/−45.561/−60.021/−88.154 MPa (1e-3)."""
    _, geom, mat = paper
    M = np.array([0.0, 9720.0, 20000.0, 40000.0])
    p = section_properties(geom, mat.beta("long"), "II")
    s = panel_stresses(geom, p, mat.E_s, mat.eps_cs, M)
    np.testing.assert_allclose(s.sigma_c_top / 1e6, [0.746, -0.516, -1.850, -4.444], rtol=1e-3)
    np.testing.assert_allclose(s.sigma_s_tension / 1e6, [-2.275, 29.990, 64.114, 130.503], rtol=1e-3)
    np.testing.assert_allclose(s.sigma_s_compression / 1e6, [-31.888, -45.561, -60.021, -88.154], rtol=1e-3)
    # sign symmetry: a hogging moment loads the top layer identically
    assert panel_stresses(geom, p, mat.E_s, mat.eps_cs, -9720.0).sigma_s_tension == pytest.approx(29.990e6, rel=1e-3)


def test_T5_variant_h0_equals_t1():
    """T5 variant h0 = t1: φ 1.9254, ε_cs 2.8835e-4, long-term x 69.125, I 5.41984e8,
    σ_s,bottom −2.625/63.831/130.287 MPa at M = 0/20/40 kNm/m."""
    cfg = load_config(None, {"rc": {"h0_rule": "thickness"}})
    geom, mat = PanelGeometry.from_design(cfg.design), panel_materials(cfg)
    assert (mat.phi_creep, mat.eps_cs) == pytest.approx((1.9254, 2.8835e-4), rel=1e-4)
    p = section_properties(geom, mat.beta("long"), "II")
    assert (float(p.x) * 1e3, float(p.I) * 1e12) == pytest.approx((69.125, 5.41984e8), rel=1e-4)
    s = panel_stresses(geom, p, mat.E_s, mat.eps_cs, np.array([0.0, 20e3, 40e3]))
    np.testing.assert_allclose(s.sigma_s_tension / 1e6, [-2.625, 63.831, 130.287], rtol=1e-3)


def test_state2_closed_form_matches_general_solver(paper):
    """Cross-check: Eq. 11–12 closed forms (vectorised) vs the general transformed-section root solver,
    over covers, diameters and spacings, including sections whose top bars are in tension."""
    _, _, mat = paper
    c = np.array([0.015, 0.02, 0.04, 0.06, 0.07])
    phi = np.array([0.008, 0.012, 0.02, 0.025])
    s = np.array([0.06, 0.14, 0.3])
    C, P, S = np.meshgrid(c, phi, s, indexing="ij")
    geom = PanelGeometry(0.19, C, P, S)
    for beta in (mat.beta("short"), mat.beta("long")):
        p = state2_properties(geom.d1, geom.d2, geom.a_s, beta)
        for idx in np.ndindex(C.shape):
            d1, d2, a = float(geom.d1[idx]), float(geom.d2[idx]), float(geom.a_s[idx])
            ref = transformed_section(0.19, 1.0, [(a, d1), (a, d2)], beta, cracked=True)
            assert float(p.x[idx]) == pytest.approx(ref.x, rel=1e-9)
            assert float(p.A[idx]) == pytest.approx(ref.A, rel=1e-9)
            assert float(p.I[idx]) == pytest.approx(ref.I, rel=1e-9)
            assert bool(p.top_in_tension[idx]) == (ref.x < d1)
    assert p.top_in_tension.any() and not p.top_in_tension.all()


def test_state1_matches_general_solver(paper):
    """Cross-check: State I closed form vs the general uncracked transformed section."""
    _, geom, mat = paper
    p = section_properties(geom, mat.beta("long"), "I")
    a = float(geom.a_s)
    ref = transformed_section(0.19, 1.0, [(a, 0.03), (a, 0.16)], mat.beta("long"), cracked=False)
    assert (float(p.x), float(p.A), float(p.I)) == pytest.approx((ref.x, ref.A, ref.I), rel=1e-12)


# --- Table 9 and stiffness -----------------------------------------------------------------------


def test_table9_ratios_R15_R16():
    """R15/R16 (paper Table 9): State II short / State I 33.9, 31.8, 30.7 % and long term 27.4, 26.6,
    26.1 %, tolerance ±0.15 points (reproduction target ±0.5 short, ±1 long)."""
    rows = {r.panel_class: r for r in table9(load_config())}
    for name, (short, long_) in {"C25/30": (33.9, 27.4), "C40/50": (31.8, 26.6), "C50/60": (30.7, 26.1)}.items():
        assert rows[name].ratio_short * 100 == pytest.approx(short, abs=0.15)
        assert rows[name].ratio_long * 100 == pytest.approx(long_, abs=0.15)


def test_stiffness_values_R12_R17():
    """R12–R14, R17: C25/30 EI_I 21.113, EI_II short 7.144 (paper 7.0), long 5.776 (paper 5.7) MN·m²/m."""
    s = section_stiffness(load_config())
    assert (s.EI_state1 / 1e6, s.EI_state2_short / 1e6, s.EI_state2_long / 1e6) == pytest.approx((21.113, 7.144, 5.776), rel=1e-4)
    assert s.EI_state2_short / 1e6 == pytest.approx(7.0, abs=0.15)
    assert s.EI_state2_long / 1e6 == pytest.approx(5.7, abs=0.15)


def test_table9_trend_similar_stiffness():
    """Paper §5.3: I_eff falls with class (thinner panel, smaller β), E rises, so EI is similar."""
    rows = table9(load_config())
    EI = np.array([r.EI_state2_short for r in rows])
    assert EI.max() / EI.min() < 1.15


def test_table9_alternatives_documented():
    """rc_model §10: E_s = 200 GPa gives 32.8/30.9/29.8 %, h0 = t1 gives 27.2/26.4/26.0 % long term
    (these alternatives are what rules them out; ±0.15 points)."""
    rows = table9(load_config(None, {"materials": {"steel": {"E_s": 200e9}}}))
    assert [r.ratio_short * 100 for r in rows] == pytest.approx([32.8, 30.9, 29.8], abs=0.15)
    rows = table9(load_config(None, {"rc": {"h0_rule": "thickness"}}))
    assert [r.ratio_long * 100 for r in rows] == pytest.approx([27.2, 26.4, 26.0], abs=0.15)


# --- equivalent panel R32 -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "panel_class, t1, short, long_",
    [("C25/30", 0.19, 0.1404, 0.1852), ("C40/50", 0.18, 0.1294, 0.1625), ("C50/60", 0.18, 0.1275, 0.1565)],
)
def test_equivalent_thickness_R32(panel_class, t1, short, long_):
    """R32: equivalent thickness short term (E_c kept) and long term (E_c,eff), tolerance 1e-3."""
    cfg = load_config(None, {"design": {"panel_class": panel_class, "t1": t1}})
    E_s, t_s = equivalent_panel(cfg, "cracked_short")
    E_l, t_l = equivalent_panel(cfg, "cracked_long")
    assert t_s == pytest.approx(short, rel=1e-3) and t_l == pytest.approx(long_, rel=1e-3)
    mat = panel_materials(cfg)
    assert E_s == mat.E_c and E_l == pytest.approx(mat.E_c_eff("long"))
    st = section_stiffness(cfg)
    assert E_s * t_s**3 / 12 == pytest.approx(st.EI_state2_short, rel=1e-12)
    assert equivalent_panel(cfg, "uncracked") == (mat.E_c, t1)


def test_equivalent_keep_mass_option():
    """[assumption] keep_mass scales the density so that ρ t stays ρ t1."""
    from slabtrack.rc import equivalent_panel_properties

    cfg = load_config(None, {"rc": {"equivalent_mass": "keep_mass"}})
    p = equivalent_panel_properties(cfg, "cracked_short")
    assert p.density * p.t == pytest.approx(2400 * 0.19)


# --- inputs -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"cover": 0.095}, "design.reinforcement.cover"),
        ({"spacing": 0.02}, "design.reinforcement.spacing"),
        ({"cover": 0.08, "bar_diameter": 0.04}, "design.reinforcement.bar_diameter"),
        ({"cover": -0.01}, "design.reinforcement.cover"),
    ],
)
def test_geometry_validation(kwargs, field):
    from slabtrack.errors import SlabtrackInputError

    args = {"t1": 0.19, "cover": 0.02, "bar_diameter": 0.02, "spacing": 0.14} | kwargs
    with pytest.raises(SlabtrackInputError) as info:
        PanelGeometry(**args).validate()
    assert info.value.field == field


def test_state_decision_auto(paper):
    """[assumption] State II when the State I fibre stress (M + shrinkage) reaches f_ctm,fl: at the paper's
    9.72 kNm/m the C25/30 panel stays uncracked (σ ≈ 2.46 MPa short term < 3.67 MPa); at 40 kNm/m it cracks."""
    cfg, geom, mat = paper
    r = evaluate(geom, mat, cfg.rc, np.array([9720.0, 40000.0]), "none", "short", "auto")
    assert r.cracked.tolist() == [False, True]
    # hand value from the T5 numbers: 2 F_cs/A_I + M (t1/2)/I_I
    expected = 2 * 119088 / 0.2159145 + 9720 * 0.095 / 6.81072e-4
    assert float(r.sigma_c1[0]) == pytest.approx(expected, rel=1e-3)


def test_invariants_over_random_geometry():
    """Physical invariants (closed-form facts, not reference numbers): 0 < x_II < d2, I_II < I_I, the State II
    first moment about x vanishes (Eq. 11), over random valid strips."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=60, deadline=None)
    @given(
        t1=st.floats(0.10, 0.40),
        c_frac=st.floats(0.05, 0.6),
        phi=st.floats(0.006, 0.032),
        s_fac=st.floats(1.5, 40.0),
        beta=st.floats(5.0, 25.0),
    )
    def check(t1, c_frac, phi, s_fac, beta):
        c = c_frac * (t1 / 2 - phi)
        if c <= 0:
            return
        g = PanelGeometry(t1, c, phi, s_fac * phi)
        p1 = section_properties(g, beta, "I")
        p2 = section_properties(g, beta, "II")
        x, d1, d2, a = float(p2.x), float(g.d1), float(g.d2), float(g.a_s)
        assert 0 < x < d2
        assert float(p2.I) < float(p1.I)
        n_top = beta if x < d1 else beta - 1
        assert x**2 / 2 + n_top * a * (x - d1) - beta * a * (d2 - x) == pytest.approx(0.0, abs=1e-12 * t1**2)

    check()
