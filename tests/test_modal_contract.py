"""The modal contract (slabtrack.modal.request; docs/modal.md, "The modal contract").

References:
* K⁻¹ at the rail DOFs by SciPy's sparse direct solve of the whole K (``scipy.sparse.linalg.spsolve``, not the
  project's factorisation wrapper) for the static flexibility, whichever stage forms it (the class solver that
  declares it — here by LAPACK's inverse of K_χ — or the stage's own jobs);
* the cache keys of the release before the contract: ``modal_basis`` must hash the same literal options (the
  keys of tests/test_stable_keys.py and tests/test_modal_cache.py must not move);
* determinism: the forked class workers give the serial result bitwise.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from slabtrack.config import load_config
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.cache import cache_key
from slabtrack.modal.real import SolvedModes
from slabtrack.modal.request import ClassSolver, CmsSolver, ExactSolver, ModalRequest
from slabtrack.modal.solve import modal_basis, model_symmetries, rail_dofs
from slabtrack.modal.stream import ModeOperator
from slabtrack.modal.symmetric import class_workers, symmetric_real_modes

LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
F_CUT = 150.0

pytestmark = pytest.mark.usefixtures("one_blas_thread")


@pytest.fixture(scope="module")
def track():
    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}})
    m = build_track3d(cfg)
    return cfg, m, model_symmetries(m, cfg.modal)


@dataclasses.dataclass(frozen=True)
class _InverseSolver:
    """Exact class modes that declare the static flexibility and give it by LAPACK's inverse of K_χ."""

    inner: ExactSolver

    @property
    def provides_flexibility(self) -> bool:
        return True

    def solve(self, K, M, dof_x, *, flexibility_dofs=None, progress=None, progress_total=None):
        modes = self.inner.solve(K, M, dof_x).modes
        inv = None if flexibility_dofs is None else la.inv(K.toarray())[np.ix_(flexibility_dofs, flexibility_dofs)]
        return SolvedModes(modes, inv)


def test_solvers_declare_their_capabilities():
    exact, cms = ExactSolver(100.0), CmsSolver(np.array([0.0, 1.0]), 150.0, 100.0, 300.0)
    assert isinstance(exact, ClassSolver) and isinstance(cms, ClassSolver)
    assert not exact.provides_flexibility and cms.provides_flexibility


def test_a_request_with_resultants_needs_their_key():
    op = ModeOperator(shapes={"y": (1,)}, dtype=np.dtype(np.float64), apply=lambda B: {"y": B[:1]})
    with pytest.raises(ValueError, match="extras_key"):
        ModalRequest(fmax=100.0, resultants=op)
    req = ModalRequest(fmax=100.0, keep=np.arange(3), resultants=op, resultants_key="y-v1")
    assert req.streamed and req.rows_only
    assert not dataclasses.replace(req, keep_full=True).rows_only
    with pytest.raises(dataclasses.FrozenInstanceError):
        req.fmax = 200.0


@pytest.mark.parametrize("declared", [False, True])
def test_static_flexibility_follows_the_declared_capability(track, declared):
    """With a solver that declares ``provides_flexibility`` the class stage takes each class's K_χ⁻¹ from it;
    without, it forms the class shares in jobs of its own.  Both sum to K⁻¹ at the rail DOFs (SciPy's solve)."""
    _, m, gens = track
    dofs = rail_dofs(m)
    inner = ExactSolver(F_CUT, method="sparse")
    solver = _InverseSolver(inner) if declared else inner
    stage = symmetric_real_modes(m.K, m.M, m.dof_x, solver,
                                 ModalRequest(fmax=F_CUT, symmetry=tuple(gens), flexibility_dofs=dofs))
    unit = sp.csc_matrix((np.ones(dofs.size), (dofs, np.arange(dofs.size))), shape=(m.n_dofs, dofs.size))
    want = np.asarray(spla.spsolve(sp.csc_matrix(m.K), unit).todense())[dofs]
    np.testing.assert_allclose(stage.static_flexibility, want, rtol=0, atol=1e-9 * np.abs(want).max())
    assert "static_flexibility" not in stage.real.meta
    assert all("static_flexibility" not in rec["meta"] for rec in stage.real.meta["classes"])


def test_forked_workers_sum_the_flexibility_bitwise_as_one(track):
    """The class shares of K⁻¹ are summed in the serial job order whatever order the workers finish in."""
    _, m, gens = track
    if class_workers(2, 4) < 2:
        pytest.skip("fork not available here")
    request = ModalRequest(fmax=F_CUT, symmetry=tuple(gens), flexibility_dofs=rail_dofs(m))
    solver = ExactSolver(F_CUT, method="sparse")
    one = symmetric_real_modes(m.K, m.M, m.dof_x, solver, request, workers=1)
    two = symmetric_real_modes(m.K, m.M, m.dof_x, solver, request, workers=2)
    assert np.array_equal(one.real.omega2, two.real.omega2)
    assert np.array_equal(one.static_flexibility, two.static_flexibility)


def _arrays_in(value) -> list[str]:
    if isinstance(value, np.ndarray):
        return ["array"]
    if isinstance(value, dict):
        return [f"{k}.{p}" for k, v in value.items() for p in _arrays_in(v)]
    if isinstance(value, list | tuple):
        return [p for v in value for p in _arrays_in(v)]
    return []


def test_a_streamed_cms_basis_keeps_the_cache_key_of_before(track, tmp_path):
    """The symmetric, rows-only CMS basis with streamed resultants: ``modal_basis`` hashes the literal options
    of the release before the contract (its cache key does not move), its class stage's meta holds only
    descriptive records (no arrays), and the kept rows and resultants are those of the full Φ (``keep_full``)."""
    cfg, m, _ = track
    rng = np.random.default_rng(0)
    L = sp.random(20, m.n_dofs, density=0.01, random_state=1, format="csr")
    op = ModeOperator(shapes={"probe": (20,)}, dtype=np.dtype(np.float64), apply=lambda B: {"probe": L @ B})
    keep = rng.choice(m.n_dofs, 5, replace=False)
    mc = cfg.modal.model_copy(update={"fmax": F_CUT, "method": "cms", "cache_dir": str(tmp_path / "a")})
    lean = modal_basis(m, mc, keep_dofs=keep, extras=op, extras_key="probe-v1")
    before = {"fmax": F_CUT, "real_mode_factor": 1.5, "static_correction": True, "method": "cms", "all_modes": False,
              "complex_coverage_damping": 0.3, "cms_mode_factor": 3.0, "symmetry": ["y", "x"],
              "extras_key": "probe-v1"}
    kept = np.unique(np.concatenate([rail_dofs(m), keep]))
    assert lean.meta["cache_key"] == cache_key(m, before, kept)
    assert lean.meta["streamed"] and not _arrays_in(lean.meta)
    full = modal_basis(m, mc.model_copy(update={"keep_full": True, "cache_dir": str(tmp_path / "b")}),
                       keep_dofs=keep, extras=op, extras_key="probe-v1")
    assert full.meta["cache_key"] == cache_key(m, before | {"keep_full": True}, kept)
    assert np.array_equal(lean.lam, full.lam)
    assert np.allclose(lean.real_shapes, np.asarray(full.full_shapes)[kept], rtol=0, atol=1e-14)
    assert np.allclose(lean.extras["probe"], L @ np.asarray(full.full_shapes), rtol=0, atol=1e-12)
    np.testing.assert_allclose(lean.residual_flexibility, full.residual_flexibility, rtol=0,
                               atol=1e-12 * np.abs(full.residual_flexibility).max())
