"""Full external restraint (slabtrack.rc.restraint, paper Eqs. 20–23).

References: RC case T6 / docs/verification.md R22–R23 (derived by hand from Eqs. 20–23 with the T5 inputs,
l_res 5.2 m, p 0.75), the h0 = t1 "uncracked_concrete" variant of T6, and the paper's literal
one-crack-at-a-time iteration (coded here independently with scipy's brentq) against the library's
direct crack count.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from slabtrack.config import load_config
from slabtrack.rc import check_panel, panel_materials
from slabtrack.rc.restraint import RestraintInputs, crack_count, restraint_stress, w_mc
from slabtrack.rc.section import PanelGeometry, section_properties, shrinkage_force


def _inputs(cfg, geom=None):
    geom = geom or PanelGeometry.from_design(cfg.design)
    mat = panel_materials(cfg)
    rc = cfg.rc
    return RestraintInputs(
        a_s=geom.a_s,
        F_cs=shrinkage_force(mat.E_s, mat.eps_cs, geom.a_s),
        A_I=section_properties(geom, mat.beta("long"), "I").A,
        E_c_eff=mat.E_c_eff("long"),
        eps_cs=mat.eps_cs,
        f_ctm=mat.f_ctm,
        f_cm=mat.f_cm,
        E_s=mat.E_s,
        phi=np.asarray(geom.bar_diameter, dtype=float),
        l_res=rc.l_res,
        exponent=rc.w_mc_exponent,
    ), mat


def test_w_mc_R23():
    """R23: w_m,c(σ) for φ 20, f_cm 33, p 0.75: 0.1514 / 0.3968 / 0.703 mm at 100 / 200 / 300 MPa."""
    got = w_mc(np.array([100e6, 200e6, 300e6]), 0.020, 33e6, 210e9) * 1e3
    np.testing.assert_allclose(got, [0.1514, 0.3968, 0.703], rtol=1e-3)
    assert float(w_mc(-5e6, 0.02, 33e6, 210e9)) == 0.0


def test_T6_one_crack_R22():
    """R22: A_I,eff 271 893 mm²/m, 2 F_cs 238 177 N/m, N_cr 706.9 kN/m, E_c,eff ε_cs 2.757 MPa; n_cr = 1:
    σ_s,res 95.82 MPa, w_m,c 0.1428 mm; at M = 9.72: σ_s,tot 125.81 MPa, F_res 282.3 kN/m < N_cr."""
    cfg = load_config()
    inp, mat = _inputs(cfg)
    assert float(inp.A_I) * 1e6 == pytest.approx(271893, rel=1e-3)
    assert 2 * float(inp.F_cs) == pytest.approx(238177, rel=1e-3)
    assert mat.f_ctm * float(inp.A_I) / 1e3 == pytest.approx(706.9, rel=1e-3)
    assert inp.E_c_eff * inp.eps_cs / 1e6 == pytest.approx(2.757, rel=1e-3)
    s1 = float(restraint_stress(inp, 1))
    assert s1 / 1e6 == pytest.approx(95.82, rel=1e-3)
    assert float(inp.w(s1)) * 1e3 == pytest.approx(0.1428, rel=1e-3)
    assert abs(float(inp.residual(s1, 1))) < 1e-12  # Eq. 20 satisfied
    r = check_panel(cfg, 9720.0, "full", "long")
    assert r.n_cracks == 1 and r.state == "II"
    assert r.steel_stress_restraint_Pa / 1e6 == pytest.approx(95.82, rel=1e-3)
    assert r.steel_stress_Pa / 1e6 == pytest.approx(125.81, rel=1e-3)
    assert r.steel_stress_Pa * float(inp.a_s) / 1e3 == pytest.approx(282.3, rel=1e-3)
    assert r.crack_width_wmc_m * 1e3 == pytest.approx(0.1428, rel=1e-3)


def test_T6_uncracked_concrete_criterion_at_n1():
    """T6: the "uncracked_concrete" criterion gives σ_c,I = 2.458 MPa < f_ctm at n = 1 (stops at 1)."""
    cfg = load_config(None, {"rc": {"restraint_criterion": "uncracked_concrete"}})
    inp, _ = _inputs(cfg)
    s1 = float(restraint_stress(inp, 1))
    assert (s1 * 2 * float(inp.a_s) + 2 * float(inp.F_cs)) / float(inp.A_I) / 1e6 == pytest.approx(2.458, rel=1e-3)
    assert check_panel(cfg, 9720.0, "full", "long").n_cracks == 1


def test_T6_variant_h0_t1_two_cracks():
    """T6 variant h0 = t1, "uncracked_concrete": n = 1 gives 105.89 MPa (σ_c,I 2.722 > 2.6), n = 2 gives
    92.43 MPa with w = 0.1359 mm, where the iteration stops."""
    cfg = load_config(None, {"rc": {"h0_rule": "thickness", "restraint_criterion": "uncracked_concrete"}})
    inp, _ = _inputs(cfg)
    s1, s2 = (float(restraint_stress(inp, n)) for n in (1, 2))
    assert s1 / 1e6 == pytest.approx(105.89, rel=1e-3)
    assert (s1 * 2 * float(inp.a_s) + 2 * float(inp.F_cs)) / float(inp.A_I) / 1e6 == pytest.approx(2.722, rel=1e-3)
    assert s2 / 1e6 == pytest.approx(92.43, rel=1e-3)
    r = check_panel(cfg, 9720.0, "full", "long")
    assert r.n_cracks == 2
    assert r.crack_width_wmc_m * 1e3 == pytest.approx(0.1359, rel=1e-3)


def _literal_iteration(inp, i, sigma_s, criterion, n_max=5000):
    """The paper's iteration (§4.3), scalar, with an independent root finder."""
    a, F, A = float(np.ravel(inp.a_s)[i]), float(np.ravel(inp.F_cs)[i]), float(np.ravel(inp.A_I)[i])
    phi = float(np.ravel(inp.phi)[i] if np.ndim(inp.phi) else inp.phi)
    N_cr = inp.f_ctm * A

    def w(s):
        sm, pm = s / 1e6, phi * 1e3
        return (0.52 * (pm * sm**2 / (0.22 * inp.f_cm / 1e6 * inp.E_s / 1e6)) ** 0.75 + 4 * sm * pm / (inp.E_s / 1e6)) * 1e-3

    if criterion == "uncracked_concrete" and inp.E_c_eff * inp.eps_cs < inp.f_ctm:
        return 0
    for n in range(1, n_max):
        s_res = brentq(lambda s, n=n: (2 * a * s + 2 * F) / (inp.E_c_eff * A) * inp.l_res + n * w(s) - inp.eps_cs * inp.l_res, 0, 5e9, xtol=1e-6)
        tot = sigma_s + s_res
        if criterion == "paper":
            stop = tot * a <= N_cr
        elif criterion == "two_layers":
            stop = tot * 2 * a <= N_cr
        else:
            stop = (2 * a * s_res + 2 * F) / A <= inp.f_ctm
        if stop:
            return n
    return n_max


@pytest.mark.parametrize("criterion", ["paper", "two_layers", "uncracked_concrete"])
def test_direct_crack_count_equals_literal_iteration(criterion):
    """Cross-check: the library's direct n_cr equals the paper's sequential iteration over a range of
    steel configurations and bending stresses (sparse steel needs many cracks)."""
    cfg = load_config(None, {"rc": {"h0_rule": "thickness"}})
    phi = np.array([0.008, 0.010, 0.012, 0.016, 0.020])
    s = np.array([0.10, 0.20, 0.30])
    geom = PanelGeometry(0.19, 0.02, phi[:, None], s[None, :])
    inp, mat = _inputs(cfg, geom)
    sigma_s = np.array([[30e6], [60e6], [100e6], [150e6], [200e6]])
    n, conv = crack_count(inp, sigma_s, criterion, 100000)
    for idx in np.ndindex(n.shape):
        i = np.ravel_multi_index(idx, n.shape)
        inp_i = RestraintInputs(
            a_s=np.ravel(np.broadcast_to(inp.a_s, n.shape))[i], F_cs=np.ravel(np.broadcast_to(inp.F_cs, n.shape))[i],
            A_I=np.ravel(np.broadcast_to(inp.A_I, n.shape))[i], E_c_eff=inp.E_c_eff, eps_cs=inp.eps_cs, f_ctm=inp.f_ctm,
            f_cm=inp.f_cm, E_s=inp.E_s, phi=np.ravel(np.broadcast_to(inp.phi, n.shape))[i], l_res=inp.l_res,
        )
        if conv[idx]:
            ref = _literal_iteration(inp_i, 0, float(sigma_s[idx[0], 0]), criterion)
            assert int(n[idx]) == ref, (idx, criterion)
        else:  # the literal iteration never stops either
            assert _literal_iteration(inp_i, 0, float(sigma_s[idx[0], 0]), criterion, n_max=60) == 60
    assert n.max() > 1  # the grid exercises several cracks


def test_restraint_does_not_converge_flag():
    """If the bending stress alone exceeds N_cr/a_s no number of cracks stops the iteration: flagged."""
    cfg = load_config(None, {"rc": {"max_cracks": 50}})
    inp, mat = _inputs(cfg)
    n, conv = crack_count(inp, 400e6, "paper", 50)
    assert not bool(conv) and int(n) == 50


def test_restraint_bounds_panel():
    """Paper §4.3: full restraint gives much higher steel stress than no restraint (bounds)."""
    cfg = load_config()
    free = check_panel(cfg, 9720.0, "none", "long", "II")
    full = check_panel(cfg, 9720.0, "full", "long")
    assert full.steel_stress_Pa > 3 * free.steel_stress_Pa
    assert free.n_cracks is None and free.steel_stress_restraint_Pa == 0.0
