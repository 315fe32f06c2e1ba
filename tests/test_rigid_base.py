"""Rail on pads on a rigid base (``track.base = "rigid"``) and the constant moving load
(``vehicle.type = "moving_load"``): modal path against the full-FE Newmark path of the same model, and
the moving load against the closed form of a Timoshenko beam on a continuous (Winkler) foundation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from slabtrack.config import load_config
from slabtrack.config.modal import ModalConfig
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import Irregularity, RailProfile
from slabtrack.dynamics.newmark import simulate_newmark
from slabtrack.dynamics.passage import build_track, vehicle_for
from slabtrack.fe.model import RailSection, RigidBaseParts
from slabtrack.modal.solve import modal_basis

V250 = 250 / 3.6


@pytest.fixture(scope="module")
def rigid():
    cfg = load_config(overrides={"track": {"base": "rigid", "layout": {"n_seats": 40}},
                                 "simulation": {"model": "2d"}})
    return cfg, build_track(cfg, "uncracked", "2d")


def _rail(cfg):
    return {"rail_section": RailSection(cfg.track.rail.EI, cfg.track.rail.kappa_GA)}


def timoshenko_winkler_moving_load(P, V, EI, kGA, m, rho_I, k):
    """Steady-state deflection under a constant load P moving at V on an undamped Timoshenko beam on a
    Winkler foundation k (N/m²): in the moving frame, Fourier transform of
    κGA(w'' − ψ') − k w − m ẅ = −P δ, EI ψ'' + κGA(w' − ψ) − ρI ψ̈ = 0 gives
    w(0) = (P/π) ∫₀^∞ dξ / [κGA ξ⁴ (EI − ρI V²) / (EI ξ² + κGA − ρI V² ξ²) + k − m V² ξ²]."""
    def f(xi):
        D = EI * xi**2 + kGA - rho_I * V**2 * xi**2
        return 1.0 / (kGA * xi**4 * (EI - rho_I * V**2) / D + k - m * V**2 * xi**2)

    return P / np.pi * quad(f, 0, np.inf, limit=400, epsabs=0, epsrel=1e-10)[0]


def test_rigid_base_model_statics(rigid):
    """The rigid-base track carries a static seat load on its pad: the deflection at a seat under P is
    between P/(k_pad) (one pad) and the continuous-support value Pβ/2k (docs/verification.md F5: 0.959 mm at P_0)."""
    cfg, track = rigid
    assert isinstance(track.parts, RigidBaseParts) and len(track.rails) == 1
    assert track.rail_section == RailSection(cfg.track.rail.EI, cfg.track.rail.kappa_GA)
    P = 83.876e3
    f = np.zeros(track.n_dofs)
    seat = 20 * 4 + 2
    f[track.rails[0].w_dofs[seat]] = P
    import scipy.sparse.linalg as sla

    w = sla.spsolve(track.K.tocsc(), f)[track.rails[0].w_dofs[seat]]
    assert P / 34e6 / 3 < w < P / 34e6
    assert w == pytest.approx(0.959e-3, rel=0.05)


@pytest.mark.slow
def test_moving_load_rigid_base_modal_newmark_and_closed_form(rigid, tmp_path):
    """A constant load (P_0) moving at 250 km/h on the rail on pads on a rigid base:
    * the modal path (modes < 1000 Hz with the static correction) gives the mean rail deflection under
      the load within 1 % of the full-FE Newmark path of the same model;
    * the mean over the seat bays equals the closed form of a Timoshenko beam on a continuous foundation
      k = k_pad / seat spacing within 5 %; the rest is the discrete-support effect, measured here as the
      peak-to-peak variation of the deflection between mid-span and seat."""
    cfg, track = rigid
    cfg = cfg.updated({"vehicle": {"type": "moving_load"}})
    veh = vehicle_for(cfg, "2d")
    P = veh.static_wheel_load
    assert P == pytest.approx(83.876e3, rel=1e-4)
    geo = RunGeometry(speed=V250, x_start=8.0, duration=(18.0 - 8.0) / V250, time_step=2e-5, eval_zone=(10.4, 15.6))
    smooth = Irregularity((RailProfile(np.zeros(1), np.zeros(1), np.zeros(1)),))
    basis = modal_basis(track, ModalConfig(static_correction=True, cache_dir=str(tmp_path)))
    pm = simulate_modal(basis, veh, smooth, geo, static_correction=True, rails_dofs=track.rails, **_rail(cfg))
    pn = simulate_newmark(track, veh, smooth, geo, **_rail(cfg))
    wm = pm.rail_displacement[pm.eval_mask[:, 0], 0]
    wn = pn.rail_displacement[pn.eval_mask[:, 0], 0]
    assert wm.mean() == pytest.approx(wn.mean(), rel=0.01)
    assert pn.contact_force[pn.eval_mask[:, 0], 0].mean() == pytest.approx(P, rel=1e-3)
    r = cfg.track.rail
    w_cf = timoshenko_winkler_moving_load(P, V250, r.EI, r.kappa_GA, r.mass_per_length, r.rotary_inertia,
                                          cfg.track.pad.stiffness / cfg.track.layout.seat_spacing)
    # the formula reduces to Euler–Bernoulli at rest: Pβ/2k = 0.959 mm (docs/verification.md F5)
    k = cfg.track.pad.stiffness / cfg.track.layout.seat_spacing
    assert timoshenko_winkler_moving_load(P, 0.0, r.EI, 1e15, r.mass_per_length, 0.0, k) == pytest.approx(
        P * (k / (4 * r.EI)) ** 0.25 / (2 * k), rel=1e-6)
    assert wn.mean() == pytest.approx(w_cf, rel=0.05)
    discrete = (wn.max() - wn.min()) / wn.mean()
    assert 0.0 < discrete < 0.2
    print(f"rigid base, moving P0 at 250 km/h: Newmark mean {wn.mean() * 1e3:.4f} mm, modal {wm.mean() * 1e3:.4f} mm, "
          f"closed form {w_cf * 1e3:.4f} mm, ratio {wn.mean() / w_cf:.4f}, seat/mid-span variation {discrete:.3%}")


@pytest.mark.slow
def test_sine_irregularity_rigid_base_modal_equals_newmark(rigid, tmp_path):
    """The half bogie over a sine irregularity (the profile of the 2D regression case, docs/verification.md) on the rigid-base track: the
    modal path at converged settings (modes < 2000 Hz + static correction) gives the maximum contact
    force within 1 % of the full-FE Newmark path (two integrators of one model)."""
    cfg, track = rigid
    veh = vehicle_for(cfg, "2d")
    prof = RailProfile.from_sines([1.0e-3, 0.3e-3, 0.1e-3], [10.0, 3.0, 1.3], [0.3, 1.1, 2.0])
    irr = Irregularity((prof,))
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.08, time_step=1e-5, t_eval_min=5e-3)
    basis = modal_basis(track, ModalConfig(fmax=2000.0, static_correction=True, cache_dir=str(tmp_path)))
    pm = simulate_modal(basis, veh, irr, geo, static_correction=True, rails_dofs=track.rails, **_rail(cfg))
    pn = simulate_newmark(track, veh, irr, geo, **_rail(cfg))
    fm, fn = pm.summary()["max_contact_force_ratio"], pn.summary()["max_contact_force_ratio"]
    print(f"rigid base, sine profile: F_max/P0 modal {fm:.5f}, Newmark {fn:.5f}")
    assert fn > 1.1  # dynamic
    assert fm == pytest.approx(fn, rel=0.01)
