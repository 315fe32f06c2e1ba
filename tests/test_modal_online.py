"""Online modes of a new design from a reduced space per parity class (slabtrack.modal.online).

References: the exact class eigenvalues of the new design from LAPACK (dense ``scipy.linalg.eigh`` of
V_χᵀK(μ)V_χ, V_χᵀM(μ)V_χ with K, M of a direct ``build_track3d`` of the changed design) — the fresh
basis; the target is the design-study one, frequencies below fmax within 0.1 %.  The certificate is
checked against the same spectrum: Sturm count = the number of exact eigenvalues below f_check, and
the Krylov–Weinstein bound (Parlett, *The Symmetric Eigenvalue Problem*, Thm 4.5.1): an exact
eigenvalue within |θ/λ − 1| ≤ η of every certified Ritz value.  The modal damping matrix ΦᵀCΦ
formed from the reduced terms alone against ``modal.complex.project_damping`` of the mode shapes on
the directly built C.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.config import load_config
from slabtrack.fe.affine import TrackParameters, affine_operators
from slabtrack.fe.symmetry import parity_classes
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.complex import project_damping
from slabtrack.modal.online import class_space, online_class_modes, online_modes
from slabtrack.modal.real import real_modes
from slabtrack.modal.solve import model_symmetries, rail_dofs

LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
F_MAX = 150.0
F_TRAIN = 225.0  # snapshot modes up to 1.5 fmax
#: The box (t1, t2 m; E_panel Pa; k_f N/m³; E_roadbed Pa) and its training designs: the centre and
#: the 8 runs of the 2^(5−2) fractional factorial (generators D = AB, E = BC) on its corners.
LO = np.array([0.17, 0.22, 30e9, 70e6, 8e9])
HI = np.array([0.23, 0.30, 38e9, 150e6, 12e9])

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def _training() -> list[TrackParameters]:
    runs = [0.5 * (LO + HI)]
    for a, b, c in itertools.product((0, 1), repeat=3):
        runs.append(np.where(np.array([a, b, c, a ^ b, b ^ c]) == 1, HI, LO))
    return [TrackParameters(*map(float, r)) for r in runs]


def _direct(cfg, mu: TrackParameters):
    changed = cfg.updated({"design": {"t1": mu.t1, "t2": mu.t2},
                           "track": {"foundation": {"stiffness": mu.k_f}, "roadbed_E": mu.E_roadbed}})
    return build_track3d(changed, panel_E=mu.E_panel)


def _class_eigh(K, M, V, f_hz):
    return la.eigh((V.T @ K @ V).toarray(), (V.T @ M @ V).toarray(),
                   subset_by_value=(-np.inf, (2 * np.pi * f_hz) ** 2))


@pytest.fixture(scope="module")
def reduced():
    """The test track, its affine operators, parity classes and a space per class from the class
    modes at the 9 training designs (our spectrum-slicing Lanczos, equal to LAPACK to 10⁻⁹ in
    test_modal_real.py: the fresh bases a training stage would store)."""
    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}})
    m = build_track3d(cfg)
    ops = affine_operators(m, cfg)
    classes = parity_classes(model_symmetries(m, cfg.modal), m.dof_x)
    snaps: list[list[np.ndarray]] = [[] for _ in classes]
    for mu in _training():
        K, _, M = ops.assemble(mu)
        for i, c in enumerate(classes):
            V = c.basis
            snaps[i].append(real_modes((V.T @ K @ V).tocsr(), (V.T @ M @ V).tocsr(), F_TRAIN, method="sparse").Phi)
    spaces = [class_space(ops, c, s) for c, s in zip(classes, snaps, strict=True)]
    return cfg, ops, classes, spaces


def test_online_modes_match_a_fresh_basis_and_are_certified(reduced):
    """Two random designs inside the box (not training designs): every class certified, the same
    number of modes below fmax as the fresh (LAPACK) basis and frequencies within 0.1 % of it; the
    certificate's Sturm count is the exact count and each certified θ has an exact eigenvalue within
    its bound η."""
    cfg, ops, classes, spaces = reduced
    assert len(classes) == 4 and all(s.dimension < s.parity_class.n_dofs / 4 for s in spaces)
    rng = np.random.default_rng(11)
    for _ in range(2):
        mu = TrackParameters(*map(float, LO + rng.uniform(size=5) * (HI - LO)))
        direct = _direct(cfg, mu)
        got = online_modes(spaces, mu, F_MAX)
        for res, c in zip(got, classes, strict=True):
            lam, _ = _class_eigh(direct.K, direct.M, c.basis, 1.2 * F_MAX)
            exact_hz = np.sqrt(lam) / (2 * np.pi)
            n = int(np.count_nonzero(exact_hz < F_MAX))
            cert = res.certificate
            assert cert.passed and cert.sturm_count == n
            f = res.modes.frequencies_hz
            assert f.size >= n
            assert np.max(np.abs(f[:n] / exact_hz[:n] - 1)) < 1e-3
            theta = res.modes.omega2[: res.residuals.size]
            nearest = np.min(np.abs(theta[:, None] / lam[None, :] - 1), axis=1)
            assert np.all(nearest <= res.residuals)
            Phi = res.full_shapes(c)
            assert np.allclose(Phi.T @ (direct.M @ Phi), np.eye(Phi.shape[1]), atol=1e-8)
            rails = rail_dofs(direct)
            assert np.allclose(res.rows(c, rails), Phi[rails], rtol=0, atol=1e-12 * np.abs(Phi).max())
            # the complex step's input from reduced terms alone = ΦᵀCΦ on the direct build
            Cd = project_damping(Phi, direct.C)
            assert np.linalg.norm(res.damping_projection - Cd) <= 1e-10 * np.linalg.norm(Cd)


def test_static_flexibility_at_the_rails_sums_to_the_direct_solve(reduced):
    """Reference: SciPy's sparse direct solve of the directly built K at the rail DOFs; the class
    shares from the certificate's factorisations sum to K⁻¹ there."""
    cfg, ops, classes, spaces = reduced
    mu = TrackParameters(0.19, 0.28, 36e9, 90e6, 11e9)
    direct = _direct(cfg, mu)
    dofs = rail_dofs(direct)
    got = sum(r.static_flexibility for r in online_modes(spaces, mu, F_MAX, flexibility_dofs=dofs))
    E = sp.csc_matrix((np.ones(dofs.size), (dofs, np.arange(dofs.size))), shape=(direct.n_dofs, dofs.size))
    ref = sla.spsolve(direct.K.tocsc(), E).toarray()[dofs]
    assert np.linalg.norm(got - ref) <= 1e-9 * np.linalg.norm(ref)


def test_a_space_missing_modes_fails_the_sturm_check(reduced):
    """A space from one design's modes up to half of fmax cannot pass: its Ritz values below fmax
    are fewer than the Sturm count of the full class model."""
    cfg, ops, classes, _ = reduced
    K, _, M = ops.assemble(ops.reference)
    c = classes[0]
    poor = class_space(ops, c, [_class_eigh(K, M, c.basis, 0.5 * F_MAX)[1]])
    mu = TrackParameters(0.21, 0.27, 35e9, 120e6, 9e9)
    res = online_class_modes(poor, mu, F_MAX)
    cert = res.certificate
    assert not cert.passed and cert.ritz_within_tolerance < cert.sturm_count


def test_snapshots_of_the_wrong_size_are_refused(reduced):
    _, ops, classes, _ = reduced
    with pytest.raises(ValueError, match="snapshot of shape"):
        class_space(ops, classes[0], [np.zeros((7, 2))])
