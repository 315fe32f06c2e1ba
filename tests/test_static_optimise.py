"""CO2 optimisation (paper Eqs. 1-3): optimiser vs dense grid, widths, Table 5, Fig. 7 trends, S13, S14, S24,
and the diagnostic mode of docs/static_method.md (Q2)."""

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.static.chain import StaticChain
from slabtrack.static.check import active_checks
from slabtrack.static.feasibility import axle_load_study
from slabtrack.static.optimise import (
    best_design,
    min_feasible_t2,
    optimise_class,
    optimise_classes,
    width_penalty_check,
)

CFG = load_config()
TABLE5 = {"C25/30": (137.0, 0.19, 0.26), "C40/50": (147.0, 0.18, 0.15), "C50/60": (152.0, 0.18, 0.09)}


@pytest.fixture(scope="module")
def optima():
    return {d.concrete_class: d for d in optimise_classes(CFG, 17000.0)}


def test_optimiser_agrees_with_dense_grid(optima):
    """Independent check: brute force on a 0.25 cm (t1, t2) grid; the optimiser's CO2 must not exceed the grid
    optimum, and the grid optimum must lie within one grid cell's CO2 of it."""
    t1 = np.arange(0.05, 0.40 + 1e-9, 0.0025)
    t2 = np.arange(0.0, 0.60 + 1e-9, 0.0025)
    G1, G2 = np.meshgrid(t1, t2, indexing="ij")
    names = active_checks(CFG)
    for cls, opt in optima.items():
        ch = StaticChain(CFG.static, CFG.materials, cls, 17000.0)
        r = ch.evaluate(G1, G2)
        ok = np.min(np.stack([np.broadcast_to(r[f"sf_{n}"], G1.shape) for n in names]), axis=0) >= 1.0
        grid_best = np.min(np.where(ok, ch.co2(G1, G2), np.inf))
        cell = 0.678 * (ch.c1 * 2.6 + ch.c2 * 3.2) * 0.0025
        assert opt.co2_kg_per_m <= grid_best + 1e-6
        assert grid_best - opt.co2_kg_per_m <= cell
        assert min(opt.safety_factors.values()) >= 1.0 - 1e-9


def test_min_feasible_t2_is_the_boundary():
    """Bisection result: passes at t2*, fails 0.1 mm below (vectorised over t1)."""
    ch = StaticChain(CFG.static, CFG.materials, "C40/50", 17000.0)
    names = active_checks(CFG)
    t1 = np.array([0.18, 0.2, 0.25])
    t2 = min_feasible_t2(ch, names, t1, 2.6, 3.2, 1.2, tol=1e-6)
    for a, b in zip(t1, t2, strict=True):
        sf = lambda x, a=a: min(float(ch.evaluate(a, x)[f"sf_{n}"]) for n in names)  # noqa: E731
        assert sf(b) >= 1.0
        if b > 1e-3:
            assert sf(b - 1e-4) < 1.0


def test_widths_at_lower_bounds_Q7():
    """docs/static_method.md Q7 / docs/verification.md S9: wider panel or roadbed never lowers the optimum CO2 (C25/30, 17 t)."""
    res = width_penalty_check(CFG, "C25/30", 17000.0, increments=(0.3,))
    assert all(v >= res["base"] - 1e-9 for v in res.values())


def test_S10_c2530_lowest_and_eq3(optima):
    """Paper Table 5 / S10: C25/30 gives the lowest CO2; f_opt = min over classes (Eq. 3)."""
    assert best_design(list(optima.values())).concrete_class == "C25/30"
    assert all(abs(d.w1_m - 2.6) < 1e-12 and abs(d.w2_m - 3.2) < 1e-12 for d in optima.values())


# Table 5 (paper) with the reproduction targets of docs/verification.md: t1 ±1 cm, t2 ±2 cm, CO2 ±3 %.  The default rule set misses the
# roadbed thickness (and hence CO2) targets; the measured values are in the xfail reasons (strict, so a change
# that fixes one is noticed).  See docs/static_method.md §Q2.
_MISSES = {
    ("C25/30", "t2"): "measured t2 = 21.0 cm vs 26 ± 2 cm",
    ("C40/50", "t2"): "measured t2 = 17.1 cm vs 15 ± 2 cm",
    ("C50/60", "t2"): "measured t2 = 14.8 cm vs 9 ± 2 cm",
    ("C25/30", "co2"): "measured 124.8 kg/m vs 137 ± 3 % (-8.9 %)",
    ("C50/60", "co2"): "measured 159.6 kg/m vs 152 ± 3 % (+5.0 %)",
}


def _cases():
    for cls in TABLE5:
        for q in ("t1", "t2", "co2"):
            reason = _MISSES.get((cls, q))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            yield pytest.param(cls, q, marks=marks, id=f"{cls}-{q}")


@pytest.mark.parametrize("cls, quantity", list(_cases()))
def test_table5_reproduction(optima, cls, quantity):
    """Paper Table 5 (17 t) with the reproduction targets of docs/verification.md (t1 ±1 cm, t2 ±2 cm, CO2 ±3 %)."""
    co2, t1, t2 = TABLE5[cls]
    d = optima[cls]
    if quantity == "t1":
        assert abs(d.t1_m - t1) <= 0.01 + 1e-9
    elif quantity == "t2":
        assert abs(d.t2_m - t2) <= 0.02 + 1e-9
    else:
        assert abs(d.co2_kg_per_m / co2 - 1) <= 0.03


def test_fig7_trends_S11():
    """Paper Fig. 7 / S11 (qual.): over 15-30 t t1 varies ≤ 2 cm, t2 and CO2 rise, C25/30 stays lowest."""
    st = axle_load_study(CFG, (15000.0, 20000.0, 25000.0, 30000.0))
    tr = st.trends()
    for cls in st.classes:
        assert tr[cls]["t1_variation_cm"] <= 2.0
        assert tr[cls]["t2_non_decreasing"] and tr[cls]["co2_non_decreasing"]
        assert tr[cls]["t2_last_cm"] > tr[cls]["t2_first_cm"]
    assert set(tr["ranking"]["lowest_co2_class_per_load"]) == {"C25/30"}


def test_S13_pad_stiffness_sensitivity(optima):
    """Paper §5.1 / S13: optimum nearly unchanged (±1 cm) for pad stiffness 25-40 kN/mm (C25/30)."""
    ref = optima["C25/30"]
    for kp in (25e6, 40e6):
        d = optimise_class(CFG.updated({"static": {"rail": {"pad_stiffness": kp}}}), "C25/30", 17000.0)
        assert abs(d.t1_m - ref.t1_m) <= 0.01 and abs(d.t2_m - ref.t2_m) <= 0.01


def test_S24_no_panel_governing_check_drives_t1_to_scan_limit():
    """docs/static_method.md Q1, docs/verification.md S24 (derived): without a check the roadbed cannot relieve (constructive minimum off), the
    full-bond composite optimum puts t1 at the lower end of the search."""
    cfg = CFG.updated({"static": {"panel_min_thickness": 0.0}})
    d = optimise_class(cfg, "C25/30", 17000.0)
    assert d.t1_m <= cfg.static.optimise.t1_min + 1e-4


@pytest.mark.xfail(strict=True, reason="measured: no-bond optimum C25/30 t1 = 18 cm, t2 = 50 cm (two layers), "
                   "not a single layer; see docs/static_method.md §S14")
def test_S14_no_bond_converges_to_single_layer():
    """Paper §2 / S14 (qual.): with no bond the optimum is a single layer."""
    d = optimise_class(CFG.updated({"static": {"bond": "none"}}), "C25/30", 17000.0)
    assert d.t2_m == 0.0


def test_single_layer_optimisation_variant():
    """Paper §2.2 single-layer variant: t2 = 0, minimum passing t1 (all SF ≥ 1).  With the default rule set
    the unbonded-to-anything panel curls with Bradbury C ≈ 1, so it needs a thick section (search to 1.5 m)."""
    cfg = CFG.updated({"static": {"optimise": {"single_layer": True, "t1_max": 1.5}}})
    d = optimise_class(cfg, "C25/30", 17000.0)
    assert d.feasible and d.t2_m == 0.0
    assert min(d.safety_factors.values()) >= 1.0
    ch = StaticChain(cfg.static, cfg.materials, "C25/30", 17000.0)
    names = active_checks(cfg)
    assert min(float(ch.evaluate(d.t1_m - 1e-3, 0.0)[f"sf_{n}"]) for n in names) < 1.0


def test_diagnostic_mode_reproduces_S20_S21():
    """Diagnostic mode, docs/static_method.md Q2 and docs/verification.md S20–S21 (derived): roadbed takes the panel class, f_lim = 0.2485 f_ctm on the roadbed-bottom check
    alone gives t2 = 26.0, 14.0, 9.0 cm at the published t1 (reference on a 0.5 cm grid: ±0.25 cm)."""
    over = {"static": {"load": {"g": 10.0}, "slab": {"enabled": False}, "lateral": {"enabled": False},
                       "temperature": {"acts_on": "none"}, "fatigue": {"rule": "constant", "constant": 0.2485},
                       "strength": {"roadbed_from_panel_class": True, "use_formula_modulus": True,
                                    "use_formula_f_ctm": True}}}
    cfg = load_config(None, over)
    for cls, t1, exp in (("C25/30", 0.19, 0.26), ("C40/50", 0.18, 0.14), ("C50/60", 0.18, 0.09)):
        ch = StaticChain(cfg.static, cfg.materials, cls, 17000.0)
        t2 = min_feasible_t2(ch, ("roadbed_bottom_longitudinal",), np.array([t1]), 2.6, 3.2, 1.0,
                             single_layer_allowed=False)[0]
        assert abs(t2 - exp) <= 0.0025
