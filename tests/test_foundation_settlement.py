"""Differential settlement of the ground under the bed (slabtrack.fe.foundation_loads,
slabtrack.dynamics.settlement; docs/fe_model.md, Settlement).

References:
* a long Euler–Bernoulli beam on a Winkler bed k (per metre) whose ground settles by
  u_s = u₀ sin(2πx/λ): EI w'''' + k (w − u_s) = 0 gives w = u₀ k/(k + EI(2π/λ)⁴) sin(2πx/λ) and
  M = EI w'' = −EI (2π/λ)² w (w and M with the sign of the model: w downward, M = EI w'' with
  w'' the curvature of the downward deflection);
* a uniform settlement of a free track is a rigid translation by u₀ with zero bed pressure (K u_z u₀ =
  f_s exactly, voids or not);
* the settled rail's deflection, added to the irregularity: the profile the vehicle sees gains the
  static rail deflection at every point.
"""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.elements.beam import rt_shape_psi, shear_parameter
from slabtrack.fe.foundation_loads import (
    beam2d_settlement_load,
    foundation_pressure,
    rail_deflection,
    settlement_load,
    settlement_state,
    static_factorisation,
)
from slabtrack.fe.track2d import BeamLayer, Support, build_beam_track, build_track2d
from slabtrack.fe.track3d import build_track3d
from slabtrack.stress.static_cases import dead_weight_case, dead_weight_enabled, vertical_translation

SMALL = {"layout": {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}, "mesh": {"element_size": 0.5}}


def _cfg(settlement: dict, **track):
    return load_config(None, {"track": {**SMALL, **track, "foundation": {"settlement": settlement}}})


def test_sine_settlement_of_a_long_beam_against_the_closed_form():
    """130 m slab beam (E 31 GPa, 1.3 × 0.26 m, κGA → ∞) on k = 130 MN/m², λ = 10 m, u₀ = 5 mm: w and
    EI w'' in the middle 60 m (clamped ends 13 wavelengths away) within 1 % of their amplitudes."""
    E, b, h, kb, u0, lam = 31e9, 1.3, 0.26, 130e6, 5e-3, 10.0
    EI = E * b * h**3 / 12
    slab = BeamLayer("slab", EI=EI, kappa_GA=1e16, m=2400 * b * h, m_r2=0.0)
    rail = BeamLayer("rail", EI=1.0, kappa_GA=1e9, m=0.0, m_r2=0.0)
    model = build_beam_track(n_bays=200, seat_spacing=0.65, elements_per_bay=4, rail=rail, pad_k=34e6, pad_c=0.0,
                             layers=[slab], interfaces=[], foundation=Support(kb, 0.0))
    a = 2 * np.pi / lam
    f = beam2d_settlement_load(model, "slab", lambda x: np.full_like(x, kb), lambda x: u0 * np.sin(a * x))
    q = static_factorisation(model).solve(f)
    beam = model.parts.beams["slab"]
    x = model.parts.x
    amp = u0 * kb / (kb + EI * a**4)

    def val(d):
        return np.where(d >= 0, q[np.maximum(d, 0)], 0.0)

    mid = np.abs(x - 65.0) < 30.0
    np.testing.assert_allclose(val(beam.w_dofs)[mid], amp * np.sin(a * x[mid]), atol=0.01 * amp)
    L = np.diff(x)
    Phi = shear_parameter(L, EI, 1e16)
    ue = np.stack([val(beam.w_dofs[:-1]), val(beam.theta_dofs[:-1]), val(beam.w_dofs[1:]),
                   val(beam.theta_dofs[1:])], axis=1)
    dpsi = (np.einsum("ei,ei->e", rt_shape_psi(0.51, L, Phi), ue)
            - np.einsum("ei,ei->e", rt_shape_psi(0.49, L, Phi), ue)) / (0.02 * L)
    xm = 0.5 * (x[1:] + x[:-1])
    sel = np.abs(xm - 65.0) < 30.0
    M_ref = -EI * a**2 * amp * np.sin(a * xm[sel])
    np.testing.assert_allclose(EI * dpsi[sel], M_ref, atol=0.01 * EI * a**2 * amp)


@pytest.mark.parametrize("voids", [(), ({"x_min": 6.0, "x_max": 8.0, "y_min": 0.2, "y_max": 1.2},)])
def test_uniform_settlement_of_a_free_track_is_a_rigid_translation(voids):
    """Reference: K u_z = K_f u_z, so a settlement u₀ everywhere moves the free track by u₀ rigidly; the
    bed pressure of that state is zero."""
    u0 = 0.004
    cfg = load_config(None, {"track": {**SMALL, "layout": {**SMALL["layout"], "end_condition": "free"},
                                       "foundation": {"voids": list(voids), "settlement": {
                                           "shape": "ramp", "amplitude": u0, "x0": -100.0, "ramp_length": 1.0}}}})
    m = build_track3d(cfg)
    q = settlement_state(m, cfg)
    np.testing.assert_allclose(q, u0 * vertical_translation(m), atol=1e-9 * u0)
    p = foundation_pressure(m, cfg, q)
    assert abs(p["min_pressure_Pa"]) < 1e-6 * 100e6 * u0 and not p["tension"]


def test_settlement_load_is_the_bed_resultant_and_2d_matches_3d_beam_zone():
    """Reference: the total of f_s is ∫ k_f u_s dA (a ramp that is u₀ over the whole model); the 2D half
    track carries half of it."""
    u0 = 0.002
    st = {"shape": "ramp", "amplitude": u0, "x0": -100.0, "ramp_length": 1.0}
    cfg = _cfg(st, layout={**SMALL["layout"], "end_condition": "free"})
    m3, m2 = build_track3d(cfg), build_track2d(cfg)
    area = 24 * 0.65 * cfg.design.w2
    assert vertical_translation(m3) @ settlement_load(m3, cfg) == pytest.approx(100e6 * u0 * area, rel=1e-12)
    assert vertical_translation(m2) @ settlement_load(m2, cfg) == pytest.approx(0.5 * 100e6 * u0 * area, rel=1e-12)


def test_bed_pressure_and_tension_flag():
    """Dead weight alone presses the bed (p > 0 everywhere); a short, deep settlement wave lifts the slab
    off the settled ground where it rises: the linear bed would pull (tension flagged)."""
    cfg = _cfg({"shape": "sine", "amplitude": 0.0, "wavelength": 10.0}, layout={**SMALL["layout"]})
    assert dead_weight_enabled(cfg)  # "auto": a settlement makes the support non-uniform
    m = build_track3d(cfg)
    case = dead_weight_case(m, 9.81, settlement=cfg)
    assert case.name == "dead_weight+settlement"
    p = case.pressure
    assert p["min_pressure_Pa"] > 0 and not p["tension"] and p["min_pressure_away_from_clamps_Pa"] > 0
    weight_pressure = 2400 * 9.81 * (cfg.design.t1 + cfg.design.t2)  # panel and roadbed over the panel
    assert p["min_pressure_Pa"] < weight_pressure
    deep = cfg.updated({"track": {"foundation": {"settlement": {"amplitude": 0.02, "wavelength": 4.0}}}})
    p = dead_weight_case(m, 9.81, settlement=deep).pressure
    assert p["tension"] and p["min_pressure_Pa"] < 0


def test_settled_rail_is_added_to_the_irregularity():
    from slabtrack.dynamics.irregularity import irregularity_from_config
    from slabtrack.dynamics.settlement import settled_irregularity

    cfg = _cfg({"shape": "sine", "amplitude": 0.003, "wavelength": 15.6, "x0": 0.0})
    m = build_track2d(cfg)
    irr = irregularity_from_config(cfg.irregularity, seed=1, track_class="C", speed=70.0, n_rails=1,
                                   x_range=(0.0, 15.6))
    out = settled_irregularity(irr, m, cfg)
    x = np.linspace(1.0, 14.0, 37)
    w = rail_deflection(m, settlement_state(m, cfg), 0, x)
    np.testing.assert_allclose(out(0, x) - irr(0, x), w, atol=1e-9)
    assert np.abs(w).max() > 1e-3 and out.meta["settlement"]["max_rail_deflection_m"] > 1e-3
    off = cfg.updated({"track": {"foundation": {"settlement": {"rail_profile": False}}}})
    assert settled_irregularity(irr, m, off) is irr


def test_bad_settlement_input(tmp_path):
    with pytest.raises(ValueError, match="0.05"):
        _cfg({"amplitude": 0.2})
    with pytest.raises(ValueError, match="settlement file"):
        _cfg({"shape": "file"})
    path = tmp_path / "s.csv"
    path.write_text("x_m,settlement_m\n0,0\n10,0.01\n")
    cfg = _cfg({"shape": "file", "file": str(path)})
    with pytest.raises(SlabtrackInputError) as e:
        settlement_load(build_track2d(cfg), cfg)
    assert e.value.field == "track.foundation.settlement.file" and "cover" in e.value.message
    path.write_text("x_m,settlement_m\n0,0\n20,0.3\n")
    with pytest.raises(SlabtrackInputError, match="limit"):
        settlement_load(build_track2d(cfg), cfg)
    path.write_text("x_m,settlement_m\n0,0\n20,0.01\n")
    f = settlement_load(build_track2d(cfg), cfg)
    assert np.all(np.isfinite(f)) and np.abs(f).max() > 0
