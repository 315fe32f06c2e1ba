"""Greedy training designs by the certificate (slabtrack.modal.offline).

References: the certificate itself (every candidate certified within the target when the greedy
says it converged: re-checked here independently of the greedy's bookkeeping) and, at a design that
was not a candidate, the exact class eigenvalues from LAPACK (dense ``scipy.linalg.eigh`` of the
class model of a direct ``build_track3d``) — frequencies below fmax within 0.1 %.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from slabtrack.config import load_config
from slabtrack.fe.affine import TrackParameters, affine_operators
from slabtrack.fe.symmetry import parity_classes
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.offline import greedy_training
from slabtrack.modal.online import online_class_modes
from slabtrack.modal.real import real_modes
from slabtrack.modal.solve import model_symmetries

LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
F_MAX = 150.0
LO = np.array([0.17, 0.22, 30e9, 70e6, 8e9])  # t1, t2 (m), E_panel (Pa), k_f (N/m³), E_roadbed (Pa)
HI = np.array([0.23, 0.30, 38e9, 150e6, 12e9])

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def _uniform(rng) -> TrackParameters:
    return TrackParameters(*map(float, LO + rng.uniform(size=5) * (HI - LO)))


@pytest.fixture(scope="module")
def trained():
    """One parity class (the doubly even one) of the test track, trained on the centre of the box
    and 6 uniform candidates; fresh class bases up to 2 × fmax by spectrum slicing (modal.real)."""
    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}})
    m = build_track3d(cfg)
    ops = affine_operators(m, cfg)
    cls = parity_classes(model_symmetries(m, cfg.modal), m.dof_x)[:1]
    class_ops = [ops.project(c.basis) for c in cls]

    def fresh(k, _c, mu):
        K, _, M = class_ops[k].assemble(mu)
        return real_modes(K, M, 2 * F_MAX, method="sparse").Phi

    rng = np.random.default_rng(8)
    candidates = [TrackParameters(*map(float, 0.5 * (LO + HI)))] + [_uniform(rng) for _ in range(6)]
    out = greedy_training(ops, cls, candidates, fresh, F_MAX, target=0.005, max_designs=6)
    return cfg, cls[0], candidates, out


def test_greedy_training_certifies_every_candidate(trained):
    """Converged: each round added a design whose certificate failed the target, and afterwards
    every candidate is certified with η ≤ 0.005."""
    _, _, candidates, out = trained
    assert out.converged and 1 <= len(out.rounds) <= 5
    assert out.designs[0] == candidates[0] and len(out.designs) == len(out.rounds) + 1
    assert all(r.worst_residual > 0.005 or not r.worst_passed for r in out.rounds)
    for mu in candidates:
        cert = online_class_modes(out.spaces[0], mu, F_MAX, residual_tol=0.005).certificate
        assert cert.passed and cert.residual_max <= 0.005


def test_trained_space_matches_lapack_at_a_new_design(trained):
    """A design that was no candidate: certified, and frequencies below fmax within 0.1 % of the
    exact class eigenvalues (LAPACK on the direct build)."""
    cfg, cls, _, out = trained
    mu = _uniform(np.random.default_rng(123))
    res = online_class_modes(out.spaces[0], mu, F_MAX)
    changed = cfg.updated({"design": {"t1": mu.t1, "t2": mu.t2},
                           "track": {"foundation": {"stiffness": mu.k_f}, "roadbed_E": mu.E_roadbed}})
    d = build_track3d(changed, panel_E=mu.E_panel)
    V = cls.basis
    lam = la.eigh((V.T @ d.K @ V).toarray(), (V.T @ d.M @ V).toarray(), eigvals_only=True,
                  subset_by_value=(-np.inf, (2 * np.pi * F_MAX) ** 2))
    exact = np.sqrt(lam) / (2 * np.pi)
    assert res.certificate.passed and res.certificate.sturm_count == exact.size
    assert np.max(np.abs(res.modes.frequencies_hz[: exact.size] / exact - 1)) < 1e-3


def test_no_candidates_is_refused():
    with pytest.raises(ValueError, match="at least one candidate"):
        greedy_training(None, [], [], lambda *a: None, F_MAX)
