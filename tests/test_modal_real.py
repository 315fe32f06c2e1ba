"""Real modes by spectrum slicing (docs/modal.md, Real modes).

References: LAPACK dense generalized eigensolver (scipy.linalg.eigh) on the same matrices —
independent of the Lanczos/slicing code; Sylvester's law of inertia (dense eigenvalue counts)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from slabtrack.errors import NumericalCheckError
from slabtrack.fe.track2d import build_regression_track2d
from slabtrack.modal.factor import _pardiso_available, sturm_count
from slabtrack.modal.real import check_m_orthonormal, real_modes

pytestmark = pytest.mark.usefixtures("one_blas_thread")

needs_pardiso = pytest.mark.skipif(not _pardiso_available(), reason="pypardiso (MKL) not installed")


@pytest.fixture(scope="module")
def track():
    return build_regression_track2d()


@pytest.fixture(scope="module")
def dense_eigs(track):
    return la.eigh(track.K.toarray(), track.M.toarray(), eigvals_only=True)


@pytest.mark.parametrize(
    "per_slice, lanczos, backend",
    [
        (20, "arpack", "superlu"),
        (45, "arpack", "auto"),
        pytest.param(40, "block", "pardiso", marks=needs_pardiso),
        (300, "block", "superlu"),
    ],
)
def test_sliced_equals_dense(track, dense_eigs, per_slice, lanczos, backend):
    """All modes below 1500 Hz, several slices (one factorisation each), equal LAPACK to 10⁻⁹."""
    lam_max = (2 * np.pi * 1500) ** 2
    ref = dense_eigs[dense_eigs <= lam_max]
    modes = real_modes(track.K, track.M, 1500, method="sparse", modes_per_slice=per_slice, lanczos=lanczos,
                       backend=backend)
    assert modes.n_modes == ref.size == modes.sturm_count
    assert np.allclose(modes.omega2, ref, rtol=1e-9)
    if per_slice == 20:
        assert len(modes.meta["slices"]) >= 4
    check_m_orthonormal(modes.Phi, track.M, tol=1e-8)
    # Eigen-residual in the original problem.
    R = track.K @ modes.Phi - (track.M @ modes.Phi) * modes.omega2
    assert np.abs(R).max() <= 1e-6 * np.abs(track.K @ modes.Phi).max()


@pytest.mark.parametrize("backend", ["superlu", pytest.param("pardiso", marks=needs_pardiso)])
@pytest.mark.parametrize("f", [50.0, 200.0, 1000.0, 3000.0])
def test_sturm_count_is_inertia(track, dense_eigs, f, backend):
    """ν(σ) from the LDLᵀ/LU pivots equals the number of dense eigenvalues below σ."""
    s = (2 * np.pi * f) ** 2
    assert sturm_count(track.K, track.M, s, backend) == int(np.sum(dense_eigs < s))


def test_missed_slice_is_caught(track):
    """Deliberately dropping one slice's modes must fail the inertia check."""
    with pytest.raises(NumericalCheckError, match="Sturm"):
        real_modes(track.K, track.M, 1500, method="sparse", modes_per_slice=20, lanczos="arpack", _drop_slice=2)
    with pytest.raises(NumericalCheckError, match="Sturm"):
        real_modes(track.K, track.M, 1500, method="sparse", modes_per_slice=40, _drop_slice=1)


def test_orthonormality_check_catches_corruption(track):
    modes = real_modes(track.K, track.M, 1000, method="dense")
    check_m_orthonormal(modes.Phi, track.M)
    bad = modes.Phi.copy()
    bad[:, 3] *= 1.001
    with pytest.raises(NumericalCheckError, match="orthonormality"):
        check_m_orthonormal(bad, track.M)
    # The probe-based estimate (large bases) catches it too.
    with pytest.raises(NumericalCheckError):
        check_m_orthonormal(bad, track.M, exact_limit=0)


def test_dense_path_frequencies(track, dense_eigs):
    """The dense path keeps exactly the modes ≤ f_max (LAPACK reference)."""
    modes = real_modes(track.K, track.M, 1000, method="dense")
    assert modes.n_modes == int(np.sum(dense_eigs <= (2 * np.pi * 1000) ** 2))
    assert modes.frequencies_hz[-1] <= 1000


def test_lanczos_trusted_radius_holds_every_eigenvalue():
    """The trusted radius r of a block Lanczos run: every eigenvalue within r of σ is among the returned
    converged ones (the slicing accepts a slice's modes up to σ + r and the next slice only above it, so a
    mode left out here would be lost).  Reference: the eigenvalues set by construction, K = Q diag(λ) Qᵀ,
    M = I, with near-multiple pairs (split by 10⁻⁹ … 10⁻⁶ relative, like translated substructures) and a
    loose tolerance.  Bounding r by the nearest unconverged Ritz value alone, 1/|θ|, failed this for 7 of
    these 24 runs: that Ritz value's eigenvalue can lie nearer σ, by up to its residual (a mode of a
    cracked reference-panel substructure was lost so at a slice boundary)."""
    import scipy.sparse as sp

    from slabtrack.modal.factor import ShiftFactor
    from slabtrack.modal.lanczos import block_lanczos

    n, sigma = 400, -1.0
    for seed in range(12):
        rng = np.random.default_rng(seed)
        lam = np.sort(rng.uniform(1.0, 100.0, n)) ** 2
        pair = rng.choice(n - 1, 40, replace=False)
        lam[pair + 1] = lam[pair] * (1 + 10 ** rng.uniform(-9, -6, pair.size))
        lam = np.sort(lam)
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        K = sp.csc_matrix(Q @ np.diag(lam) @ Q.T)
        M = sp.identity(n, format="csc")
        fac = ShiftFactor(K, M, sigma, "superlu")
        for k in (20, 40):
            w, _V, r = block_lanczos(K, M, fac, sigma, 0, None, k, 1e-6, block=8, seed=seed)
            within = np.abs(lam - sigma) < r
            assert np.count_nonzero(within) == w.size, (seed, k)
            np.testing.assert_allclose(w, lam[within], rtol=1e-6)
