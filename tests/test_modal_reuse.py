"""Basis reuse between neighbouring designs (slabtrack.modal.reuse, ``modal.reuse = "auto"``).

References: the exact eigenvalues of each neighbouring design (the whole-model spectrum-slicing
Lanczos solve of slabtrack.modal.real, equal to LAPACK to 10⁻⁹ in test_modal_real.py, with its
Sturm check) and its fresh basis (our own per-class CMS solve with ``reuse = "off"``); the bound is the
design-study target, frequencies below fmax within 0.3 %.  Plus the certificate logic (Sturm
count, residual norms) and the fallback to the full solve.
"""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.real import real_modes
from slabtrack.modal.solve import modal_basis

LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
BASE = {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}},
        "modal": {"fmax": 200.0, "method": "cms", "cms_min_dofs": 1}}

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def _model(**design):
    over = {k: dict(v) for k, v in BASE.items()}
    found = design.pop("k_f", None)
    if found is not None:
        over["track"] = over["track"] | {"foundation": {"stiffness": found}}
    if design:
        over["design"] = design
    cfg = load_config(None, over)
    return cfg, build_track3d(cfg)


def _rel_freq_error(fa, fb, fmax):
    n = int(np.count_nonzero(fb < fmax))
    assert fa.size >= n
    return float(np.max(np.abs(fa[:n] - fb[:n]) / fb[:n]))


def _exact_hz(m, f_hz):
    return real_modes(m.K, m.M, f_hz, method="sparse").frequencies_hz


@pytest.fixture(scope="module")
def seeded(tmp_path_factory):
    """The cached neighbour: the default design, solved with reuse on (its class bases are seeds)."""
    folder = tmp_path_factory.mktemp("reuse-cache")
    cfg, m = _model()
    mc = cfg.modal.model_copy(update={"cache_dir": str(folder), "reuse": "auto"})
    base = modal_basis(m, mc)
    assert base.meta["reuse"]["seed_key"] is None  # nothing to seed from: a fresh solve
    return folder, base


@pytest.mark.parametrize("design", [{"t1": 0.20}, pytest.param({"t1": 0.18}, marks=pytest.mark.slow),
                                    pytest.param({"t2": 0.28}, marks=pytest.mark.slow), {"t2": 0.24},
                                    {"panel_class": "C40/50"}, pytest.param({"k_f": 150e6}, marks=pytest.mark.slow)])
def test_reused_basis_is_certified_and_matches_the_fresh_basis(seeded, design, tmp_path):
    """A neighbour (t1 ± 1 cm, t2 ± 2 cm, another class, another bed modulus) seeded from the cached
    basis: every class certified (Sturm count, residuals), the seed recorded, frequencies below
    fmax within 0.3 % of the exact ones and no worse than the fresh CMS basis's (the Rayleigh–Ritz
    step on seed + residual vectors is measured ≈ 2·10⁻⁵ here, the fresh CMS ≈ 7·10⁻³), and the
    same number of complex modes."""
    folder, base = seeded
    cfg, m = _model(**dict(design))
    mc = cfg.modal.model_copy(update={"cache_dir": str(folder), "reuse": "auto"})
    got = modal_basis(m, mc)
    fresh = modal_basis(m, cfg.modal.model_copy(update={"cache_dir": str(tmp_path)}))
    prov = got.meta["reuse"]
    assert prov["seed_key"] is not None and not prov["fallback_classes"]
    assert len(prov["reused_classes"]) == 4
    for cert in prov["classes"].values():
        assert cert["passed"] and cert["ritz_count_within_tolerance"] >= cert["sturm_count_check"]
    exact = _exact_hz(m, 1.2 * cfg.modal.fmax)
    err = _rel_freq_error(got.real_frequencies_hz, exact, cfg.modal.fmax)
    assert err < 3e-3
    # the certificate's bound (docs/modal.md): frequency error ≤ η/2 for every certified mode
    eta = max(c["residual_max_below_check"] for c in prov["classes"].values())
    assert err <= 0.5 * eta * (1 + 1e-6)
    assert err <= _rel_freq_error(fresh.real_frequencies_hz, exact, cfg.modal.fmax)
    assert got.n_modes == fresh.n_modes


def test_failed_certificate_falls_back_to_the_full_solve(seeded):
    """An unreachable residual tolerance fails the certificate: each class is solved afresh and the
    basis equals the fresh one (same eigenvalues to round-off)."""
    folder, base = seeded
    cfg, m = _model(t1=0.20)
    mc = cfg.modal.model_copy(update={"cache_dir": str(folder), "reuse": "auto", "reuse_residual_tol": 1e-12})
    got = modal_basis(m, mc)
    prov = got.meta["reuse"]
    assert prov["seed_key"] is not None and len(prov["fallback_classes"]) == 4 and not prov["reused_classes"]
    fresh = modal_basis(m, cfg.modal.model_copy(update={"cache_dir": None}), cache=False)
    np.testing.assert_allclose(got.real_frequencies_hz, fresh.real_frequencies_hz, rtol=1e-9)


def test_reuse_changes_the_cache_key_but_off_keeps_it():
    """``reuse = "off"`` (default) keeps the cache key of before; "auto" names itself in the key."""
    from slabtrack.modal.solve import _options, real_method, symmetry_candidates

    cfg, m = _model()
    off = _options(cfg.modal, real_method(m, cfg.modal), symmetry_candidates(m, cfg.modal))
    on = _options(cfg.modal.model_copy(update={"reuse": "auto"}), real_method(m, cfg.modal),
                  symmetry_candidates(m, cfg.modal))
    assert "reuse" not in off and "reuse" in on


class _DenseFactor:
    """Solves with a dense SPD matrix (the ``k_factor`` interface of ``energy_residuals``)."""

    def __init__(self, A):
        import scipy.linalg as la

        self.c = la.cho_factor(A)

    def solve(self, b):
        import scipy.linalg as la

        return la.cho_solve(self.c, b)


def _pencil(n=60, seed=3):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    K = A @ A.T + n * np.eye(n)
    B = rng.standard_normal((n, n))
    M = B @ B.T / n + np.eye(n)
    return K, M


def test_energy_residual_bounds_the_relative_eigenvalue_error():
    """Krylov–Weinstein in the K inner product (Parlett, The Symmetric Eigenvalue Problem, Thm 4.5.1):
    for any vector φ with Rayleigh quotient θ, some eigenvalue λ of (K, M) has |θ/λ − 1| ≤ η, with
    η = √(rᵀK⁻¹r/θ) the certificate's residual.  Checked on perturbed exact eigenvectors of a random
    SPD pencil (LAPACK's generalised eigh as the reference)."""
    import scipy.linalg as la
    import scipy.sparse as sp

    from slabtrack.modal.reuse import energy_residuals

    K, M = _pencil()
    lam, X = la.eigh(K, M)
    rng = np.random.default_rng(7)
    for scale in (1e-1, 1e-2, 1e-4):
        V = X[:, :10] + scale * rng.standard_normal((K.shape[0], 10))
        V = V / np.sqrt(np.einsum("ij,ij->j", V, M @ V))  # M-normalised, as Ritz vectors are
        theta = np.einsum("ij,ij->j", V, K @ V)
        eta = energy_residuals(sp.csr_matrix(K), sp.csr_matrix(M), V, theta, _DenseFactor(K))
        nearest = np.min(np.abs(theta[:, None] / lam[None, :] - 1), axis=1)
        assert np.all(nearest <= eta * (1 + 1e-9))
        assert np.all(eta > 0)
    # an exact eigenpair has η at round-off
    eta = energy_residuals(sp.csr_matrix(K), sp.csr_matrix(M), X[:, :5], lam[:5], _DenseFactor(K))
    assert eta.max() < 1e-7


def test_extended_ritz_pairs_equal_a_full_rayleigh_ritz():
    """``extend_ritz`` (projects only the new block) against a full Rayleigh–Ritz on [Φ, W]: the
    same Ritz values, and M-orthonormal Ritz vectors with ΦᵀKΦ = diag θ."""
    import scipy.sparse as sp

    from slabtrack.modal.reuse import extend_ritz, rayleigh_ritz

    K, M = _pencil(80, seed=5)
    Ks, Ms = sp.csr_matrix(K), sp.csr_matrix(M)
    rng = np.random.default_rng(11)
    V, W = rng.standard_normal((80, 20)), rng.standard_normal((80, 8))
    theta, Phi = rayleigh_ritz(Ks, Ms, V)
    th_ext, Phi_ext = extend_ritz(Ks, Ms, theta, Phi, W)
    th_full, _ = rayleigh_ritz(Ks, Ms, np.concatenate([V, W], axis=1))
    np.testing.assert_allclose(th_ext, th_full, rtol=1e-10)
    np.testing.assert_allclose(Phi_ext.T @ M @ Phi_ext, np.eye(28), atol=1e-10)
    np.testing.assert_allclose(Phi_ext.T @ K @ Phi_ext, np.diag(th_ext), atol=1e-8 * th_ext.max())
