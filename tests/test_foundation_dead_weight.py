"""Dead weight of the track as a static load case on the actual support (slabtrack.stress.static_cases).

References:
* Hetényi, *Beams on Elastic Foundation* (1946): an infinite Euler–Bernoulli beam under its own weight q
  on a Winkler bed k with an unsupported length 2c — inside w = q x⁴/(24EI) + a₂x² + a₀, outside
  w = q/k + e^{−βξ}(A cos βξ + B sin βξ), β⁴ = k/(4EI), ξ = |x| − c, w … w‴ continuous at |x| = c;
* a direct sparse solve (scipy spsolve) of the assembled K under g·M·u_z, and the exact total weight of
  rails, panels and roadbed (ρ·volume·g, m·L·g);
* the paper's dynamic maxima (Figs. 9–10) for the size of the dead-weight moments on a uniform bed.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack import paper
from slabtrack.config import load_config
from slabtrack.fe.elements.beam import rt_shape_psi, shear_parameter
from slabtrack.fe.track2d import BeamLayer, Support, build_beam_track
from slabtrack.fe.track3d import build_track3d
from slabtrack.stress.recovery import shell_recovery
from slabtrack.stress.static_cases import (
    dead_weight_case,
    dead_weight_enabled,
    dead_weight_for,
    dead_weight_load,
    vertical_translation,
)

G = 9.81


def hetenyi_gap(q: float, k: float, EI: float, c: float):
    """(w(x), EI w''(x)) of the infinite beam with a central gap of length 2c (module doc)."""
    beta = (k / (4 * EI)) ** 0.25
    # unknowns a0, a2, A, B: continuity of w, w', w'', w''' at x = c
    A = np.array([
        [1.0, c**2, -1.0, 0.0],
        [0.0, 2 * c, beta, -beta],
        [0.0, 2.0, 0.0, 2 * beta**2],
        [0.0, 0.0, -2 * beta**3, -2 * beta**3],
    ])
    b = np.array([q / k - q * c**4 / (24 * EI), -q * c**3 / (6 * EI), -q * c**2 / (2 * EI), -q * c / EI])
    a0, a2, Ac, Bc = np.linalg.solve(A, b)

    def w(x):
        x = np.abs(x)
        xi = x - c
        inside = q * x**4 / (24 * EI) + a2 * x**2 + a0
        outside = q / k + np.exp(-beta * xi) * (Ac * np.cos(beta * xi) + Bc * np.sin(beta * xi))
        return np.where(x <= c, inside, outside)

    def m(x):  # EI w''
        x = np.abs(x)
        xi = x - c
        inside = q * x**2 / 2 + 2 * EI * a2
        outside = EI * beta**2 * np.exp(-beta * xi) * (-2 * Bc * np.cos(beta * xi) + 2 * Ac * np.sin(beta * xi))
        return np.where(x <= c, inside, outside)

    return w, m


def test_single_beam_over_a_gap_against_hetenyi():
    """2D model with one layer: a 130 m slab beam (E 31 GPa, 1.3 × 0.26 m, κGA → ∞) on k_f b = 130 MN/m²
    with a 2.6 m unsupported length in the middle; the rail weightless and flexible (EI 1 N·m²).
    Deflection at the centre within 0.1 %, EI w'' at element midpoints within 1 % of its peak."""
    E, b, h, rho, kb = 31e9, 1.3, 0.26, 2400.0, 130e6
    EI = E * b * h**3 / 12
    xc, c = 65.0, 1.3
    slab = BeamLayer("slab", EI=EI, kappa_GA=1e16, m=rho * b * h, m_r2=0.0)
    rail = BeamLayer("rail", EI=1.0, kappa_GA=1e9, m=0.0, m_r2=0.0)

    def profile(x):
        k = np.where(np.abs(x - xc) < c, 0.0, kb)
        return k, 0.0 * k

    model = build_beam_track(n_bays=200, seat_spacing=0.65, elements_per_bay=4, rail=rail, pad_k=34e6,
                             pad_c=0.0, layers=[slab], interfaces=[], foundation=Support(kb, 0.0),
                             foundation_profile=profile)
    case = dead_weight_case(model, G)
    q = rho * b * h * G
    assert case.total_load_N == pytest.approx(q * 130.0, rel=2e-3)  # less the half elements at the clamps
    w_ref, m_ref = hetenyi_gap(q, kb, EI, c)
    beam = model.parts.beams["slab"]
    x = model.parts.x
    w = case.q[beam.w_dofs[1:-1]]
    i0 = int(np.argmin(np.abs(x[1:-1] - xc)))
    assert w[i0] == pytest.approx(float(w_ref(0.0)), rel=1e-3)
    near = np.abs(x[1:-1] - xc) < 8.0
    np.testing.assert_allclose(w[near], w_ref(x[1:-1][near] - xc), atol=2e-3 * float(w_ref(0.0)))
    # EI ψ' at element midpoints (ψ is quadratic: the central difference is exact)
    L = np.diff(x)
    Phi = shear_parameter(L, EI, 1e16)
    def val(d):  # −1: a clamped DOF
        return np.where(d >= 0, case.q[d], 0.0)

    ue = np.stack([val(beam.w_dofs[:-1]), val(beam.theta_dofs[:-1]), val(beam.w_dofs[1:]),
                   val(beam.theta_dofs[1:])], axis=1)
    dpsi = (np.einsum("ei,ei->e", rt_shape_psi(0.51, L, Phi), ue)
            - np.einsum("ei,ei->e", rt_shape_psi(0.49, L, Phi), ue)) / (0.02 * L)
    xm = 0.5 * (x[1:] + x[:-1])
    sel = np.abs(xm - xc) < 8.0
    M_fe, M_ref = EI * dpsi[sel], m_ref(xm[sel] - xc)
    peak = np.max(np.abs(M_ref))
    assert peak > 5e3  # a real moment (≈ qc²/2 order), N·m
    np.testing.assert_allclose(M_fe, M_ref, atol=0.01 * peak)


SMALL = {"track": {"layout": {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4},
                   "mesh": {"element_size": 0.5}}}


def test_3d_dead_weight_state_against_a_direct_solve():
    """Reference: spsolve of the same K under g M u_z; the load is the exact weight of the layers."""
    cfg = load_config(None, SMALL).updated({"track": {"foundation": {"voids": [
        {"x_min": 7.0, "x_max": 9.0, "y_min": 0.3, "y_max": 1.2, "gap_depth": 1e-4}]}}})
    m = build_track3d(cfg)
    rec = shell_recovery(m)
    case = dead_weight_case(m, G, rec, tuple(cfg.track.foundation.voids))
    f = dead_weight_load(m, G)
    q = sla.spsolve(m.K.tocsc(), f)
    np.testing.assert_allclose(case.q, q, rtol=1e-9, atol=1e-12 * abs(q).max())
    np.testing.assert_allclose(case.resultants, rec.resultants(q), atol=1e-9 * abs(rec.resultants(q)).max())
    d = cfg.design
    L = 24 * 0.65
    rho_c = cfg.materials.concrete_class(d.panel_class).density
    weight = G * (2 * cfg.track.rail.mass_per_length * L + rho_c * d.t1 * d.w1 * L
                  + cfg.materials.roadbed.density * d.t2 * d.w2 * L)
    assert case.total_load_N == pytest.approx(weight, rel=0.02)  # less the half elements at the clamps
    # free ends: nothing held but the bed, so the total is exact
    free = build_track3d(cfg.updated({"track": {"layout": {"end_condition": "free"}}}))
    assert float(vertical_translation(free) @ dead_weight_load(free, G)) == pytest.approx(weight, rel=1e-12)
    # the void: the roadbed hangs deeper than 0.1 mm there
    (gap,) = case.voids
    assert gap.max_deflection_m > 1e-4 and gap.closes and case.summary()["gap_closed"]


def test_uniform_bed_dead_weight_moments_against_the_dynamic_maxima():
    """Reference: the paper's dynamic maxima of the panel moments (Figs. 9–10, 8.5–9.7 kNm/m), and rigid
    settlement (zero moments) of a uniform load on a uniform bed.  The paper's cross-section over 3 shell
    panels (0.26 m mesh).

    Longitudinal: below 1 % of the dynamic maximum.  Lateral: the roadbed (3.2 m) is wider than the panel
    (2.6 m), so the panel's weight is a load step across the roadbed, and the rails' weight comes in at the
    seats — 1.6 % of the dynamic lateral maximum (not asserted below 1 %; docs/fe_model.md, Dead weight).
    With w2 = w1 and weightless rails the load is uniform over the bed: both moments vanish to < 0.05 %."""
    cfg = load_config(None, {"track": {"layout": {"n_seats": 72, "shell_panels": 3}, "mesh": {"element_size": 0.26}},
                             "stress": {"dead_weight": True}})
    assert dead_weight_enabled(cfg) and not dead_weight_enabled(load_config())
    dyn = paper.STRESS_MAXIMA
    dyn_M = np.array([dyn["max_moment_longitudinal_Nm_per_m"], dyn["max_moment_lateral_Nm_per_m"]])
    m = build_track3d(cfg)
    rec = shell_recovery(m)
    case = dead_weight_for(cfg, m, rec)
    assert dead_weight_for(cfg, m, rec) is case  # solved once per model
    panel = rec.point_panel >= 0
    M = np.abs(case.resultants[panel][:, 3:5]).max(axis=0)
    assert M[0] < 0.01 * dyn_M[0]
    assert 0.0 < M[1] < 0.05 * dyn_M[1]  # the load step (docstring): a real, small moment
    flat = cfg.updated({"design": {"w2": cfg.design.w1}, "track": {"rail": {"mass_per_length": 1e-6}}})
    m = build_track3d(flat)
    rec = shell_recovery(m)
    M = np.abs(dead_weight_case(m, G, rec).resultants[rec.point_panel >= 0][:, 3:5]).max(axis=0)
    assert np.all(M < 5e-4 * dyn_M)


TINY = {"track": {"layout": {"n_seats": 12, "seats_per_panel": 4, "shell_panels": 1},
                  "mesh": {"element_size": 1.3, "rail_elements_per_bay": 1},
                  "foundation": {"voids": [{"x_min": 3.5, "x_max": 4.5, "y_min": -1.6, "y_max": 0.0}]}},
        "modal": {"method": "dense", "all_modes": True, "dense_max_dofs": 5000}}


def test_dead_weight_is_superposed_on_the_dynamic_maxima():
    """Reference: the brute-force maxima over the full modal history plus the static resultants at every
    step (the same superposition, evaluated without the extra-column path)."""
    from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
    from slabtrack.dynamics.irregularity import generate
    from slabtrack.dynamics.vehicle import build_bogie
    from slabtrack.modal import modal_basis
    from slabtrack.stress import superposition as sup
    from slabtrack.stress.analysis import field_from_passage
    from slabtrack.stress.static_cases import constant_columns

    cfg = load_config(None, TINY)
    assert dead_weight_enabled(cfg)  # "auto" with a void
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    basis = modal_basis(model, cfg.modal, cache=False, extras=rec.modal_extras(np.float64), extras_key=rec.extras_key)
    geo = RunGeometry(speed=250 / 3.6, x_start=1.5, duration=0.02, time_step=2e-5, eta_stride=5)
    irr = generate(cfg.irregularity, seed=1, track_class="C", speed=geo.speed, n_rails=2, scale_range=(0.0, 7.8))
    passage = simulate_modal(basis, build_bogie(cfg.vehicle), irr, geo, rail_EI=cfg.track.rail.EI,
                             rail_kappa_GA=cfg.track.rail.kappa_GA, rail_y=[r.y for r in model.rails],
                             backend="numpy")
    dead = dead_weight_case(model, cfg.vehicle.gravity, rec)
    H = sup.superpose_history(basis, passage) + dead.resultants[None]
    n_t = passage.t_eta.size
    mx = sup.superpose_maxima(rec, basis, passage, dtype=np.float64, window_margin=None, method="brute",
                              correction=constant_columns(None, dead.resultants, n_t), backend="numpy")
    np.testing.assert_allclose(mx.max_Mxx, H[:, :, 3].max(axis=0), rtol=1e-9, atol=1e-9 * abs(H).max())
    np.testing.assert_allclose(mx.min_Myy, H[:, :, 4].min(axis=0), rtol=1e-9, atol=1e-9 * abs(H).max())
    for setting in (True, False):
        c = cfg.updated({"stress": {"dead_weight": setting, "maxima_method": "brute", "time_window_margin": None,
                                    "precision": "float64"}})
        f = field_from_passage(c, model, rec, basis, passage, frames=0)
        share = f.summary()["dead_weight_share"]
        if setting:
            np.testing.assert_allclose(f.maxima.max_Mxx, mx.max_Mxx, rtol=1e-9, atol=1e-6 * abs(H).max())
            panel = np.flatnonzero(rec.point_panel >= 0)
            i = panel[np.argmax(f.maxima.max_Mxx[panel])]
            assert share["moment_longitudinal"] == pytest.approx(dead.resultants[i, 3] / f.maxima.max_Mxx[i])
            assert f.meta["dead_weight"]["total_load_N"] > 0
        else:
            assert share == dict.fromkeys(share, 0.0) and f.meta["dead_weight"] is None
