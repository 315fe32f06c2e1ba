"""Time-varying stress fields on a tiny 3D track (slabtrack.stress.superposition).

References:
* direct Newmark (β = ¼, γ = ½) integration of the full FE matrices under the same contact forces
  (an independent time integrator, no modes): with all modes kept the modal superposition must
  agree to the Newmark discretisation error (h = 2·10⁻⁵ s);
* the maxima must equal the maxima of the full history (same superposition, brute force);
* static-correction property: with all modes kept the residual flexibility vanishes; with a
  truncated basis the correction must move the stresses towards the direct reference;
* mirror symmetry of the track about y = 0 under equal loads on both rails.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.config import load_config
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import generate
from slabtrack.dynamics.loads import rail_load_matrix
from slabtrack.dynamics.vehicle import build_bogie
from slabtrack.fe.model import RailSection
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal import modal_basis
from slabtrack.stress import superposition as sup
from slabtrack.stress.recovery import principal_max, shell_recovery, surface_stresses

TINY = {"track": {"layout": {"n_seats": 12, "seats_per_panel": 4, "shell_panels": 1},
                  "mesh": {"element_size": 1.3, "rail_elements_per_bay": 1}},
        "modal": {"method": "dense", "all_modes": True, "dense_max_dofs": 5000}}


def _passage(cfg, model, basis):
    veh = build_bogie(cfg.vehicle)
    geo = RunGeometry(speed=250 / 3.6, x_start=1.5, duration=0.04, time_step=2e-5, eta_stride=5)
    irr = generate(cfg.irregularity, seed=1, track_class="C", speed=geo.speed, n_rails=2, scale_range=(0.0, 7.8),
                   scaling="sample")  # the profile this test was designed with
    return simulate_modal(basis, veh, irr, geo, rail_section=RailSection(cfg.track.rail.EI, cfg.track.rail.kappa_GA),
                          rail_y=[r.y for r in model.rails], backend="numpy")


@pytest.fixture(scope="module")
def tiny():
    cfg = load_config(None, TINY)
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    basis = modal_basis(model, cfg.modal, cache=False, extras=rec.modal_extras(np.float64), extras_key=rec.extras_key)
    passage = _passage(cfg, model, basis)
    t, Rd = sup.direct_history(model, rec, passage, rail_EI=cfg.track.rail.EI, rail_kappa_GA=cfg.track.rail.kappa_GA)
    return cfg, model, rec, basis, passage, Rd


def test_modal_superposition_matches_direct_integration(tiny):
    """All modes kept: modal stress resultants = direct Newmark resultants (to 2·10⁻³ of each
    component's peak; the difference is Newmark's O(h²) error)."""
    cfg, model, rec, basis, passage, Rd = tiny
    Rm = sup.superpose_history(basis, passage)
    assert Rm.shape == Rd.shape
    for c in range(6):
        scale = np.abs(Rd[..., c]).max()
        assert np.abs(Rm[..., c] - Rd[..., c]).max() < 2e-3 * scale
    # the panel moments are not trivial: a loaded panel under two 84 kN wheels
    assert np.abs(Rd[..., 3]).max() > 1e3


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_maxima_equal_history_maxima(tiny, backend):
    """Blocked maxima (fused numba kernel and NumPy reduction) = brute-force maxima of the whole
    history (float64, no window)."""
    cfg, model, rec, basis, passage, _ = tiny
    R = sup.superpose_history(basis, passage)  # (n_t, n_pts, 6)
    mx = sup.superpose_maxima(rec, basis, passage, window_margin=None, dtype=np.float64, chunk=37,
                              backend=backend)
    np.testing.assert_allclose(mx.max_Mxx, R[..., 3].max(axis=0), rtol=1e-10, atol=1e-6)
    np.testing.assert_allclose(mx.min_Myy, R[..., 4].min(axis=0), rtol=1e-10, atol=1e-6)
    s = surface_stresses(np.moveaxis(R, 0, 2), rec.thickness)  # (n_pts, 2, 3, n_t)
    s1 = np.maximum(principal_max(*s[:, 0].transpose(1, 0, 2)), principal_max(*s[:, 1].transpose(1, 0, 2)))
    np.testing.assert_allclose(mx.max_sigma1, s1.max(axis=1), rtol=1e-10, atol=1e-3)
    # float32 arithmetic and the 3 m time window change the global maxima by < 10⁻⁴
    m32 = sup.superpose_maxima(rec, basis, passage, window_margin=3.0, dtype=np.float32, backend=backend)
    for a, b in ((m32.max_Mxx, mx.max_Mxx), (m32.max_sigma1, mx.max_sigma1)):
        assert a.max() == pytest.approx(b.max(), rel=1e-4)
    # the time of the maximum is a sample time
    assert np.all(np.isin(mx.t_max_Mxx, passage.t))


def test_static_correction_vanishes_with_all_modes(tiny):
    """Residual flexibility of a complete basis is zero: R_res ≈ 0 against the static response."""
    cfg, model, rec, basis, passage, _ = tiny
    rd = sup.shell_zone_rail_dofs(model, 0.5)
    R_res = sup.static_correction_operator(model, rec, basis, rd)
    B = np.zeros((model.n_dofs, rd.size))
    B[rd, np.arange(rd.size)] = 1.0
    Rs = rec.resultants(sla.splu(model.K.tocsc()).solve(B))
    assert np.abs(R_res).max() < 1e-6 * np.abs(Rs).max()


def test_static_correction_improves_truncated_basis(tiny):
    """Truncated basis (the paper's 1000 Hz cut): the static correction makes the initial (static)
    state exact and brings the moment histories closer to the direct Newmark reference driven by
    the same contact forces.  (With a cut far inside the excitation band, e.g. 150 Hz, the dropped
    modes respond dynamically and a static correction cannot help — not tested.)"""
    cfg0, model, rec, _, _, _ = tiny
    cfg = cfg0.updated({"modal": {"all_modes": False, "fmax": 1000.0}})
    basis = modal_basis(model, cfg.modal, cache=False, extras=rec.modal_extras(np.float64), extras_key=rec.extras_key)
    passage = _passage(cfg, model, basis)
    _, Rd = sup.direct_history(model, rec, passage, rail_EI=cfg.track.rail.EI, rail_kappa_GA=cfg.track.rail.kappa_GA)
    rd = sup.shell_zone_rail_dofs(model, 10.0)  # every rail node of the tiny track
    idx = sup.passage_samples(passage)
    corr = (sup.static_correction_operator(model, rec, basis, rd),
            rail_load_matrix(model, passage, idx, rd, cfg.track.rail.EI, cfg.track.rail.kappa_GA))
    R0 = sup.superpose_history(basis, passage)
    R1 = sup.superpose_history(basis, passage, correction=corr)
    assert basis.n_modes < model.n_dofs
    for c in (3, 4):
        scale = np.abs(Rd[..., c]).max()
        e0 = np.abs(R0[..., c] - Rd[..., c]).max()
        e1 = np.abs(R1[..., c] - Rd[..., c]).max()
        assert e1 < 0.6 * e0
        assert np.abs(R1[0, :, c] - Rd[0, :, c]).max() < 1e-8 * scale
    # and the corrected maxima path gives the same as the corrected history
    mx = sup.superpose_maxima(rec, basis, passage, window_margin=None, dtype=np.float64, correction=corr)
    np.testing.assert_allclose(mx.max_Myy, R1[..., 4].max(axis=0), rtol=1e-9, atol=1e-6)


def test_track_symmetric_about_centre_line(tiny):
    """Equal static loads on both rails at the same x: M_xx, M_yy mirror-symmetric in y."""
    cfg, model, rec, *_ = tiny
    f = np.zeros(model.n_dofs)
    for rl in model.rails:
        i = int(np.argmin(np.abs(rl.x - 3.9)))
        f[rl.w_dofs[i]] = 1e5
    u = sla.spsolve(model.K.tocsc(), f)
    R = rec.resultants(u)
    key = {(round(x, 6), round(y, 6), round(z, 6)): i for i, (x, y, z) in enumerate(rec.xyz)}
    mirror = np.array([key[(round(x, 6), round(-y, 6), round(z, 6))] for x, y, z in rec.xyz])
    scale = np.abs(R[:, 3:5]).max()
    assert np.abs(R[:, 3:5] - R[mirror, 3:5]).max() < 1e-7 * scale


def test_refined_maxima_equal_brute_force_on_the_passage(tiny):
    """Coarse-to-fine maxima (every 4th saved step: 2.5 kHz, above the Nyquist rate of the 1000 Hz
    modal band) = the brute-force maxima of the same passage (float64, no window)."""
    cfg, model, rec, basis, passage, _ = tiny
    kw = {"window_margin": None, "dtype": np.float64}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    got = sup.superpose_maxima(rec, basis, passage, method="refine", coarse_stride=4, **kw)
    for name in ("max_Mxx", "min_Mxx", "max_Myy", "min_Myy", "max_sigma1"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=1e-12, atol=1e-9)
    # "headline": the maxima per point type (panel; roadbed if recovered) are the brute force's too
    head = sup.superpose_maxima(rec, basis, passage, method="headline", coarse_stride=4, **kw)
    panel = rec.point_panel >= 0
    for sel in (panel, ~panel):
        if sel.any():
            for name, red in (("max_Mxx", np.max), ("min_Mxx", np.min), ("max_Myy", np.max), ("min_Myy", np.min),
                              ("max_sigma1", np.max)):
                assert red(getattr(head, name)[sel]) == pytest.approx(red(getattr(ref, name)[sel]), rel=1e-12)
