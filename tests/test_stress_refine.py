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
