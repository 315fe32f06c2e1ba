"""Wheel defects in the coupled vehicle–track simulation (docs/dynamics.md, "Wheel defects"): the linear
regime against the frequency-domain solution, modal against full-FE Newmark over a rounded flat, the
2D ↔ 3D symmetry, and that a run without defects is unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.config.modal import ModalConfig
from slabtrack.dynamics.impacts import P2_CUTOFF_HZ, lowpass, wheel_impacts
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import Irregularity, RailProfile
from slabtrack.dynamics.newmark import simulate_newmark
from slabtrack.dynamics.vehicle import build_bogie, build_half_bogie_2d, hertz_stiffness
from slabtrack.dynamics.wheel_defects import wheel_defects_for
from slabtrack.fe.track2d import build_regression_track2d
from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.receptance import receptance_direct
from slabtrack.modal.solve import modal_basis

RAIL = {"rail_EI": 6.4e6, "rail_kappa_GA": 250e6}
V250 = 250 / 3.6
SMOOTH = Irregularity((RailProfile(np.zeros(1), np.zeros(1), np.zeros(1)),))
FLAT50 = {"type": "flat", "length": 0.05, "shape": "rounded", "wheelset": 1}


@pytest.fixture(scope="module")
def track():
    return build_regression_track2d()


@pytest.fixture(scope="module")
def basis_1000(track, tmp_path_factory):
    """Modes below 1000 Hz with the static correction (the checks that do not need the impact's range)."""
    return modal_basis(track, ModalConfig(fmax=1000.0, static_correction=True,
                                          cache_dir=str(tmp_path_factory.mktemp("modal"))))


@pytest.fixture(scope="module")
def basis_5000(track, tmp_path_factory):
    """Modes below 5000 Hz with the static correction: the automatic cut-off of a flat (docs/dynamics.md)."""
    return modal_basis(track, ModalConfig(fmax=5000.0, static_correction=True,
                                          cache_dir=str(tmp_path_factory.mktemp("modal"))))


def _defects(vc: VehicleConfig, veh, position: float):
    return wheel_defects_for(vc, veh.contact_offset, veh.contact_rail_side, position)


def _modal(basis, track, veh, geo, defects=None, irr=SMOOTH, **kw):
    return simulate_modal(basis, veh, irr, geo, static_correction=True, rails_dofs=track.rails, defects=defects,
                          **RAIL, **kw)


def test_defect_outside_the_run_leaves_every_number_unchanged(track, basis_1000):
    """A defect that never reaches the rail gives the run without defects bit for bit (r − 0 = r)."""
    vc = VehicleConfig(wheel_defects=[FLAT50])
    veh = build_half_bogie_2d(vc)
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.01, time_step=2e-5)
    irr = Irregularity((RailProfile.from_sines([1e-3, 0.3e-3], [10.0, 3.0], [0.3, 1.1]),))
    a = _modal(basis_1000, track, veh, geo, irr=irr)
    b = _modal(basis_1000, track, veh, geo, _defects(vc, veh, 15.0), irr=irr)
    assert np.array_equal(a.contact_force, b.contact_force) and np.array_equal(a.eta, b.eta)
    assert a.wheel_path is None and np.all(b.wheel_path == 0.0)


@pytest.mark.slow
def test_rounded_flat_modal_equals_full_fe_newmark(track, basis_5000):
    """50 mm rounded flat at 250 km/h on the 2D regression track: P1 and P2 of the modal integrator (modes
    < 5000 Hz + static correction) against the full-FE Newmark reference (every DOF), within 2 %; the
    impact unloads the wheel (contact loss) and P1 is several times P_0."""
    vc = VehicleConfig(wheel_defects=[FLAT50])
    veh = build_half_bogie_2d(vc)
    d = _defects(vc, veh, 11.0)
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.045, time_step=2e-5)
    pm = _modal(basis_5000, track, veh, geo, d)
    pn = simulate_newmark(track, veh, SMOOTH, geo, defects=d, **RAIL)
    im, inn = wheel_impacts(pm), wheel_impacts(pn)
    assert len(im) == len(inn) == 1 and im[0].wheel == "1" and im[0].position == pytest.approx(11.0)
    assert im[0].p1_N == pytest.approx(inn[0].p1_N, rel=0.02)
    assert im[0].p2_N == pytest.approx(inn[0].p2_N, rel=0.02)
    assert im[0].p1_N > 3 * veh.static_wheel_load and im[0].p1_N > im[0].p2_N
    assert pm.contact_force[:, 0].min() == 0.0 and pm.n_newton_failures == 0


def test_p2_filter_is_a_zero_phase_lowpass():
    """The P2 filter passes a 20 Hz sine unchanged in phase and amplitude (< 0.1 %) and removes a 1 kHz one
    (Butterworth |H|² at 10 f_c is 10⁻¹⁶)."""
    h = 2e-5
    t = np.arange(0, 0.4, h)
    low, high = np.sin(2 * np.pi * 20 * t), np.sin(2 * np.pi * 1000 * t)
    out = lowpass(low + high, h)
    mid = slice(t.size // 4, 3 * t.size // 4)
    assert np.abs(out[mid] - low[mid]).max() < 1e-3
    assert P2_CUTOFF_HZ == 100.0


def test_3d_bogie_flat_on_both_wheels_equals_half_bogie(track, basis_1000):
    """Symmetry: the 11-DOF bogie on two copies of the 2D track with a flat on both wheels of wheelset 1
    reproduces the half bogie with the flat (no roll); a flat on the left wheel only rolls the wheelset."""
    b = basis_1000
    nm = b.n_modes
    shapes = np.zeros((2, b.rail_x.size, 2, 2 * nm), complex)
    shapes[0, :, :, :nm] = b.rail_shapes[0]
    shapes[1, :, :, nm:] = b.rail_shapes[0]
    two = ModalBasis(lam=np.concatenate([b.lam, b.lam]), weight=np.concatenate([b.weight, b.weight]),
                     rail_x=b.rail_x, rail_shapes=shapes, real_frequencies_hz=b.real_frequencies_hz)
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.03, time_step=2e-5)
    vc = VehicleConfig(wheel_defects=[FLAT50])
    v3, v2 = build_bogie(vc), build_half_bogie_2d(vc)
    p3 = simulate_modal(two, v3, Irregularity((SMOOTH.rails[0],) * 2), geo, rail_y=[0.75, -0.75],
                        defects=_defects(vc, v3, 10.5), **RAIL)
    p2 = simulate_modal(b, v2, SMOOTH, geo, defects=_defects(vc, v2, 10.5), **RAIL)
    assert p3.contact_force[:, [0, 2]] == pytest.approx(p2.contact_force, rel=1e-7, abs=1e-6)
    assert np.abs(p3.vehicle_x[:, [1, 3, 5]]).max() < 1e-12
    left = VehicleConfig(wheel_defects=[FLAT50 | {"side": "left"}])
    pl = simulate_modal(two, v3, Irregularity((SMOOTH.rails[0],) * 2), geo, rail_y=[0.75, -0.75],
                        defects=_defects(left, v3, 10.5), **RAIL)
    assert pl.contact_force[:, 0].max() > 2 * pl.contact_force[:, 1].max()
    assert np.abs(pl.vehicle_x[:, 1]).max() > 1e-6


def _fit_amplitude(t: np.ndarray, y: np.ndarray, f: float) -> float:
    A = np.column_stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t), np.ones_like(t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return float(np.hypot(c[0], c[1]))


@pytest.mark.slow
def test_small_polygon_force_equals_frequency_domain_solution(track, basis_1000):
    """Linear regime: a 20th-order polygon of 5 µm at 100 km/h (f = nV/(πD) = 192 Hz, well below the rail's
    pinned–pinned frequency ≈ 1 kHz) keeps contact; the steady contact-force amplitude (defect run minus
    plain run, least-squares fit at f) agrees within 5 % with the frequency-domain solution
    (α_wheel + α_contact + α_rail) F = r — per wheel F = r/(α_w + α_c + α_r), here as the 2 × 2 system of the
    two wheels, which the slab couples —, with α_wheel = H(K − ω²M + iωC)⁻¹Hᵀ of the half bogie, α_contact = 1/k_H (tangent Hertz
    stiffness at P_0) and α_rail the direct-solve FE receptance (``receptance_direct``, independent of the
    modal time integration) averaged over the contact positions within one seat spacing."""
    V = 100 / 3.6
    n, a = 20, 5e-6
    vc = VehicleConfig(wheel_defects=[{"type": "polygon", "orders": [n], "amplitudes": [a], "wheelset": 1}])
    veh = build_half_bogie_2d(vc)
    geo = RunGeometry(speed=V, x_start=3.0, duration=0.36, time_step=2e-5)
    plain = _modal(basis_1000, track, veh, geo)
    poly = _modal(basis_1000, track, veh, geo, _defects(vc, veh, 10.0))
    assert poly.contact_force.min() > 0.8 * veh.static_wheel_load  # contact kept, small perturbation
    f = n * V / (np.pi * 2 * vc.wheel_radius)
    keep = poly.t > 0.12  # start transient decayed
    dF = poly.contact_force[keep] - plain.contact_force[keep]
    amp = [_fit_amplitude(poly.t[keep], dF[:, j], f) for j in range(2)]
    # frequency-domain reference
    w = 2 * np.pi * f
    Aw = veh.H @ np.linalg.solve(veh.K - w**2 * veh.M + 1j * w * veh.C, veh.H.T)
    kh = hertz_stiffness(veh.static_wheel_load, veh.hertz_constant)[1]
    x1 = poly.contact_x[keep, 0]
    Ar = np.zeros((2, 2), complex)
    seats = np.linspace(0, 0.65, 8, endpoint=False)
    for s in seats:
        xa, xb = float(x1.min()) + s, float(x1.min()) + s - 2 * vc.half_wheelbase
        Ar[0, 0] += receptance_direct(track, xa, xa, [f])[0] / seats.size
        Ar[1, 1] += receptance_direct(track, xb, xb, [f])[0] / seats.size
        Ar[0, 1] += receptance_direct(track, xa, xb, [f])[0] / seats.size
    Ar[1, 0] = Ar[0, 1]
    F_ref = np.linalg.solve(Aw + Ar + np.eye(2) / kh, np.array([a, 0.0]))
    assert amp[0] == pytest.approx(abs(F_ref[0]), rel=0.05)
    # the trailing wheel is driven through the track (cross receptance at 2d = 2.56 m): 218 N against 233 N;
    # its weaker force averages the seat positions less well, so it is held to 10 %
    assert amp[1] == pytest.approx(abs(F_ref[1]), rel=0.10)
    # the coupling matters: the one-wheel formula F = r/(α_w + α_c + α_r) alone would give 304 N for wheel 1
    assert abs(a / (Aw + Ar + np.eye(2) / kh)[0, 0]) < 0.8 * amp[0]


@pytest.mark.slow
def test_automatic_settings_are_converged(tmp_path):
    """At the automatic settings of a run with a flat (docs/dynamics.md, Wheel defects: modes below 5000 Hz,
    the configured 2e-5 s step) P1, P2 and the panel's peak bending moment over the impact (the 2D model's
    stress resultant, σ = 6M/t²) change by < 2 % with 1.5 × fmax and with Δt/2 (2D model, 40 seats, class C,
    50 mm rounded flat at 250 km/h).  Self-convergence of the discretisation, the criterion of the rule."""
    from slabtrack.config import load_config
    from slabtrack.dynamics.impacts import impact_summary
    from slabtrack.dynamics.passage import (
        defect_default_position,
        defect_settings,
        run_passage,
        track_and_basis,
    )

    base = {"track": {"layout": {"n_seats": 40, "shell_panels": 1}}, "simulation": {"model": "2d", "run_in": 2.0},
            "modal": {"cache_dir": str(tmp_path)}, "vehicle": {"wheel_defects": [FLAT50]}}
    cfg = load_config(overrides=base)
    x0 = defect_default_position(track_and_basis(cfg, "uncracked", "2d")[0], cfg)
    cfg = cfg.updated({"output": {"receivers": [{"x": x0, "quantities": ["panel_moment_x"]}]}})
    auto = defect_settings(cfg, V250)
    assert auto.modal.fmax == 5000.0 and auto.simulation.time_step == 2e-5
    out = {}
    for name, c in [("auto", cfg), ("fmax", auto.updated({"modal": {"fmax": 1.5 * auto.modal.fmax}})),
                    ("dt", auto.updated({"simulation": {"time_step": 0.5 * auto.simulation.time_step}}))]:
        p = run_passage(c, "C", V250, 1, "uncracked", "2d")
        imp = impact_summary(p)
        out[name] = np.array([imp["p1_N"], imp["p2_N"], np.nanmax(np.abs(p.receivers.values["panel_moment_x"]))])
    assert out["auto"][0] > 2.5 * 83.876e3  # a real impact
    for name in ("fmax", "dt"):
        assert np.all(np.abs(out[name] / out["auto"] - 1) < 0.02), (name, out[name] / out["auto"] - 1)


@pytest.fixture(scope="module")
def flat_config(tmp_path_factory):
    """The 24-seat 2D track of tests/test_cli_simulate.py with a rounded 50 mm flat."""
    d = tmp_path_factory.mktemp("cli_flat")
    p = d / "flat.toml"
    p.write_text(
        "[track.layout]\nn_seats = 24\nshell_panels = 1\n"
        f"[modal]\ncache_dir = \"{d / 'cache'}\"\n"
        "[simulation]\nmodel = \"2d\"\nrun_in = 3.0\n"
        "[[vehicle.wheel_defects]]\ntype = \"flat\"\nlength = 0.05\nshape = \"rounded\"\n"
    )
    return p


def _json(capsys):
    import json

    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_simulate_json_reports_wheel_impacts(flat_config, capsys, tmp_path):
    """``simulate --json`` carries wheel_impacts (wheel, position, P1, P2) and the maxima p1_N, p2_N; --plot adds
    the impacts' force histories with P1 and P2 marked."""
    from slabtrack.cli import main

    assert main(["simulate", "--config", str(flat_config), "--json", "--plot", str(tmp_path / "f.png")]) == 0
    res = _json(capsys)
    assert res["impacts_png"].endswith("f_impacts.png") and (tmp_path / "f_impacts.png").stat().st_size > 0
    imp = res["wheel_impacts"]
    assert imp and {"wheel", "position", "p1_N", "p2_N"} <= set(imp[0])
    assert res["p1_N"] == max(i["p1_N"] for i in imp) and res["p2_N"] == max(i["p2_N"] for i in imp)
    assert res["p1_N"] > 2 * res["static_wheel_load_N"] and res["p2_cutoff_hz"] == P2_CUTOFF_HZ


@pytest.mark.slow
def test_check_truncation_reports_the_automatic_settings(flat_config, capsys):
    """--check-truncation of a run with a flat reports the automatic settings, the Δt/2 variant and P1/P2 changes."""
    from slabtrack.cli import main

    assert main(["simulate", "--config", str(flat_config), "--json", "--check-truncation"]) == 0
    tr = _json(capsys)["truncation"]
    assert tr["automatic_settings"]["fmax_hz"] == 5000.0 and "time_step_half" in tr["variants"]
    assert "p1_N" in tr["variants"]["fmax_x1.5"]["relative_change"]


def test_contact_study_takes_the_worst_phase(flat_config, capsys, tmp_path):
    """contact-study runs each realisation at vehicle.defect_phases positions of the flat over one seat spacing
    and keeps the one with the largest F_max/P_0: the row's maximum equals the maximum over the four runs."""
    from slabtrack.cli import main
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import defect_phase_shifts, run_passage

    cfg = load_config(flat_config)
    shifts = defect_phase_shifts(cfg)
    assert shifts == pytest.approx([0.0, 0.1625, 0.325, 0.4875])
    assert main(["contact-study", "--config", str(flat_config), "--out", str(tmp_path), "--realisations", "2",
                 "--speeds", "250", "--classes", "C", "--panel-states", "uncracked", "--json"]) == 0
    g = _json(capsys)["groups"][0]
    runs = [run_passage(cfg, "C", V250, 1, "uncracked", "2d", defect_shift=s, n_chunks=1) for s in shifts]
    worst = max(p.summary()["max_contact_force_ratio"] for p in runs)
    rows = (tmp_path / "contact_study_runs.csv").read_text().splitlines()
    head = rows[0].split(",")
    first = dict(zip(head, rows[1].split(","), strict=True))
    assert float(first["max_ratio"]) == pytest.approx(worst, rel=1e-9)  # the CSV keeps 10 digits
    assert min(abs(float(first["defect_shift_m"]) - s) for s in shifts) < 1e-9
    assert g["max_p1_N"] >= g["mean_p1_N"] > 2 * 83.876e3
