"""Coarse-to-fine stress maxima (slabtrack.stress.superposition, ``method="refine"``).

Reference: the brute-force maxima over every saved step (``method="brute"``, the production path
before the refinement), on signals that the coarse samples resolve (sums of sinusoids well below
the coarse Nyquist rate) and on the real passage of a tiny 3D track (tests/test_stress_dynamic.py).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from slabtrack.stress import superposition as sup


def _band_limited_case(f_band: float, n_real: int = 40, n_t: int = 1200, seed: int = 0):
    rng = np.random.default_rng(seed)
    dt = 1e-4
    t = np.arange(n_t) * dt
    f = rng.uniform(0.0, f_band, (n_real, 6))
    ph = rng.uniform(0, 2 * np.pi, (n_real, 6))
    amp = rng.standard_normal((n_real, 6)) / (1 + np.arange(6))
    X = np.einsum("rk,rkt->rt", amp, np.cos(2 * np.pi * f[:, :, None] * t + ph[:, :, None]))
    n_pts = 30
    xyz = np.column_stack([np.linspace(0.0, 5.0, n_pts), np.zeros(n_pts), np.zeros(n_pts)])
    rec = SimpleNamespace(n_points=n_pts, xyz=xyz, point_panel=np.zeros(n_pts, dtype=int),
                          thickness=np.full(n_pts, 0.19))
    S = rng.standard_normal((n_pts, 6, n_real)) * 1e3
    basis = SimpleNamespace(extras={sup.EXTRAS_NAME: S}, projection=np.eye(n_real, dtype=complex),
                            weight=np.ones(n_real))
    passage = SimpleNamespace(eta=X.T.astype(complex), t_eta=t, t=t, contact_x=np.full((n_t, 1), 2.5))
    return rec, basis, passage


@pytest.mark.parametrize("stride", [2, 4, 6])
def test_refined_maxima_equal_brute_force_for_band_limited_signals(stride):
    """Every coarse interval whose curvature estimate can reach the coarse maximum is evaluated
    exactly, so all maxima (±M_xx, ±M_yy, σ_I) equal the brute-force ones; fewer steps are
    evaluated.  Signals below 300 Hz, coarse rates 5000 / 2500 / 1667 Hz."""
    f_band = 300.0
    rec, basis, passage = _band_limited_case(f_band)
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    got = sup.superpose_maxima(rec, basis, passage, method="refine", coarse_stride=stride, **kw)
    for name in ("max_Mxx", "min_Mxx", "max_Myy", "min_Myy", "max_sigma1"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=1e-12, atol=0)
    assert ref.refine_fraction == 1.0 and got.refine_fraction < 1.0
    if stride <= 4:
        assert got.flops < ref.flops


def test_refinement_never_exceeds_and_a_huge_safety_is_brute_force():
    """The refined maxima are maxima over a subset of the steps (≤ brute force at every point, even
    for signals the coarse samples alias: 2000 Hz content at a 1667 Hz coarse rate); with a huge
    safety factor every interval is a candidate and the result is the brute force."""
    rec, basis, passage = _band_limited_case(2000.0, seed=1)
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    low = sup.superpose_maxima(rec, basis, passage, method="refine", coarse_stride=6, refine_safety=1.0, **kw)
    assert np.all(low.max_Mxx <= ref.max_Mxx) and np.all(low.max_sigma1 <= ref.max_sigma1)
    wide = sup.superpose_maxima(rec, basis, passage, method="refine", coarse_stride=6, refine_safety=1e9, **kw)
    np.testing.assert_array_equal(wide.max_Myy, ref.max_Myy)
    assert wide.refine_fraction == 1.0


def test_unknown_method_is_rejected():
    rec, basis, passage = _band_limited_case(100.0)
    with pytest.raises(ValueError, match="method"):
        sup.superpose_maxima(rec, basis, passage, method="fast")


def _type_maxima(mx, panel):
    """Largest ±M_xx, ±M_yy and σ_I of each face per point type (what ``StressField.summary`` reads)."""
    out = {}
    for name, sel in (("panel", panel), ("roadbed", ~panel)):
        if not sel.any():
            continue
        out |= {f"{name}_max_Mxx": mx.max_Mxx[sel].max(), f"{name}_min_Mxx": mx.min_Mxx[sel].min(),
                f"{name}_max_Myy": mx.max_Myy[sel].max(), f"{name}_min_Myy": mx.min_Myy[sel].min()}
        for face in (0, 1):
            s = sel & (mx.face_sigma1 == face)
            out[f"{name}_sigma1_face{face}"] = mx.max_sigma1[s].max() if s.any() else -np.inf
    return out


def _two_types(case):
    """The band-limited case with its last third of points made roadbed points (a second type)."""
    rec, basis, passage = case
    rec.point_panel[20:] = -1
    return rec, basis, passage


@pytest.mark.parametrize("stride", [2, 4, 6])
def test_headline_maxima_equal_brute_force_per_point_type(stride):
    """``method="headline"`` evaluates exactly only the intervals that can hold a point type's maximum:
    the maxima per type and quantity (panel and roadbed ±M_xx, ±M_yy, σ_I) equal the brute-force ones,
    with fewer exact steps than "refine"; every per-point value is a maximum over a subset of the steps
    (≤ the brute force) and at least the coarse samples' (≥ the brute force of the coarse steps)."""
    rec, basis, passage = _two_types(_band_limited_case(300.0, seed=2))
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    fine = sup.superpose_maxima(rec, basis, passage, method="refine", coarse_stride=stride, **kw)
    got = sup.superpose_maxima(rec, basis, passage, method="headline", coarse_stride=stride, **kw)
    panel = rec.point_panel >= 0
    want, have = _type_maxima(ref, panel), _type_maxima(got, panel)
    assert set(have) == set(want)
    for k in want:
        assert have[k] == pytest.approx(want[k], rel=1e-12), k
    assert np.all(got.max_sigma1 <= ref.max_sigma1 * (1 + 1e-12)) and np.all(got.max_Mxx <= ref.max_Mxx)
    assert np.all(got.min_Myy >= ref.min_Myy)
    coarse = sup.superpose_maxima(rec, basis, SimpleNamespace(
        eta=passage.eta[::stride], t_eta=passage.t_eta[::stride], t=passage.t[::stride],
        contact_x=passage.contact_x[::stride]), method="brute", **kw)
    assert np.all(got.max_Mxx >= coarse.max_Mxx) and np.all(got.max_sigma1 >= coarse.max_sigma1 * (1 - 1e-12))
    assert got.n_exact_steps < fine.n_exact_steps


def test_headline_with_a_huge_safety_is_brute_force():
    """With a huge safety factor every interval reaches every threshold: "headline" = the brute force
    at every point."""
    rec, basis, passage = _two_types(_band_limited_case(2000.0, seed=3))
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    got = sup.superpose_maxima(rec, basis, passage, method="headline", coarse_stride=6, refine_safety=1e9, **kw)
    for name in ("max_Mxx", "min_Mxx", "max_Myy", "min_Myy", "max_sigma1"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
