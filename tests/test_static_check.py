"""The vectorised chain and DesignCheck: consistency with clause functions, vectorisation, switches,
single-layer and no-bond variants, and mechanical properties (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slabtrack.codes import en16432 as en
from slabtrack.config import load_config
from slabtrack.config.design import SlabTrackDesign
from slabtrack.errors import SlabtrackInputError
from slabtrack.static import chain as chain_mod
from slabtrack.static.chain import CHECK_NAMES, StaticChain
from slabtrack.static.check import check_design

CFG = load_config()


@pytest.fixture(scope="module")
def c25():
    return StaticChain(CFG.static, CFG.materials, "C25/30", 17000.0)


def test_design_check_fields_and_pass_rule():
    """Paper §2.1: pass iff every SF ≥ 1; limiting = the smallest SF; CO2 = Eq. 1."""
    r = check_design(CFG)
    assert set(r.safety_factors) == set(CHECK_NAMES)
    assert r.limiting == min(r.safety_factors, key=r.safety_factors.get)
    assert r.passed == all(v >= 1 for v in r.safety_factors.values())
    assert r.co2_kg_per_m == pytest.approx(0.678 * (290 * 2.6 * 0.19 + 72 * 3.2 * 0.26))
    thin = check_design(CFG, SlabTrackDesign(t1=0.10, t2=0.05))
    assert not thin.passed and thin.safety_factors[thin.limiting] < 1


def test_grid_equals_pointwise(c25):
    """Vectorisation: one grid call equals scalar calls point by point (tabulated moments included)."""
    t1 = np.linspace(0.08, 0.35, 9)
    t2 = np.linspace(0.0, 0.5, 11)
    G1, G2 = np.meshgrid(t1, t2, indexing="ij")
    grid = c25.evaluate(G1, G2)
    for i, j in [(0, 0), (3, 4), (8, 10), (5, 1)]:
        pt = c25.evaluate(t1[i], t2[j])
        for n in CHECK_NAMES:
            assert grid[f"sf_{n}"][i, j] == pytest.approx(float(pt[f"sf_{n}"]), rel=1e-6)


def test_tabulated_beam_moments_match_direct(c25):
    """The log-L_s table of M+/M− agrees with the direct fine-x evaluation (which itself matches S20)."""
    L = np.geomspace(0.3, 10, 37)
    Mp, Mm = c25.beam_moments(L)
    P_key, x_key, scale = c25._beam_key
    Dp, Dm = chain_mod._beam_extremes(np.asarray(P_key) * scale, np.asarray(x_key), L)
    np.testing.assert_allclose(Mp, Dp, rtol=1e-4)
    np.testing.assert_allclose(Mm, Dm, rtol=1e-4)


def test_wheelset_sagging_moment_is_the_closed_form(c25):
    """Closed form: M+ at the central seat = L_s/4 Σ P_j μ(|x_j|/L_s)."""
    L = 1.5
    ld = c25.loads
    expected = L / 4 * np.sum(2 * ld.seat_loads * en.zimmermann_mu(np.abs(ld.seat_x) / L))
    assert c25.beam_moments(np.array([L]))[0][0] == pytest.approx(expected, rel=1e-6)


def test_single_layer_variant():
    """Paper §2.2: single layer (t2 = 0): no roadbed checks, the section is the panel rectangle."""
    r = check_design(CFG, SlabTrackDesign(t1=0.30, t2=0.0))
    assert r.safety_factors["roadbed_bottom_longitudinal"] == 99.0
    assert r.extra["EI_c_Nm2"] == pytest.approx(CFG.materials.concrete_class("C25/30").E_cm * 2.6 * 0.3**3 / 12)


def test_no_bond_stiffness_is_the_sum():
    """No bond (docs/static_method.md, §1 composite section): EI = E1 I1 + E2 I2 and each layer bends about its own centroid."""
    cfg = load_config(None, {"static": {"bond": "none"}})
    r = check_design(cfg)
    E1 = cfg.materials.concrete_class("C25/30").E_cm
    assert r.extra["EI_c_Nm2"] == pytest.approx(E1 * 2.6 * 0.19**3 / 12 + 10e9 * 3.2 * 0.26**3 / 12)
    assert r.safety_factors["panel_bottom_longitudinal"] < check_design(CFG).safety_factors["panel_bottom_longitudinal"]


def test_temperature_switch_off_removes_temperature_stress():
    cfg = load_config(None, {"static": {"temperature": {"acts_on": "none"}}})
    r = check_design(cfg)
    assert all(v == 0 for v in r.temperature_stress_Pa.values())
    assert r.strength_limit_Pa["panel_bottom_longitudinal"] == pytest.approx(0.5 * 2.6e6)


def test_restrained_temperature_stress_closed_form():
    """Restrained plate with ΔT = g t1 over the panel: σ = E α ΔT / (2 (1 − ν))."""
    cfg = load_config(None, {"static": {"temperature": {"model": "restrained", "load": "gradient"}}})
    r = check_design(cfg)
    E1 = cfg.materials.concrete_class("C25/30").E_cm
    exp = E1 * 1e-5 * 90 * 0.19 / (2 * (1 - 0.15))
    assert r.temperature_stress_Pa["panel_bottom_longitudinal"] == pytest.approx(exp, rel=1e-9)
    assert r.temperature_stress_Pa["panel_top_longitudinal"] == pytest.approx(exp / 2, rel=1e-9)


def test_bradbury_temperature_difference_closed_form():
    """Temperature (docs/static_method.md, §1 temperature; Bradbury) with the default EN 1991-1-5-style ΔT = 15 K over the panel and the composite
    radius of relative stiffness: σ = E α ΔT/2 (C_x + ν C_y)/(1 − ν²)."""
    r = check_design(CFG)
    E1 = CFG.materials.concrete_class("C25/30").E_cm
    EI_u = en.composite_bending_stiffness(E1, 1.0, 0.19, 10e9, 1.0, 0.26)
    ell = (EI_u / (1 - 0.15**2) / 100e6) ** 0.25
    Cx = en.bradbury_coefficient(5.2 / (np.sqrt(8) * ell))
    Cy = en.bradbury_coefficient(2.6 / (np.sqrt(8) * ell))
    exp = E1 * 1e-5 * 15 / 2 * (Cx + 0.15 * Cy) / (1 - 0.15**2)
    assert r.temperature_stress_Pa["panel_bottom_longitudinal"] == pytest.approx(exp, rel=1e-9)


def test_unknown_class_and_bad_axle_load_raise():
    with pytest.raises(SlabtrackInputError) as e:
        StaticChain(CFG.static, CFG.materials, "C99/99", 17000.0)
    assert e.value.field == "panel_class"
    with pytest.raises(SlabtrackInputError) as e:
        check_design(CFG, axle_load_kg=0.0)
    assert e.value.field == "axle_load"


def test_higher_axle_load_lowers_every_traffic_sf(c25):
    """Linearity: traffic stresses scale with the axle load, so no SF rises with it."""
    heavy = StaticChain(CFG.static, CFG.materials, "C25/30", 25000.0)
    a, b = c25.evaluate(0.19, 0.26), heavy.evaluate(0.19, 0.26)
    assert b["sigma_roadbed_bottom_longitudinal"] == pytest.approx(a["sigma_roadbed_bottom_longitudinal"] * 25 / 17)
    for n in CHECK_NAMES[:6]:
        assert b[f"sf_{n}"] <= a[f"sf_{n}"] + 1e-12


@settings(max_examples=30, deadline=None)
@given(t1=st.floats(0.08, 0.45), f=st.floats(1.0, 3.0), dt=st.floats(0.005, 0.3))
def test_property_roadbed_bottom_stress_non_increasing_in_t2(c25, t1, f, dt):
    """Mechanics: once the roadbed is not a thin skin (t2 ≥ t1/2; for thinner roadbeds the lever arm z_na
    grows faster than EI_c, see docs/static_method.md), thickening it never raises the traffic stress at its
    bottom (beam, slab and lateral models)."""
    t2 = f * t1 / 2
    a, b = c25.evaluate(t1, t2), c25.evaluate(t1, t2 + dt)
    for n in ("roadbed_bottom_longitudinal", "roadbed_bottom_lateral"):
        assert float(b[f"sigma_{n}"]) <= float(a[f"sigma_{n}"]) * (1 + 1e-9)


@settings(max_examples=30, deadline=None)
@given(t1=st.floats(0.08, 0.45), t2=st.floats(0.005, 0.6), dt=st.floats(0.005, 0.2))
def test_property_soil_relief_with_either_layer(c25, t1, t2, dt):
    """Mechanics: a stiffer composite spreads the load further, L_s = (4 EI/(k w))^(1/4) grows with t1 and t2
    (for t2 > 0: going from the single layer on w1 to two layers on the wider w2 shortens L_s)."""
    base = float(c25.evaluate(t1, t2)["L_s"])
    assert float(c25.evaluate(t1, t2 + dt)["L_s"]) >= base * (1 - 1e-12)
    assert float(c25.evaluate(t1 + dt, t2)["L_s"]) >= base * (1 - 1e-12)
