"""Craig–Bampton component mode synthesis of 3D tracks (slabtrack.modal.cms).

References:
* the exact generalised eigenvalues of the full K, M from LAPACK (dense ``scipy.linalg.eigh``, an
  independent solver; no substructuring);
* Rayleigh–Ritz theory: CMS values are upper bounds of the exact ones (k-th Ritz ≥ k-th eigenvalue),
  and the Craig–Bampton error below the frequency of interest decreases as the fixed-interface
  modes reach further above it (Craig & Bampton 1968); with them up to 4× it is ≤ 0.3 % here;
* the vertex-separator property of the interface: no stiffness or mass couples interior DOFs of
  different substructures;
* for the reduced-space solver (Schur-complement shift factors + spectrum slicing): the structured
  dense solve of the same reduced model, the dense K_r, M_r (LAPACK solve, eigenvalue counts) and
  the inertia of the dense K_r − σM_r.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.track2d import build_track2d
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.cms import _craig_bampton, cms_modes, cms_solve, interface_mask, track_cuts
from slabtrack.modal.real import check_m_orthonormal
from slabtrack.modal.reduced import SchurShiftFactor, reduced_modes_dense, reduced_modes_sliced
from slabtrack.modal.solve import modal_basis, real_method

F_CHECK = 300.0

pytestmark = pytest.mark.usefixtures("one_blas_thread")  # as the other modal tests (shared machine)


@pytest.fixture(scope="module")
def track():
    # 4 shell panels of 1.95 m: the middle two are translated copies (substructure reuse).
    cfg = load_config(None, {"track": {"layout": {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4},
                                       "mesh": {"element_size": 0.5}}})
    return cfg, build_track3d(cfg)


@pytest.fixture(scope="module")
def exact(track):
    _, m = track
    return la.eigh(m.K.toarray(), m.M.toarray(), eigvals_only=True,
                   subset_by_value=(-np.inf, (2 * np.pi * 2 * F_CHECK) ** 2))


@pytest.fixture(scope="module")
def cms_by_factor(track):
    _, m = track
    return {k: cms_modes(m.K, m.M, m.dof_x, track_cuts(m.parts), 1.5 * F_CHECK, F_CHECK,
                         sub_f_max_hz=k * F_CHECK) for k in (2.0, 3.0, 4.0)}


@pytest.fixture(scope="module")
def cms(cms_by_factor):
    return cms_by_factor[4.0]


def test_interface_separates_substructures(track):
    _, m = track
    cuts = track_cuts(m.parts)
    assert cuts.size == 5  # the four shell panels' joints, ends included
    group = np.searchsorted(cuts, m.dof_x + 1e-7, side="left")
    iface = interface_mask((abs(m.K) + abs(m.M)).tocsr(), group)
    coo = sp.coo_matrix(abs(m.K) + abs(m.M))
    inner = ~iface[coo.row] & ~iface[coo.col]
    assert np.all(group[coo.row[inner]] == group[coo.col[inner]])
    assert iface.sum() < 0.15 * m.n_dofs  # the cuts are narrow


def test_cms_eigenvalues_match_lapack(track, exact, cms):
    _, m = track
    lam_c = (2 * np.pi * F_CHECK) ** 2
    nu = int(np.sum(exact < lam_c))
    assert cms.sturm_count == nu
    # completeness up to the 1 % band of the check (Ritz values only move up)
    assert cms.meta["ritz_count_below_check"] <= nu <= int(np.sum(cms.omega2 < lam_c * 1.01**2))
    assert cms.meta["n_computed_substructures"] < cms.meta["n_substructures"]  # middle panels reused
    n = cms.n_modes
    assert n >= nu
    ref = exact[:n]
    # upper bounds (Rayleigh–Ritz), and close below the frequency of interest
    assert np.all(cms.omega2 >= ref * (1 - 1e-9))
    f_ref, f_cms = np.sqrt(ref[:nu]), np.sqrt(cms.omega2[:nu])
    assert np.max(f_cms / f_ref - 1) < 3e-3
    # the lowest (track-on-foundation) modes are essentially exact
    assert np.max(f_cms[:10] / f_ref[:10] - 1) < 1e-4


def test_cms_error_decreases_with_substructure_cutoff(exact, cms_by_factor):
    lam_c = (2 * np.pi * F_CHECK) ** 2
    nu = int(np.sum(exact < lam_c))
    err = [np.max(np.sqrt(cms_by_factor[k].omega2[:nu] / exact[:nu])) - 1 for k in (2.0, 3.0, 4.0)]
    assert err[0] > err[1] > err[2] > 0


def test_cms_modes_are_m_orthonormal_ritz_vectors(track, cms):
    _, m = track
    assert check_m_orthonormal(cms.Phi, m.M, 1e-6) < 1e-6
    rq = np.einsum("ij,ij->j", cms.Phi, m.K @ cms.Phi)
    np.testing.assert_allclose(rq, cms.omega2, rtol=1e-8)


def test_modal_basis_cms_receptance_matches_sparse(track):
    """The complex basis from CMS real modes gives the same rail receptance as the exact basis."""
    cfg, m = track
    # the whole model at once, cut at the panel joints only (the symmetric, finer-cut default is
    # tested in test_modal_symmetry.py)
    opts = {"fmax": F_CHECK, "method": "cms", "cms_mode_factor": 4.0, "symmetry": "off", "cms_cuts_per_panel": 1}
    mc = cfg.updated({"modal": opts}).modal
    ms = cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse", "symmetry": "off"}}).modal
    assert real_method(m, mc) == "cms"
    bc = modal_basis(m, mc, cache=False)
    bs = modal_basis(m, ms, cache=False)
    assert bc.meta["real_method"] == "cms" and bc.meta["cms"]["n_substructures"] == 6
    assert bc.meta["cache_key"] != bs.meta["cache_key"]
    assert bc.n_modes == bs.n_modes
    np.testing.assert_allclose(np.abs(bc.lam), np.abs(bs.lam), rtol=3e-3)
    # receptance at a rail node mid-track, 20–250 Hz
    from slabtrack.modal.receptance import receptance_modal

    x0 = 0.5 * m.parts.layout.length
    f = np.linspace(20.0, 250.0, 24)
    hc = receptance_modal(bc, x0, x0, f)
    hs = receptance_modal(bs, x0, x0, f)
    assert np.max(np.abs(hc - hs) / np.abs(hs)) < 2e-2


def test_cms_needs_a_3d_track():
    cfg = load_config(None, {"modal": {"method": "cms"}})
    m2 = build_track2d(cfg)
    with pytest.raises(SlabtrackInputError, match="modal.method"):
        real_method(m2, cfg.modal)


def _cluster_cosines(lam: np.ndarray, C: np.ndarray, gap: float = 1e-6) -> np.ndarray:
    """Cosines of the principal angles between the two bases, per cluster of (nearly) equal
    eigenvalues (C = XᵀM Y of two M-orthonormal bases ordered by eigenvalue): all ≈ 1 iff every
    eigenspace is the same."""
    cut = np.flatnonzero(np.diff(lam) > gap * np.abs(lam[1:])) + 1
    return np.concatenate([la.svdvals(C[np.ix_(b, b)]) for b in np.split(np.arange(lam.size), cut)])


def test_sliced_reduced_solve_equals_dense(track, cms_by_factor):
    """Reference: the structured dense syevr solve of the same Craig–Bampton reduced model (used up to
    ``dense_reduced_max``).  The spectrum slicing with Schur-complement factors (above it) gives the
    same Ritz values (10⁻⁹), the same number, and the same Ritz vectors (principal angles)."""
    _, m = track
    sliced = cms_modes(m.K, m.M, m.dof_x, track_cuts(m.parts), 1.5 * F_CHECK, F_CHECK,
                       sub_f_max_hz=4.0 * F_CHECK, dense_reduced_max=0, modes_per_slice=60)
    dense = cms_by_factor[4.0]
    assert sliced.meta["reduced_solver"] == "sliced" and dense.meta["reduced_solver"] == "dense"
    assert len(sliced.meta["reduced_slices"]) >= 3  # several shifts, each with its Sturm check
    assert all(s["backend"] == "schur-ldl" for s in sliced.meta["reduced_slices"])
    assert sliced.n_modes == dense.n_modes
    np.testing.assert_allclose(sliced.omega2, dense.omega2, rtol=1e-9)
    cos = _cluster_cosines(dense.omega2, sliced.Phi.T @ (m.M @ dense.Phi))
    assert np.min(cos) > 1 - 1e-8
    assert check_m_orthonormal(sliced.Phi, m.M, 1e-8) < 1e-8


def test_sliced_cms_modes_keep_the_mirror_symmetry_split(track, cms_by_factor):
    """The 3D track is mirror-symmetric about its centre line, so the damping projected on pure
    symmetric/antisymmetric real modes splits into blocks (slabtrack.modal.complex.decoupled_blocks).
    Reference: the block structure of C_r with the dense reduced solve (machine-precision vectors).
    The sliced solve with a loose Lanczos tolerance (10⁻⁶) gives the same blocks, and its final
    Rayleigh–Ritz step makes ΦᵀKΦ diagonal and ΦᵀMΦ = I to round-off (without that step both are off
    by ≈ 7·10⁻¹² / 10⁻¹¹ here, measured; with it ≈ 10⁻¹³ / 10⁻¹⁴).  On this small track the vectors do not mix
    even without the step; at the reference the split was lost (benchmarks/RESULTS.md)."""
    from slabtrack.modal.complex import decoupled_blocks, project_damping

    _, m = track
    sliced = cms_modes(m.K, m.M, m.dof_x, track_cuts(m.parts), 1.5 * F_CHECK, F_CHECK,
                       sub_f_max_hz=4.0 * F_CHECK, dense_reduced_max=0, modes_per_slice=60, tol=1e-6)
    dense = cms_by_factor[4.0]
    blocks = {}
    for name, modes in (("dense", dense), ("sliced", sliced)):
        labels, dropped = decoupled_blocks(project_damping(modes.Phi, m.C), 1e-6)
        blocks[name] = np.bincount(labels)
        assert dropped < 1e-6
    assert blocks["dense"].size >= 2
    np.testing.assert_array_equal(np.sort(blocks["sliced"]), np.sort(blocks["dense"]))
    H = sliced.Phi.T @ (m.K @ sliced.Phi)
    off = H - np.diag(np.diag(H))
    assert np.abs(off).max() < 1e-12 * np.abs(np.diag(H)).max()
    G = sliced.Phi.T @ (m.M @ sliced.Phi)
    assert np.abs(G - np.eye(G.shape[0])).max() < 1e-12


# ---- the reduced-space solver on its own (reduced model of the small track, substructure modes up to
# 2 × F_CHECK to keep the fixture cheap)


@pytest.fixture(scope="module")
def reduced(track):
    _, m = track
    red, _, _ = _craig_bampton(sp.csr_matrix(m.K), sp.csr_matrix(m.M), m.dof_x, track_cuts(m.parts),
                            2.0 * F_CHECK, sub_dense_max=4000, modes_per_slice=300, tol=1e-10)
    Kr, Mr = red.dense()
    return red, Kr, Mr, la.eigh(Kr, Mr, eigvals_only=True)


def _shifts(red, lam):
    """Shifts for the factor tests: below 0, between eigenvalues, at λ_max, and right next to
    substructure eigenvalues μ (where plain elimination of η loses digits)."""
    lam_max = (2 * np.pi * 1.5 * F_CHECK) ** 2
    mid = 0.5 * (lam[99] + lam[100])
    return [-1e-3 * lam_max, mid, lam_max, red.mu[30] * (1 + 1e-10), red.mu[60] * (1 - 1e-6)]


def test_reduced_mass_operator_equals_dense(reduced):
    """Reference: the dense M_r assembled from the blocks."""
    red, _, Mr, _ = reduced
    X = np.random.default_rng(1).standard_normal((red.shape[0], 7))
    Mop = red.mass()
    assert Mop.shape == Mr.shape
    np.testing.assert_allclose(Mop @ X, Mr @ X, rtol=0, atol=1e-12 * np.abs(Mr).max())
    np.testing.assert_allclose(Mop @ X[:, 0], Mr @ X[:, 0], rtol=0, atol=1e-12 * np.abs(Mr).max())


@pytest.mark.parametrize("close_rtol", [1e-2, 0.0])
def test_schur_inertia_equals_eigenvalue_count(reduced, close_rtol):
    """Reference: the number of generalised eigenvalues of the dense (K_r, M_r) below σ (LAPACK), and
    the inertia of the dense K_r − σM_r.  Haynsworth additivity holds with and without kept η."""
    red, Kr, Mr, lam = reduced
    for sigma in _shifts(red, lam):
        fac = SchurShiftFactor(red, sigma, close_rtol=close_rtol)
        assert fac.nu == int(np.sum(lam < sigma)) == int(np.sum(la.eigvalsh(Kr - sigma * Mr) < 0)), sigma
        fac.free()


def test_schur_solve_equals_dense_solve(reduced):
    """Reference: LAPACK ``solve`` of the dense K_r − σM_r.  Next to a substructure eigenvalue the η
    with μ ≈ σ are kept in the factorised block (``n_kept`` > 0), which keeps the solve accurate."""
    red, Kr, Mr, lam = reduced
    b = np.random.default_rng(2).standard_normal((red.shape[0], 5))
    for sigma in _shifts(red, lam):
        fac = SchurShiftFactor(red, sigma)
        x_ref = np.linalg.solve(Kr - sigma * Mr, b)
        x = fac.solve(b)
        assert np.linalg.norm(x - x_ref) <= 1e-10 * np.linalg.norm(x_ref), sigma
        assert np.linalg.norm(fac.solve(b[:, 0]) - x[:, 0]) <= 1e-12 * np.linalg.norm(x[:, 0])  # one RHS
    assert SchurShiftFactor(red, red.mu[30] * (1 + 1e-10)).n_kept > 0


@pytest.mark.parametrize("form", ["standard", "pencil"])
def test_reduced_sliced_modes_equal_dense(reduced, form):
    """Reference: :func:`reduced_modes_dense` (structured standard form + syevr) on the same reduced
    model.  Several slices (small ``modes_per_slice``), both forms of the sliced solver (standard form
    with the structured Cholesky factor of M_r, and the pencil with M_r by blocks): eigenvalues 10⁻⁹,
    count, X M_r-orthonormal, same eigenspaces."""
    red, _, Mr, _ = reduced
    lam_max = (2 * np.pi * 1.5 * F_CHECK) ** 2
    wd, Xd = reduced_modes_dense(red, lam_max)
    ws, Xs, slices = reduced_modes_sliced(red, lam_max, modes_per_slice=40, tol=1e-10, form=form)
    assert len(slices) >= 3
    assert ws.size == wd.size
    np.testing.assert_allclose(ws, wd, rtol=1e-9)
    np.testing.assert_allclose(Xs.T @ Mr @ Xs, np.eye(ws.size), rtol=0, atol=1e-8)
    assert np.min(_cluster_cosines(wd, Xs.T @ Mr @ Xd)) > 1 - 1e-8


def test_blocked_expansion_equals_whole_width_formula(track):
    """Reference: the Craig–Bampton transformation written out, Φ_Γ = X_Γ and
    Φ_s = Φ_s,η X_η + Ψ_s X_Γs per substructure, at full width.  The memory-saving expansion works
    in column blocks (a tiny block size forces many) and must give the same Φ."""
    from slabtrack.modal.cms import _expand

    _, m = track
    K, M = sp.csr_matrix(m.K), sp.csr_matrix(m.M)

    def reduced_model():
        return _craig_bampton(K, M, m.dof_x, track_cuts(m.parts), 2.0 * F_CHECK,
                              sub_dense_max=4000, modes_per_slice=300, tol=1e-10)

    red, G, _ = reduced_model()
    X = np.random.default_rng(3).standard_normal((red.shape[0], 37))
    ref = np.zeros((K.shape[0], X.shape[1]))
    ref[G] = X[red.n_eta:]
    for k, c in enumerate(red.comps):
        ref[c.interior] = c.Phi @ X[red.eta_off[k]:red.eta_off[k + 1]] + c.Psi @ X[red.n_eta + c.gamma]
    blocked = _expand(K.shape[0], G, red, X, block_bytes=8 * 50 * 5)  # ~5 columns per block
    np.testing.assert_allclose(blocked, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert all(c.Phi is None and c.Psi is None for c in red.comps)  # bases released as it goes


def test_static_flexibility_from_the_partition_is_k_inverse(track):
    """K⁻¹ at chosen DOFs from the substructure factorisations and the condensed interface stiffness
    (block elimination: diag(K_II⁻¹, 0) + [Ψ; I] S⁻¹ [Ψ; I]ᵀ) equals LAPACK's inverse of the whole K, for DOFs
    inside substructures, on the interface and in repeated (translated) substructures — those with the DOFs at
    other interior positions than in their original (chosen at random) and those with them alike (the rail DOFs
    alone: a copy takes its original's K_ss⁻¹ block)."""
    from slabtrack.modal.solve import rail_dofs

    _, m = track
    K = sp.csr_matrix(m.K)
    cuts = track_cuts(m.parts, 2)
    group = np.searchsorted(np.sort(cuts), m.dof_x + 1e-9 * max(1.0, float(np.ptp(m.dof_x))), side="left")
    iface = interface_mask((abs(K) + abs(sp.csr_matrix(m.M))).tocsr(), group)
    rng = np.random.default_rng(4)
    dofs = np.unique(np.concatenate([rail_dofs(m), rng.choice(np.flatnonzero(iface), 12, replace=False),
                                     rng.choice(m.n_dofs, 40, replace=False)]))
    inverse = la.inv(K.toarray())
    for chosen in (dofs, rail_dofs(m)):
        solved = cms_solve(m.K, m.M, m.dof_x, cuts, 1.5 * F_CHECK, F_CHECK, sub_f_max_hz=2 * F_CHECK,
                           flexibility_dofs=chosen)
        r, F = solved.modes, solved.static_flexibility
        assert r.meta["n_substructures"] > r.meta["n_computed_substructures"]  # translated copies are covered
        assert "static_flexibility" not in r.meta  # a typed field, not an array carried in meta
        want = inverse[np.ix_(chosen, chosen)]
        np.testing.assert_allclose(F, want, rtol=0, atol=1e-9 * np.abs(want).max())
