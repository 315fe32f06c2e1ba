"""Clause-level tests of slabtrack.codes.en16432 against closed forms, docs/verification.md [derived] values and
independent implementations built here (discrete-spring rail FE, matrix exponential, infinite-beam solution)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from slabtrack.codes import en16432 as en
from slabtrack.codes.co2 import concrete_co2_per_m
from slabtrack.config import load_config
from slabtrack.config.materials import DEFAULT_MATERIALS, EC2_CONCRETE_CLASSES
from slabtrack.static.chain import StaticChain

EI_R, A, KP = 6.4e6, 0.65, 34e6
SEATS = np.arange(-8, 9) * A


def rel(a, b):
    return abs(a - b) / abs(b)


# ------------------------------------------------------------------------------------- rail (S15-S19)
def test_S15_rail_characteristic_length():
    """docs/verification.md S15 (closed form): L_r = 0.83641 m, 1e-5."""
    assert rel(en.rail_characteristic_length(EI_R, A, KP), 0.83641) < 1e-5


@pytest.mark.parametrize(
    "Q, expected",
    [
        (127.50e3, (49.54, 32.21, 10.64, 0.169, 127.77)),  # S16, g = 10
        (125.08e3, (48.60, 31.60, 10.44, 0.166, None)),  # S17, g = 9.81
    ],
)
def test_S16_S17_zimmermann_seat_loads(Q, expected):
    """docs/verification.md S16/S17 (closed form): seat loads of a wheel above a seat, 1e-3 (published to 4 digits)."""
    L_r = en.rail_characteristic_length(EI_R, A, KP)
    F = en.rail_seat_loads([Q], [0.0], SEATS, L_r, A) / 1e3
    F0, F1, F2, F3 = F[8], F[9], F[10], F[11]
    assert rel(F[8] * 1e3 / Q, 0.38857) < 1e-4
    for got, exp in zip((F0, F1, F2, F3), expected[:4], strict=True):
        assert abs(got - exp) <= max(1e-3 * exp, 6e-4)
    assert F[7] == pytest.approx(F1) and F[5] == pytest.approx(F3)  # symmetry
    if expected[4] is not None:
        # Σ over all seats (the far seats carry small negative loads of the smeared solution)
        F_all = en.rail_seat_loads([Q], [0.0], np.arange(-40, 41) * A, L_r, A) / 1e3
        assert abs(F_all.sum() - expected[4]) <= 1e-3 * expected[4]


def test_S18_rail_moment_and_deflection():
    """docs/verification.md S18 (closed form): Q L_r/4 = 26.66 kNm and deflection 1.457 mm for Q = 127.5 kN."""
    L_r = en.rail_characteristic_length(EI_R, A, KP)
    M = en.rail_moment([127.5e3], [0.0], [0.0], L_r)[0]
    w = en.rail_deflection([127.5e3], [0.0], [0.0], L_r, A, KP)[0]
    assert rel(M / 1e3, 26.66) < 1e-3
    assert rel(w * 1e3, 1.457) < 1e-3


def _discrete_rail_fe(Q: float, wheel_x: float, n_bays: int = 60, per_bay: int = 4) -> np.ndarray:
    """Independent reference: Euler-Bernoulli rail (Hermite elements) on discrete springs at the seats,
    rigid base, free ends far away; returns the spring forces.  Cubic Hermite elements are exact for nodal
    point loads, so the only approximation is the finite length (60 bays each side)."""
    L = A / per_bay
    x = np.arange(-n_bays * per_bay, n_bays * per_bay + 1) * L
    n = x.size
    K = np.zeros((2 * n, 2 * n))
    ke = EI_R / L**3 * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2], [-12, -6 * L, 12, -6 * L],
         [6 * L, 2 * L**2, -6 * L, 4 * L**2]]
    )
    for e in range(n - 1):
        d = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        K[np.ix_(d, d)] += ke
    seat_nodes = np.arange(0, n, per_bay)
    K[2 * seat_nodes, 2 * seat_nodes] += KP
    f = np.zeros(2 * n)
    f[2 * int(np.argmin(np.abs(x - wheel_x)))] = Q
    u = np.linalg.solve(K, f)
    return KP * u[2 * seat_nodes]


def test_S19_discrete_spring_rail_fe():
    """docs/verification.md S19 (derived; independent FE built here): 49.37 kN above a seat, 43.88 kN at mid-span,
    1e-3; the smeared Zimmermann value (49.54 kN) lies within 0.5 % of the discrete one."""
    above = _discrete_rail_fe(127.5e3, 0.0)
    mid = _discrete_rail_fe(127.5e3, A / 2)
    assert rel(above.max() / 1e3, 49.37) < 1e-3
    assert rel(mid.max() / 1e3, 43.88) < 1e-3
    assert above.sum() == pytest.approx(127.5e3, rel=1e-9)  # equilibrium
    L_r = en.rail_characteristic_length(EI_R, A, KP)
    zim = en.rail_seat_loads([127.5e3], [0.0], SEATS, L_r, A).max()
    assert rel(zim, above.max()) < 5e-3


# ---------------------------------------------------------------------------- composite section (S20-S22)
DIAG = {  # docs/verification.md S20, S22 (derived): class, t1, t2 -> z_na, EI_c (MN m2), L_s, M+, M-, sb2, sb1, st1
    "C25/30": (0.19, 0.26, 0.2138, 688.2, 1.713, 65.11, -22.59, 0.637, -0.138, 0.244, 368.0, 0.381),
    "C40/50": (0.18, 0.15, 0.1565, 303.4, 1.396, 46.76, -17.21, 0.849, 0.035, 0.347, 154.7, 0.460),
    "C50/60": (0.18, 0.09, 0.1286, 175.5, 1.217, 37.04, -13.44, 1.012, 0.303, 0.404, 94.1, 0.482),
}


def _diag_chain(cls, E2=None):
    over = {"static": {"load": {"g": 10.0}, "strength": {"use_formula_modulus": True}}}
    cfg = load_config(None, over)
    ch = StaticChain(cfg.static, cfg.materials, cls, 17000.0)
    return ch, ch.E1 if E2 is None else E2


@pytest.mark.parametrize("cls", list(DIAG))
def test_S20_S21_composite_beam_diagnostic_mode(cls):
    """docs/verification.md S20 (derived, 0.5 %) and S21 (σ_b2/f_ctm, 1e-3 abs): E1 = E2 = EC2 formula modulus,
    Q_dyn = 127.5 kN, one wheelset on both rails, k = 100 MN/m³, widths 2.6/3.2 m."""
    t1, t2, z_ref, EI_ref, Ls_ref, Mp_ref, Mm_ref, sb2_ref, sb1_ref, st1_ref, *_ = DIAG[cls]
    ch, E = _diag_chain(cls)
    assert ch.loads.Q_dyn == pytest.approx(127.5e3)
    z = en.composite_neutral_axis(E, 2.6, t1, E, 3.2, t2)
    EI = en.composite_bending_stiffness(E, 2.6, t1, E, 3.2, t2)
    Ls = en.beam_characteristic_length(EI, 100e6, 3.2)
    Mp, Mm = ch.beam_moments(np.array([Ls]))
    assert rel(z, z_ref) < 5e-3
    assert rel(EI / 1e6, EI_ref) < 5e-3
    assert rel(Ls, Ls_ref) < 5e-3
    assert rel(Mp[0] / 1e3, Mp_ref) < 5e-3
    assert rel(Mm[0] / 1e3, Mm_ref) < 5e-3
    sb2 = en.fibre_stress(Mp[0], z, 0.0, E, EI) / 1e6
    sb1 = en.fibre_stress(Mp[0], z, t2, E, EI) / 1e6
    st1 = en.fibre_stress(Mm[0], z, t1 + t2, E, EI) / 1e6
    assert rel(sb2, sb2_ref) < 5e-3
    assert abs(sb1 - sb1_ref) < 5e-3 * max(abs(sb1_ref), 0.2)
    assert rel(st1, st1_ref) < 5e-3
    fctm = 0.3 * (EC2_CONCRETE_CLASSES[cls].f_ck / 1e6) ** (2 / 3)
    ratio_ref = {"C25/30": 0.2482, "C40/50": 0.2420, "C50/60": 0.2485}[cls]
    assert abs(sb2 / fctm - ratio_ref) < 1e-3


@pytest.mark.parametrize("cls", list(DIAG))
def test_S22_composite_beam_fixed_roadbed(cls):
    """docs/verification.md S22 (derived, 0.5 %): E2 = 10 GPa, otherwise S20."""
    t1, t2, *_, EI_ref, sb2_ref = DIAG[cls]
    ch, E1 = _diag_chain(cls)
    E2 = 10e9
    z = en.composite_neutral_axis(E1, 2.6, t1, E2, 3.2, t2)
    EI = en.composite_bending_stiffness(E1, 2.6, t1, E2, 3.2, t2)
    Mp, _ = ch.beam_moments(np.array([en.beam_characteristic_length(EI, 100e6, 3.2)]))
    assert rel(EI / 1e6, EI_ref) < 5e-3
    assert rel(en.fibre_stress(Mp[0], z, 0.0, E2, EI) / 1e6, sb2_ref) < 5e-3


def test_single_layer_section_is_the_rectangle():
    """Closed form: with t2 = 0 the composite reduces to E w t³/12 about mid-depth."""
    assert en.composite_bending_stiffness(31e9, 2.6, 0.2, 10e9, 3.2, 0.0) == pytest.approx(31e9 * 2.6 * 0.2**3 / 12)
    assert en.composite_neutral_axis(31e9, 2.6, 0.2, 10e9, 3.2, 0.0) == pytest.approx(0.1)


@settings(max_examples=40, deadline=None)
@given(t1=st.floats(0.05, 0.5), t2=st.floats(0.0, 0.8), dt=st.floats(1e-3, 0.2))
def test_property_composite_stiffness_grows_with_each_layer(t1, t2, dt):
    """Mechanics (parallel-axis theorem): adding material to either layer never lowers EI_c."""
    EI = en.composite_bending_stiffness(31e9, 2.6, t1, 10e9, 3.2, t2)
    assert en.composite_bending_stiffness(31e9, 2.6, t1, 10e9, 3.2, t2 + dt) >= EI * (1 - 1e-12)
    assert en.composite_bending_stiffness(31e9, 2.6, t1 + dt, 10e9, 3.2, t2) >= EI * (1 - 1e-12)


# ------------------------------------------------------------------------------------------- CO2 (S5, S23)
def test_S5_eq1_at_table5_dimensions():
    """docs/verification.md S5 (derived, 1e-3): Eq. 1 gives 137.7, 147.2, 150.5 kg/m."""
    for c, t1, t2, exp in (("C25/30", 0.19, 0.26, 137.7), ("C40/50", 0.18, 0.15, 147.2), ("C50/60", 0.18, 0.09, 150.5)):
        f = concrete_co2_per_m(0.678, EC2_CONCRETE_CLASSES[c].cement_content, 2.6, t1, 72.0, 3.2, t2)
        assert abs(f - exp) < 1e-3 * exp + 0.05


def test_S1_S2_S3_S4_S23_constants_and_weights():
    """docs/verification.md S1-S4 (paper) and S23 (derived, 1e-3): c_i w1 / (c_r w2) = 3.27, 4.40, 4.85."""
    cfg = load_config()
    assert [EC2_CONCRETE_CLASSES[c].cement_content for c in ("C25/30", "C40/50", "C50/60")] == [290, 390, 430]
    assert DEFAULT_MATERIALS.roadbed.cement_content == 72.0 and DEFAULT_MATERIALS.alpha_c == 0.678
    assert cfg.static.load.daf == 1.5
    from slabtrack.static.optimise import W_LOWER

    assert W_LOWER == (2.6, 3.2)
    for c, exp in (("C25/30", 3.27), ("C40/50", 4.40), ("C50/60", 4.85)):
        assert abs(EC2_CONCRETE_CLASSES[c].cement_content * 2.6 / (72 * 3.2) - exp) < 1e-3 * exp + 5e-3


@settings(max_examples=40, deadline=None)
@given(t1=st.floats(0.0, 0.6), t2=st.floats(0.0, 1.0), a=st.floats(0.0, 0.3), b=st.floats(0.0, 0.3))
def test_property_co2_linear_in_thicknesses(t1, t2, a, b):
    """Eq. 1 is linear: f(t1 + a, t2 + b) = f(t1, t2) + α (c1 w1 a + c_r w2 b)."""
    f = lambda x, y: concrete_co2_per_m(0.678, 290.0, 2.6, x, 72.0, 3.2, y)  # noqa: E731
    assert f(t1 + a, t2 + b) == pytest.approx(f(t1, t2) + 0.678 * (290 * 2.6 * a + 72 * 3.2 * b), abs=1e-9)


# ------------------------------------------------------------------------------------- slab and lateral
def test_westergaard_interior_matches_published_form():
    """Westergaard (1926) interior stress in its published form for ν = 0.15 (e.g. Huang, Pavement Analysis
    and Design, Eq. 4.x): σ = 0.316 P/h² [4 log10(ℓ/b) + 1.069]; ours σ = 6 m/h²."""
    P, h, ell, b = 50e3, 0.2, 0.7, 0.1
    ours = 6 * en.westergaard_interior_moment(P, ell, b, 0.15) / h**2
    book = 0.316 * P / h**2 * (4 * np.log10(ell / b) + 1.069)
    assert rel(ours, book) < 2e-3  # the book coefficients are rounded to 3-4 digits


def test_kelvin_plate_moments_far_field_decay_and_invariant():
    """Closed form: M_r + M_t = (1 + ν) P ker(ρ)/(2π) and the moments vanish far from the load."""
    from scipy import special

    P, ell, nu = 1e4, 0.8, 0.15
    mx, my = en.plate_point_load_moments(P, 0.3, 0.4, ell, nu)
    assert mx + my == pytest.approx((1 + nu) * P * special.ker(0.5 / ell) / (2 * np.pi), rel=1e-12)
    fx, fy = en.plate_point_load_moments(P, 20.0, 0.0, ell, nu)
    assert abs(fx) < 1e-6 * P and abs(fy) < 1e-6 * P


@pytest.mark.parametrize("L", [0.1, 0.7, 1.6])
def test_winkler_transfer_matrix_equals_matrix_exponential(L):
    """Independent reference: expm of the ODE matrix of EI w'''' + k w = 0 in the state (w, w', EI w'', EI w''')."""
    EI, k = 2.5e6, 6.5e7
    beta = (k / (4 * EI)) ** 0.25
    Aode = np.array([[0, 1, 0, 0], [0, 0, 1 / EI, 0], [0, 0, 0, 1], [-k, 0, 0, 0]], dtype=float)
    np.testing.assert_allclose(en.winkler_transfer_matrix(beta, EI, L), expm(Aode * L), rtol=1e-9, atol=1e-12)


def test_lateral_beam_long_limit_is_the_infinite_beam():
    """Closed form (Hetényi): on a very long uniform beam the moment under one of two loads P at spacing s is
    P/(4β) [1 + μ(β s)], and at the centre between them P/(2β) μ(β s/2)."""
    P, k, EI, s = 48e3, 1e8, 3e7, 1.5
    beta = (k / (4 * EI)) ** 0.25
    M_load, M_c = en.lateral_beam_moments(np.array(P), np.array(k), np.array(EI), np.array(EI), s / 2, 15.0, 30.0)
    assert rel(float(M_load), P / (4 * beta) * (1 + en.zimmermann_mu(beta * s))) < 1e-6
    assert rel(float(M_c), P / (2 * beta) * en.zimmermann_mu(beta * s / 2)) < 1e-6


def test_bradbury_limits():
    """Bradbury (1938): C → 0 for a short slab and C → 1 for a long one; the maximum exceeds 1 (≈ 1.08)."""
    assert en.bradbury_coefficient(0.05) < 1e-3
    assert en.bradbury_coefficient(40.0) == pytest.approx(1.0)
    lam = np.linspace(0.1, 8, 400)
    assert 1.03 < en.bradbury_coefficient(lam).max() < 1.12


def test_goodman_rule_and_safety_factor():
    """Fatigue rule (docs/static_method.md, §1 fatigue and safety factors): f_lim = 0.5 f at σ_min = 0, slope 0.45, capped at 0.9 f; SF = f_lim/σ_max."""
    assert en.goodman_fatigue_limit(2.0, 0.0) == pytest.approx(1.0)
    assert en.goodman_fatigue_limit(2.0, 1.0) == pytest.approx(1.45)
    assert en.goodman_fatigue_limit(2.0, 3.0) == pytest.approx(1.8)
    assert en.safety_factor(1.0, 0.5) == pytest.approx(2.0)
    assert en.safety_factor(1.0, -0.5) == 99.0


def test_size_effect_strength():
    """EN 1992-1-1 Eq. 3.23: f_ctm,fl = max((1.6 − h) f_ctm, f_ctm)."""
    assert en.size_effect_flexural_strength(2.6, 0.19) == pytest.approx(1.41 * 2.6)
    assert en.size_effect_flexural_strength(2.6, 0.8) == pytest.approx(2.6)


def _lateral_fe(P, k, EI_in, EI_out, half_s, half_w1, half_w2, n_el=1600):
    """Independent reference: free-free Hermite beam elements on Winkler springs (consistent foundation
    matrix), stiffness EI_in for |y| ≤ w1/2 and EI_out beyond, loads P at ±s/2 (nodes placed there)."""
    y = np.unique(np.round(np.concatenate([np.linspace(-half_w2, half_w2, n_el + 1),
                                           [-half_s, half_s, -half_w1, half_w1]]), 12))
    n = y.size
    K = np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        L = y[e + 1] - y[e]
        EI = EI_in if abs(0.5 * (y[e] + y[e + 1])) <= half_w1 else EI_out
        kb = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                   [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
        kf = k * L / 420 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                     [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
        d = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        K[np.ix_(d, d)] += kb + kf
    f = np.zeros(2 * n)
    for yl in (-half_s, half_s):
        f[2 * int(np.argmin(np.abs(y - yl)))] = P
    u = np.linalg.solve(K, f)

    def moment_at(yp):  # sagging moment −EI w'' at the start of the element right of node yp
        e = int(np.argmin(np.abs(y - yp)))
        L = y[e + 1] - y[e]
        EI = EI_in if abs(0.5 * (y[e] + y[e + 1])) <= half_w1 else EI_out
        w1, t1, w2, t2 = u[2 * e:2 * e + 4]
        curv = (-6 * w1 - 4 * L * t1 + 6 * w2 - 2 * L * t2) / L**2
        return -EI * curv

    return moment_at(half_s), moment_at(0.0)


def test_lateral_beam_matches_independent_fe():
    """Lateral model (docs/static_method.md, §1 lateral model): the exact transfer-matrix solution (composite over w1, roadbed alone outside,
    free ends) against an independent Hermite-element beam built here (1600+ elements), 1 %."""
    P, k = 48.6e3 / 1.5, 100e6
    EI_in, EI_out = 120e6 / 1.0, 10e9 * 0.15**3 / 12
    M_load, M_c = en.lateral_beam_moments(np.array(P), np.array(k), np.array(EI_in), np.array(EI_out), 0.75, 1.3, 1.6)
    fe_load, fe_c = _lateral_fe(P, k, EI_in, EI_out, 0.75, 1.3, 1.6)
    assert rel(float(M_load), fe_load) < 1e-2
    assert abs(float(M_c) - fe_c) < 1e-2 * abs(fe_load)
