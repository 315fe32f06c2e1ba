"""Receivers (``[[output.receivers]]``, slabtrack.dynamics.receivers): rail, panel and roadbed histories
at fixed points.

References:
* a static FE solve of the same model, q = K⁻¹ f (scipy's sparse LU on ``TrackModel.K``, no modes),
  under a constant load moving slowly (2 m/s: the response is quasi-static) — the receiver values
  read by the same functional c · q must agree, exactly at t = 0 (static start) and to the small
  dynamic part later;
* the stress recovery of the shell parts (``stress.recovery.shell_recovery``, Gauss points): a
  receiver placed at a Gauss point must give that point's M_xx, M_yy (an independent code path to the
  same element operator);
* 2D beams against 3D shells of the same track: the same sign and order of magnitude of the panel
  deflection and moment under the load (the models differ: half-track beam vs plate).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.config import load_config
from slabtrack.dynamics.passage import run_passage, track_and_basis
from slabtrack.dynamics.receivers import receiver_functionals
from slabtrack.fe.elements.beam import rail_point_weights
from slabtrack.fe.model import rail_section

SLOW = {"vehicle": {"type": "moving_load", "moving_load": 1.0e5}, "irregularity": {"random": False},
        "simulation": {"speed": 2.0, "duration": 0.6, "time_step": 1e-4, "run_in": 0.3, "eta_stride": 50,
                       "evaluation": "whole"}}
ALL_2D = ["rail_displacement", "panel_displacement", "panel_moment_x", "roadbed_displacement", "roadbed_moment_x"]


def _cfg(tmp_path, model: str, receivers: list[dict], **extra):
    over = {"track": {"layout": {"n_seats": 24, "shell_panels": 1}},
            "modal": {"cache_dir": str(tmp_path / "cache")}, **SLOW, "output": {"receivers": receivers}}
    over["simulation"] = dict(SLOW["simulation"], model=model)
    for k, v in extra.items():
        over[k] = v | ({"cache_dir": str(tmp_path / "cache")} if k == "modal" else {})
    return load_config(overrides=over)


def _assert_static(track, cfg, p, fs, steps) -> None:
    """Every recorded quantity at ``steps`` equals the static solve: 10⁻⁹ of its peak at t = 0 (the static
    start), 5·10⁻³ later (the dynamic part of the slow passage)."""
    rc = p.receivers
    for s in steps:
        ref = _static_reference(track, cfg, p, s, fs)
        for k, fu in enumerate(fs):
            if fu.quantity not in cfg.output.receivers[fu.receiver].quantities:
                continue  # b's rail deflection: only differentiated to its acceleration
            got = rc.values[fu.quantity][s, fu.receiver]
            peak = np.nanmax(np.abs(rc.values[fu.quantity][:, fu.receiver]))
            assert abs(got - ref[k]) <= (1e-9 if s == 0 else 5e-3) * peak, (s, fu.quantity, got, ref[k])


def _static_reference(track, cfg, passage, sample: int, functionals) -> np.ndarray:
    """c · K⁻¹ f for the contact forces of the passage at saved sample ``sample``."""
    i = int(np.searchsorted(passage.t, passage.t_eta[sample] - 1e-12))
    rs = rail_section(track, cfg)
    f = np.zeros(track.n_dofs)
    for j in range(passage.contact_x.shape[1]):
        rl = track.rails[int(passage.contact_rail[j])]
        nodes, N = rail_point_weights(rl.x, passage.contact_x[i, j:j + 1], rs.EI, rs.kappa_GA)
        a, b = nodes[0]
        for d, n in zip((rl.w_dofs[a], rl.theta_dofs[a], rl.w_dofs[b], rl.theta_dofs[b]), N[0], strict=True):
            if d >= 0:
                f[d] += n * passage.contact_force[i, j]
    q = sla.splu(track.K.tocsc()).solve(f)
    return np.array([fu.coef @ q[fu.dofs] for fu in functionals])


@pytest.fixture(scope="module")
def slow_2d(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rec2d")
    cfg = _cfg(tmp, "2d", [{"x": 5.7, "name": "a", "quantities": ALL_2D},
                           {"x": 6.0, "name": "b", "quantities": ["panel_moment_x", "rail_acceleration"]}])
    track, basis = track_and_basis(cfg, "uncracked", "2d")
    p = run_passage(cfg, "C", 2.0, 1, "uncracked", "2d", track_basis=(track, basis))
    return cfg, track, p


def test_slow_load_2d_matches_static_fe_solve(slow_2d):
    """Reference: the static FE solve K⁻¹ f of the 2D model.  At t = 0 (static start) 10⁻⁹; later
    within 5·10⁻³ of each quantity's peak (measured ≤ 1.2·10⁻³ at receiver a: the dynamic part at
    2 m/s; without the static correction the rail deflection and the panel moment are off by up to
    2.3 % of their peaks, so the correction is what makes this hold)."""
    cfg, track, p = slow_2d
    rc = p.receivers
    fs = receiver_functionals(track, cfg)
    assert {f.quantity for f in fs} == set(ALL_2D)
    assert np.all(np.isfinite(rc.values["rail_acceleration"][:, 1]))
    _assert_static(track, cfg, p, fs, range(rc.t.size))
    # the load passes x = 5.7 m: a sagging moment there, near the largest of the run
    a = rc.values["panel_moment_x"][:, 0]
    x_load = p.contact_x[np.searchsorted(p.t, rc.t - 1e-12), 0]
    k = int(np.argmin(np.abs(x_load - 5.7)))
    assert a[k] > 0 and a[k] == pytest.approx(a.max(), rel=0.05)
    assert np.all(np.isnan(rc.values["panel_displacement"][:, 1]))  # b does not record it


def test_receiver_output_saved_and_summarised(slow_2d, tmp_path):
    """The histories go to the passage's netCDF (one variable per quantity, NaN where a receiver does
    not record it) and the summary lists only what each receiver records."""
    from slabtrack.io.results import read_netcdf

    _, _, p = slow_2d
    path = p.save(tmp_path / "p.nc")
    ds = read_netcdf(path)
    assert list(ds["receiver"].values) == ["a", "b"]
    np.testing.assert_array_equal(ds["receiver_panel_moment_x"].values, p.receivers.values["panel_moment_x"])
    assert ds["receiver_panel_moment_x"].attrs["units"] == "N*m/m"
    summ = p.receivers.summary()
    assert set(summ["b"]) == {"max_panel_moment_x", "min_panel_moment_x", "max_rail_acceleration",
                              "min_rail_acceleration"}
    p.plot(tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 0


TINY3D = {"track": {"layout": {"n_seats": 12, "seats_per_panel": 4, "shell_panels": 1},
                    "mesh": {"element_size": 0.65, "rail_elements_per_bay": 2}},
          "modal": {"method": "dense", "dense_max_dofs": 20000}}


@pytest.fixture(scope="module")
def slow_3d(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rec3d")
    recs = [{"x": 3.9, "y": 0.75, "name": "rail", "quantities": ["panel_displacement", "panel_moment_x",
                                                                 "panel_moment_y", "rail_displacement"]},
            {"x": 3.9, "y": 0.0, "name": "centre", "quantities": ["panel_moment_y", "roadbed_moment_x",
                                                                  "roadbed_displacement"]}]
    over = {**TINY3D, **SLOW, "modal": dict(TINY3D["modal"], cache_dir=str(tmp / "cache")),
            "simulation": dict(SLOW["simulation"], model="3d", duration=1.0, run_in=0.5),
            "output": {"receivers": recs}}
    cfg = load_config(overrides=over)
    track, basis = track_and_basis(cfg, "uncracked", "3d")
    p = run_passage(cfg, "C", 2.0, 1, "uncracked", "3d", track_basis=(track, basis))
    return cfg, track, p


def test_slow_load_3d_matches_static_fe_solve(slow_3d):
    """Reference: the static FE solve K⁻¹ f of the 3D shell model (two rails loaded): 10⁻⁹ at t = 0,
    5·10⁻³ of each quantity's peak later (the dynamic part at 2 m/s)."""
    cfg, track, p = slow_3d
    rc = p.receivers
    fs = receiver_functionals(track, cfg)
    _assert_static(track, cfg, p, fs, (0, rc.t.size // 2, rc.t.size - 1))


def test_shell_receiver_at_a_gauss_point_equals_the_stress_recovery(slow_3d):
    """Reference: ``stress.recovery.shell_recovery(points="gauss")`` (the stress path's resultants):
    a receiver at a panel Gauss point reads that point's M_xx and M_yy of any displacement state."""
    from slabtrack.stress.recovery import COMPONENTS, shell_recovery

    cfg, track, _ = slow_3d
    rec = shell_recovery(track, "gauss", ("panel",))
    pt = int(np.argmin(np.abs(rec.xyz[:, 0] - 3.9) + np.abs(rec.xyz[:, 1] - 0.5)))
    x, y = rec.xyz[pt, :2]
    c = cfg.updated({"output": {"receivers": [{"x": float(x), "y": float(y),
                                               "quantities": ["panel_moment_x", "panel_moment_y"]}]}})
    fs = receiver_functionals(track, c)
    q = np.random.default_rng(3).standard_normal(track.n_dofs)
    R = rec.resultants(q)[pt]
    assert fs[0].coef @ q[fs[0].dofs] == pytest.approx(R[COMPONENTS.index("Mxx")], rel=1e-10)
    assert fs[1].coef @ q[fs[1].dofs] == pytest.approx(R[COMPONENTS.index("Myy")], rel=1e-10)


def test_2d_and_3d_panel_response_agree_in_sign_and_magnitude(slow_3d, tmp_path):
    """Cross-check of two models of the same track (C25/30 design defaults, 12 seats): the panel
    deflection under the rail at the load and the sagging M_x there have the same sign in the 2D beam
    model and the 3D shell model, and agree within a factor 2 (deflection) and 3 (moment: the 2D value
    is the width average, the 3D one the value under the rail)."""
    cfg3, _, p3 = slow_3d
    over = {"track": TINY3D["track"], **SLOW, "modal": {"cache_dir": str(tmp_path / "cache")},
            "simulation": dict(SLOW["simulation"], model="2d", duration=1.0, run_in=0.5),
            "output": {"receivers": [{"x": 3.9, "quantities": ["panel_displacement", "panel_moment_x"]}]}}
    cfg2 = load_config(overrides=over)
    p2 = run_passage(cfg2, "C", 2.0, 1, "uncracked", "2d")
    w2, m2 = p2.receivers.values["panel_displacement"][:, 0], p2.receivers.values["panel_moment_x"][:, 0]
    w3, m3 = p3.receivers.values["panel_displacement"][:, 0], p3.receivers.values["panel_moment_x"][:, 0]
    assert p2.receivers.t.size == p3.receivers.t.size
    k = int(np.argmax(w3))
    assert w2[k] > 0 and w3[k] > 0 and 0.5 < w2[k] / w3[k] < 2.0
    assert m2[k] > 0 and m3[k] > 0 and 1 / 3 < m2[k] / m3[k] < 3.0


def test_panel_receivers_in_the_stress_path(slow_3d):
    """``slabtrack stress`` builds its own basis (``stress.analysis.stress_setup``, with the per-mode
    resultants); with receivers it keeps their DOFs too, and the passage over it gives the receiver
    histories of the passage over ``track_and_basis`` (the same modes: 10⁻⁶ of each peak)."""
    from slabtrack.stress.analysis import stress_setup

    cfg, _, p = slow_3d
    track, _, basis = stress_setup(cfg, "uncracked")
    q = run_passage(cfg, "C", 2.0, 1, "uncracked", "3d", track_basis=(track, basis))
    for name, ref in p.receivers.values.items():
        got = q.receivers.values[name]
        peak = np.nanmax(np.abs(ref))
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * peak, equal_nan=True, err_msg=name)


def test_stress_field_saves_the_receivers(slow_3d, tmp_path):
    """``stress_analysis`` keeps the passage's receiver histories on the field and writes them to
    stress_field.nc beside the maxima (the same values as the passage's own netCDF)."""
    from slabtrack.io.results import read_netcdf
    from slabtrack.stress.analysis import stress_analysis

    cfg, _, p = slow_3d
    f = stress_analysis(cfg, track_class="C", speed=2.0, seed=1, frames=0)
    ds = read_netcdf(f.to_netcdf(tmp_path / "stress_field.nc"))
    for name, ref in p.receivers.values.items():
        peak = np.nanmax(np.abs(ref))
        np.testing.assert_allclose(ds[f"receiver_{name}"].values, ref, rtol=0, atol=1e-6 * peak, equal_nan=True)
    assert "max_sigma1" in ds
