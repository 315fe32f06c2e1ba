"""Craig–Bampton component mode synthesis of 3D tracks (slabtrack.modal.cms).

References:
* the exact generalised eigenvalues of the full K, M from LAPACK (dense ``scipy.linalg.eigh``, an
  independent solver; no substructuring);
* Rayleigh–Ritz theory: CMS values are upper bounds of the exact ones (k-th Ritz ≥ k-th eigenvalue),
  and the Craig–Bampton error below the frequency of interest decreases as the fixed-interface
  modes reach further above it (Craig & Bampton 1968); with them up to 4× it is ≤ 0.3 % here;
* the vertex-separator property of the interface: no stiffness or mass couples interior DOFs of
  different substructures.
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
from slabtrack.modal.cms import cms_modes, interface_mask, track_cuts
from slabtrack.modal.real import check_m_orthonormal
from slabtrack.modal.solve import modal_basis, real_method

F_CHECK = 300.0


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
    return {k: cms_modes(m.K, m.M, m.parts["dof_x"], track_cuts(m.parts), 1.5 * F_CHECK, F_CHECK,
                         sub_f_max_hz=k * F_CHECK) for k in (2.0, 3.0, 4.0)}


@pytest.fixture(scope="module")
def cms(cms_by_factor):
    return cms_by_factor[4.0]


def test_interface_separates_substructures(track):
    _, m = track
    cuts = track_cuts(m.parts)
    assert cuts.size == 5  # the four shell panels' joints, ends included
    group = np.searchsorted(cuts, m.parts["dof_x"] + 1e-7, side="left")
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
    opts = {"fmax": F_CHECK, "method": "cms", "cms_mode_factor": 4.0}
    mc = cfg.updated({"modal": opts}).modal
    ms = cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse"}}).modal
    assert real_method(m, mc) == "cms"
    bc = modal_basis(m, mc, cache=False)
    bs = modal_basis(m, ms, cache=False)
    assert bc.meta["real_method"] == "cms" and bc.meta["cms"]["n_substructures"] == 6
    assert bc.meta["cache_key"] != bs.meta["cache_key"]
    assert bc.n_modes == bs.n_modes
    np.testing.assert_allclose(np.abs(bc.lam), np.abs(bs.lam), rtol=3e-3)
    # receptance at a rail node mid-track, 20–250 Hz
    from slabtrack.modal.receptance import receptance_modal

    x0 = 0.5 * m.parts["layout"]["length"]
    f = np.linspace(20.0, 250.0, 24)
    hc = receptance_modal(bc, x0, x0, f)
    hs = receptance_modal(bs, x0, x0, f)
    assert np.max(np.abs(hc - hs) / np.abs(hs)) < 2e-2


def test_cms_needs_a_3d_track():
    cfg = load_config(None, {"modal": {"method": "cms"}})
    m2 = build_track2d(cfg)
    with pytest.raises(SlabtrackInputError, match="modal.method"):
        real_method(m2, cfg.modal)


def test_sparse_reduced_solve_equals_dense(track, cms_by_factor):
    """The two solvers of the same Craig–Bampton reduced model (structured dense syevr, and spectrum
    slicing of the sparse K_r, M_r used above ``dense_reduced_max``) give the same Ritz values."""
    _, m = track
    sparse = cms_modes(m.K, m.M, m.parts["dof_x"], track_cuts(m.parts), 1.5 * F_CHECK, F_CHECK,
                       sub_f_max_hz=4.0 * F_CHECK, dense_reduced_max=0)
    dense = cms_by_factor[4.0]
    assert sparse.meta["reduced_solver"] == "sliced" and dense.meta["reduced_solver"] == "dense"
    assert sparse.n_modes == dense.n_modes
    np.testing.assert_allclose(sparse.omega2, dense.omega2, rtol=1e-8)
