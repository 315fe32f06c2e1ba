"""Low-rank coarse pass of the stress maxima (slabtrack.stress.lowrank, ``coarse_rank_tol``).

References: matrices of known singular values (the rank the tolerance selects), the residual computed
directly in float64, the Cauchy–Schwarz inequality |e_i·x| ≤ ‖e_i‖‖x‖ checked on random coordinates,
σ_I recomputed from perturbed plane-stress components, and the brute-force maxima over every saved step
(``method="brute"``) of band-limited signals (tests/test_stress_refine.py) and of the tiny 3D track's
passage.
"""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.stress import lowrank as lr
from slabtrack.stress import superposition as sup
from slabtrack.stress.recovery import principal_max
from slabtrack.stress.refinement import interval_estimates
from test_stress_refine import _band_limited_case, _type_maxima


def _spectrum_matrix(m: int, n: int, s: np.ndarray, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    U = np.linalg.qr(rng.standard_normal((m, s.size)))[0]
    V = np.linalg.qr(rng.standard_normal((n, s.size)))[0]
    return ((U * s) @ V.T).astype(np.float32)


@pytest.mark.parametrize("sketch", [lr.SKETCH, 64])  # rows within the sketch (exact range) and the range finder
def test_rank_follows_the_tolerance_and_the_residuals_are_the_true_ones(sketch):
    """Singular values 10^(−j/8): the rank is the number of σ_j above tol·σ_1 (±1 for the float32 rows and
    the sketch), and the returned residual norms are those of A − L W recomputed in float64."""
    m, n = 150, 120
    s = 10.0 ** (-np.arange(60) / 8.0)
    A = _spectrum_matrix(m, n, s)
    scale = np.ones(m)
    L, W, res = lr.compress(A, scale, 1e-4, np.random.default_rng(1), sketch=sketch)
    assert L is not None and abs(W.shape[0] - np.count_nonzero(s > 1e-4)) <= 1
    E = A.astype(np.float64) - L.astype(np.float64) @ W.astype(np.float64)
    np.testing.assert_allclose(res, np.linalg.norm(E, axis=1), rtol=1e-3, atol=1e-7 * np.abs(A).max())
    assert res.max() < 1e-3 * np.linalg.norm(A, axis=1).max()


def test_full_rank_rows_are_kept_whole():
    """A random (full-rank) group gains nothing from a factorisation: it keeps its rows."""
    A = np.random.default_rng(2).standard_normal((60, 40)).astype(np.float32)
    L, W, res = lr.compress(A, np.ones(60), 1e-6, np.random.default_rng(0))
    assert L is None and W is None and not res.any()


def test_error_bounds_hold_for_moments_and_principal_stresses():
    """The bounds of ``GroupOperators.errors`` hold for every point, quantity and random x: M_xx, M_yy
    by Cauchy–Schwarz, σ_I of both faces recomputed from the approximate components."""
    rng = np.random.default_rng(3)
    n_p, n = 40, 90
    s = 10.0 ** (-np.arange(45) / 6.0)
    A = _spectrum_matrix(n_p * 6, n, s, seed=4) * 1e4
    t = rng.uniform(0.15, 0.25, n_p)
    scale = np.stack([1 / t] * 3 + [6 / t**2] * 3, axis=1).ravel()
    L, W, res = lr.compress(A, scale, 1e-3, rng)
    ops = lr.GroupOperators([np.arange(n_p)], [L], [W], res.reshape(n_p, 6), 1e-3)
    X = rng.standard_normal((n, 200))
    exact = (A.astype(np.float64) @ X).reshape(n_p, 6, -1)
    approx = (L.astype(np.float64) @ (W.astype(np.float64) @ X)).reshape(n_p, 6, -1)
    err = ops.errors(0, 1 / t, 6 / t**2, float(np.linalg.norm(X, axis=0).max()))
    for i, c in ((0, 3), (2, 4)):
        assert np.all(np.abs(exact[:, c] - approx[:, c]).max(axis=1) <= err[:, i])
    def sigma1(R, sg):
        a, b = (1 / t)[:, None], (6 / t**2)[:, None]
        return principal_max(R[:, 0] * a + sg * R[:, 3] * b, R[:, 1] * a + sg * R[:, 4] * b,
                             R[:, 2] * a + sg * R[:, 5] * b)

    for i, sg in ((4, -1.0), (5, 1.0)):
        assert np.all(np.abs(sigma1(exact, sg) - sigma1(approx, sg)).max(axis=1) <= err[:, i])
    assert err.max() > 0  # the case is truncated: the bounds are not vacuous zeros


def test_widened_estimates_bound_those_of_the_exact_samples():
    """Samples perturbed by at most e: the widened upper estimates ≥ those of the exact samples and the
    lowered largest samples ≤ the exact ones (interval_estimates, numpy and numba paths alike)."""
    rng = np.random.default_rng(5)
    n_p, n_c = 33, 40
    Rc = rng.standard_normal((n_p, 6, n_c)) * 1e3
    t_inv, t_inv6 = np.full(n_p, 5.0), np.full(n_p, 150.0)
    starts = np.arange(0, n_p, 16)
    exact_u, exact_q, _ = interval_estimates(Rc, t_inv, t_inv6, 2.0, starts, own=False)
    e_comp = 0.5  # per resultant component
    noisy = Rc + rng.uniform(-e_comp, e_comp, Rc.shape)
    e_s = (1 + np.sqrt(2)) * (e_comp * 5.0 + e_comp * 150.0)
    err = np.tile([e_comp, e_comp, e_comp, e_comp, e_s, e_s], (n_p, 1))
    for fused in (False, True):
        u, q, _ = interval_estimates(noisy, t_inv, t_inv6, 2.0, starts, own=False, errors=err, fused=fused)
        assert np.all(u >= exact_u) and np.all(q <= exact_q)


@pytest.fixture(autouse=True)
def _small_models_too(monkeypatch):
    """These cases are far below the size from which production uses the low-rank pass."""
    monkeypatch.setattr(sup, "MIN_ENTRIES", 0)


def test_small_models_keep_the_full_operator():
    """Below ``MIN_ENTRIES`` (the build would cost more than it saves) the coarse pass uses the full rows."""
    rec, basis, passage = _low_rank_case(seed=10)
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2, "method": "headline"}
    full = sup.superpose_maxima(rec, basis, passage, **kw)
    sup.MIN_ENTRIES = basis.extras[sup.EXTRAS_NAME].size + 1  # restored by the fixture
    small = sup.superpose_maxima(rec, basis, passage, coarse_rank_tol=1e-6, **kw)
    assert small.flops == full.flops


def _low_rank_case(seed: int, n_pts: int = 30, n_real: int = 200, rank: int = 8):
    """The band-limited case of tests/test_stress_refine.py with low-rank resultants (rank 8 plus 10⁻⁵ noise)."""
    rec, basis, passage = _band_limited_case(300.0, n_real=n_real, seed=seed)
    rng = np.random.default_rng(seed + 100)
    S = np.einsum("pcr,rm->pcm", rng.standard_normal((n_pts, 6, rank)), rng.standard_normal((rank, n_real))) * 1e3
    S += 1e-5 * np.abs(S).max() * rng.standard_normal(S.shape)
    basis.extras[sup.EXTRAS_NAME] = S
    rec.point_panel[20:] = -1
    return rec, basis, passage


@pytest.mark.parametrize("stride", [2, 4])
def test_low_rank_headline_equals_brute_force_per_point_type(stride):
    """With the low-rank coarse pass the type maxima are still the brute force's (the exactly evaluated
    intervals use the full rows), each point keeps a lower bound of its maximum, and the coarse pass is
    cheaper than with the full operator."""
    rec, basis, passage = _low_rank_case(seed=6)
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2}
    ref = sup.superpose_maxima(rec, basis, passage, method="brute", **kw)
    full = sup.superpose_maxima(rec, basis, passage, method="headline", coarse_stride=stride, **kw)
    got = sup.superpose_maxima(rec, basis, passage, method="headline", coarse_stride=stride, coarse_rank_tol=1e-6,
                               **kw)
    panel = rec.point_panel >= 0
    want, have = _type_maxima(ref, panel), _type_maxima(got, panel)
    for k in want:
        assert have[k] == pytest.approx(want[k], rel=1e-12), k
    assert np.all(got.max_Mxx <= ref.max_Mxx) and np.all(got.max_sigma1 <= ref.max_sigma1 * (1 + 1e-12))
    assert np.all(got.min_Myy >= ref.min_Myy)
    assert got.flops < full.flops


def test_operators_are_cached_next_to_mapped_resultants(tmp_path):
    """Mapped resultants (as in the modal cache): the operators go to a side file next to them and a later
    call reads them back identically; an unreadable side file is rebuilt, never an error."""
    rec, basis, passage = _low_rank_case(seed=7)
    S = basis.extras[sup.EXTRAS_NAME].astype(np.float32)
    np.save(tmp_path / "modal-k.stress_resultants.npy", S)
    basis.extras[sup.EXTRAS_NAME] = np.load(tmp_path / "modal-k.stress_resultants.npy", mmap_mode="r")
    kw = {"window_margin": None, "dtype": np.float32, "panel_length": 5.2, "method": "headline",
          "coarse_rank_tol": 1e-6}
    a = sup.superpose_maxima(rec, basis, passage, **kw)
    side = list(tmp_path.glob("modal-k.stress_resultants.coarse-*.npz"))
    assert len(side) == 1
    lr._MEMO.clear()
    b = sup.superpose_maxima(rec, basis, passage, **kw)
    np.testing.assert_array_equal(a.max_sigma1, b.max_sigma1)
    side[0].write_bytes(b"not an npz")
    lr._MEMO.clear()
    c = sup.superpose_maxima(rec, basis, passage, **kw)
    np.testing.assert_array_equal(a.max_Mxx, c.max_Mxx)
    assert np.load(side[0])["residual"].shape == (rec.n_points, 6)


def test_two_bases_of_one_geometry_get_their_own_operators():
    """Two bases with the same shapes, groups and thicknesses (e.g. two concrete classes of one design) in one
    process: each gets the operators of its own resultants (the in-process memo names the resultants too)."""
    rec, basis_a, passage = _low_rank_case(seed=8)
    _, basis_b, _ = _low_rank_case(seed=9)
    kw = {"window_margin": None, "dtype": np.float64, "panel_length": 5.2, "method": "headline",
          "coarse_rank_tol": 1e-6}
    sup.superpose_maxima(rec, basis_a, passage, **kw)
    after_a = sup.superpose_maxima(rec, basis_b, passage, **kw)
    lr._MEMO.clear()
    fresh = sup.superpose_maxima(rec, basis_b, passage, **kw)
    np.testing.assert_array_equal(after_a.max_Mxx, fresh.max_Mxx)
    np.testing.assert_array_equal(after_a.max_sigma1, fresh.max_sigma1)
