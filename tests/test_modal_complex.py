"""Complex modes of the non-proportionally damped track (docs/modal.md, Complex modes, docs/verification.md F9–F10).

References: docs/verification.md F9 (lowest damped eigenfrequency 60.36 Hz) and F10 (168 eigenvalues,
84 pairs, below 1000 Hz, damping ratios 0.0058–0.155), both derived by two independent
implementations; and the dense eigenvalues of the full 2n first-order state matrix (scipy.linalg.eig),
independent of the projection on real modes."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from slabtrack.config.modal import ModalConfig
from slabtrack.fe.track2d import build_regression_track2d
from slabtrack.modal import modal_basis
from slabtrack.modal.complex import complex_modes, decoupled_blocks
from slabtrack.modal.real import real_modes

pytestmark = pytest.mark.usefixtures("one_blas_thread")


@pytest.fixture(scope="module")
def track():
    return build_regression_track2d()


@pytest.fixture(scope="module")
def all_modes(track, tmp_path_factory):
    # Shared on-disk cache: the receptance tests reuse this basis instead of solving it again.
    cache = tmp_path_factory.getbasetemp() / "modal-cache-2d"
    return modal_basis(track, ModalConfig(all_modes=True, cache_dir=str(cache)), cache=True)


def test_all_modes_equal_full_state_space():
    """Projection on the complete real basis reproduces every eigenvalue of the 2n state matrix
    (a small 6-bay track keeps the dense reference cheap)."""
    from slabtrack.fe.track2d import BeamLayer, Support, build_beam_track

    small = build_beam_track(
        n_bays=6, seat_spacing=0.65, elements_per_bay=2, rail=BeamLayer("rail", 6.4e6, 250e6, 60.0, 0.24),
        pad_k=34e6, pad_c=5.8e3, layers=[BeamLayer.rectangle("slab", 31e9, 0.15, 2400.0, 1.3, 0.26)],
        interfaces=[], foundation=Support(130e6, 106.6e3),
    )
    K, C, M = (A.toarray() for A in (small.K, small.C, small.M))
    n = K.shape[0]
    S = np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(M, K), -la.solve(M, C)]])
    ref = la.eigvals(S)
    basis = modal_basis(small, ModalConfig(all_modes=True), cache=False)
    lam = np.concatenate([basis.lam, np.conj(basis.lam[basis.weight == 2])])
    assert lam.size == ref.size == 2 * n
    assert np.allclose(np.sort(np.abs(lam)), np.sort(np.abs(ref)), rtol=1e-9)
    assert np.allclose(np.sort(lam.imag), np.sort(ref.imag), rtol=1e-8, atol=1e-6 * np.abs(ref).max())
    assert np.allclose(np.sort(lam.real), np.sort(ref.real), rtol=1e-8, atol=1e-8 * np.abs(ref).max())


def test_f10_count_and_damping(all_modes):
    """F10: 168 eigenvalues (84 pairs) below 1000 Hz; damping ratios 0.0058–0.155 (10⁻²)."""
    below = all_modes.frequencies_hz < 1000
    n_eig = int(np.sum(all_modes.weight[below]))
    assert n_eig == 168
    assert int(np.sum(below & (all_modes.weight == 2))) == 84
    z = all_modes.damping_ratios[below]
    assert z.min() == pytest.approx(0.0058, rel=1e-2)
    assert z.max() == pytest.approx(0.155, rel=1e-2)


@pytest.mark.parametrize("kind", ["all", "truncated"])
def test_f9_lowest_damped_frequency(track, all_modes, kind):
    """F9: lowest damped eigenfrequency Im λ/2π = 60.36 Hz (10⁻³), with all modes and with the
    default basis (real modes to 1.5 × 1000 Hz, complex modes kept below 1000 Hz)."""
    basis = all_modes if kind == "all" else modal_basis(track, ModalConfig(), cache=False)
    fd = np.sort(basis.lam.imag[basis.weight == 2]) / (2 * np.pi)
    assert fd[0] == pytest.approx(60.36, rel=1e-3)
    if kind == "truncated":
        assert basis.n_modes == 84 and basis.meta["n_eigenvalues_below_fmax"] == 168


def test_normalisation_and_orthogonality(track):
    """ψᵀA_tψ = φᵀCφ + 2λφᵀMφ = 1 (a_r = 1) and ψ_sᵀA_tψ_r = 0 for r ≠ s, in full coordinates."""
    real = real_modes(track.K, track.M, 1500, method="dense")
    cm = complex_modes(real, track.C, 1000)
    phi = real.Phi @ cm.Z
    lam = cm.lam
    C, M = track.C, track.M
    A = phi.T @ (C @ phi) + (lam[:, None] + lam[None, :]) * (phi.T @ (M @ phi))
    assert np.allclose(np.diag(A), 1.0, atol=1e-9)
    off = A - np.diag(np.diag(A))
    assert np.abs(off).max() < 1e-8


def test_arnoldi_path_equals_dense(track):
    """The shift-invert Arnoldi path (large bases) finds the same eigenvalues and shapes as the dense
    LAPACK path (reference), with several imaginary shifts (20 eigenvalues per shift)."""
    real = real_modes(track.K, track.M, 1500, method="dense")
    d = complex_modes(real, track.C, 1000, method="dense")
    a = complex_modes(real, track.C, 1000, method="arnoldi", per_shift=20)
    assert a.lam.size == d.lam.size == 84 and a.n_below == d.n_below == 168
    assert a.info["complete"] and a.info["n_shifts"] > 1
    ia, idd = np.argsort(np.abs(a.lam)), np.argsort(np.abs(d.lam))
    assert np.allclose(a.lam[ia], d.lam[idd], rtol=1e-9)
    Za, Zd = a.Z[:, ia], d.Z[:, idd]
    sign = np.sign((np.sum(Za * Zd, 0) / np.sum(Zd * Zd, 0)).real)  # ψ is defined up to ±
    assert np.abs(Za - Zd * sign).max() < 1e-6 * np.abs(Zd).max()


def test_decoupled_blocks_recovers_a_hidden_block_structure():
    """Reference: a C_r built as a random permutation of two dense PSD blocks plus an undamped mode;
    the blocks are recovered exactly, and a coupling above the tolerance joins them."""
    rng = np.random.default_rng(3)
    A = rng.standard_normal((5, 5))
    B = rng.standard_normal((4, 4))
    C = la.block_diag(A @ A.T, B @ B.T, np.zeros((1, 1)))
    perm = rng.permutation(10)
    Cp = C[np.ix_(perm, perm)]
    labels, dropped = decoupled_blocks(Cp, 1e-6)
    assert dropped == 0.0
    groups = {frozenset(perm[labels == b].tolist()) for b in range(labels.max() + 1)}
    assert groups == {frozenset(range(5)), frozenset(range(5, 9)), frozenset({9})}
    assert np.bincount(labels)[0] == 5  # largest block first
    weak = C.copy()
    weak[0, 5] = weak[5, 0] = 1e-9 * np.sqrt(C[0, 0] * C[5, 5])
    lab_w, drop_w = decoupled_blocks(weak, 1e-6)
    assert lab_w.max() == 2 and drop_w == pytest.approx(1e-9, rel=1e-6)
    lab_s, _ = decoupled_blocks(weak, 1e-10)
    assert lab_s.max() == 1  # the coupling above the tolerance joins the two damped blocks


def test_block_solve_of_symmetric_3d_track_equals_full_state_space():
    """The 3D track is mirror-symmetric about its centre line, so C does not couple symmetric and
    antisymmetric modes: the complex step splits into (at least) two blocks.  Reference: every
    eigenvalue of the full 2n first-order state matrix of K, C, M (scipy.linalg.eig), no projection."""
    from slabtrack.config import load_config
    from slabtrack.fe.track3d import build_track3d

    cfg = load_config(None, {"track": {"layout": {"n_seats": 9, "seats_per_panel": 3, "shell_panels": 1},
                                       "mesh": {"element_size": 0.6}}})
    model = build_track3d(cfg)  # 918 DOFs: the 2n state matrix stays cheap
    K, C, M = (A.toarray() for A in (model.K, model.C, model.M))
    n = K.shape[0]
    real = real_modes(model.K, model.M, np.inf, method="dense")
    assert real.n_modes == n
    cm = complex_modes(real, model.C, np.inf)
    info = cm.info
    assert info["n_blocks"] >= 2 and info["largest_blocks"][0] < 0.6 * n  # split, not peeled off
    assert info["dropped_coupling"] <= 1e-5  # the default complex_decouple_tol
    S = np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(M, K), -la.solve(M, C)]])
    ref = la.eigvals(S)
    lam = np.concatenate([cm.lam, np.conj(cm.lam[cm.weight == 2])])
    assert lam.size == ref.size == 2 * n
    scale = np.abs(ref).max()
    assert np.allclose(np.sort(np.abs(lam)), np.sort(np.abs(ref)), rtol=1e-8, atol=1e-10 * scale)
    assert np.allclose(np.sort(lam.imag), np.sort(ref.imag), rtol=1e-8, atol=1e-8 * scale)
    undivided = complex_modes(real, model.C, np.inf, decouple_tol=0.0)
    assert undivided.info["n_blocks"] == 1
    assert np.allclose(np.sort(np.abs(undivided.lam)), np.sort(np.abs(cm.lam)), rtol=1e-9)


def test_dropped_coupling_moves_eigenvalues_by_less_than_the_tolerance():
    """Error bound of the block solve [derivation in docs/modal.md]: dropping cross-block couplings
    |E_ij| ≤ ε√(C_ii C_jj) moves each eigenvalue by ≲ ε·ζ_max·|λ| (first order vanishes for a mode
    inside one block; a near-degenerate cross pair moves by ≈ E_ij/2).  Reference: the undivided
    LAPACK solve of the same perturbed projected problem (all modes of a small 3D track, cross-block
    couplings of relative size ε = 10⁻⁵ added at random)."""
    from slabtrack.config import load_config
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.modal.complex import _dense_blocks, project_damping

    cfg = load_config(None, {"track": {"layout": {"n_seats": 9, "seats_per_panel": 3, "shell_panels": 1},
                                       "mesh": {"element_size": 0.6}}})
    model = build_track3d(cfg)
    real = real_modes(model.K, model.M, 3000.0, method="dense")
    Cr = project_damping(real.Phi, model.C)
    labels, _ = decoupled_blocks(Cr, 1e-6)
    eps = 1e-5
    d = np.sqrt(np.diag(Cr))
    rng = np.random.default_rng(7)
    E = rng.uniform(-1.0, 1.0, Cr.shape) * eps * np.outer(d, d)
    E = np.triu(E, 1)
    E = (E + E.T) * (labels[:, None] != labels[None, :])
    Cp = Cr + E
    lab_p, dropped = decoupled_blocks(Cp, 10 * eps)
    np.testing.assert_array_equal(lab_p, labels)  # the weak couplings are cut, nothing else
    assert eps / 2 < dropped <= eps
    lam_b, _ = _dense_blocks(real.omega2, Cp, lab_p)
    lam_u, _ = _dense_blocks(real.omega2, Cp, np.zeros_like(lab_p))
    order_b, order_u = np.lexsort((lam_b.imag, lam_b.real)), np.lexsort((lam_u.imag, lam_u.real))
    rel = np.abs(lam_b[order_b] - lam_u[order_u]) / np.abs(lam_u[order_u])
    zeta_max = float(np.max(-lam_u.real / np.abs(lam_u)))
    assert rel.max() <= eps * max(zeta_max, 1e-3)


@pytest.mark.parametrize("order", ["C", "F"])
def test_blocked_damping_projection_equals_dense(track, order):
    """Reference: the dense product Φᵀ C Φ (numpy, C as a full matrix).  A tiny buffer size forces
    many row blocks, and an F-ordered Φ must not change the result."""
    from slabtrack.modal.complex import project_damping

    C = track.C
    n = C.shape[0]
    Phi = np.asarray(np.random.default_rng(5).standard_normal((n, 23)), order=order)
    ref = Phi.T @ (C.toarray() @ Phi)
    got = project_damping(Phi, C, block=4, block_bytes=8 * 23 * 7)  # 7 rows per block
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_array_equal(got, got.T)
