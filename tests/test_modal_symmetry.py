"""Mirror symmetry of the 3D track and the parity-class modal solve (slabtrack.fe.symmetry,
slabtrack.modal.symmetric).

References:
* the exact generalised eigenvalues of the whole K, M from LAPACK (dense ``scipy.linalg.eigh``, no
  symmetry used) and the whole-model sparse solve of our own code with ``symmetry = "off"``;
* group theory: a reflection is an involution, the two reflections commute, and the parity
  subspaces of the group they generate are mutually orthogonal and together span ℝⁿ, with K, M, C
  block diagonal in them (Schur's lemma);
* Rayleigh–Ritz theory for the CMS class solves (upper bounds; error ≤ 0.3 % below the frequency
  of interest, the bound of the whole-model CMS test in test_modal_cms.py).
"""

from __future__ import annotations

import multiprocessing as mp
import pickle

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.config import load_config
from slabtrack.errors import NumericalCheckError, SlabtrackInputError
from slabtrack.fe.symmetry import is_symmetry_of, parity_classes
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.complex import complex_modes, merge_complex_modes, project_damping
from slabtrack.modal.real import check_m_orthonormal
from slabtrack.modal.receptance import receptance_modal
from slabtrack.modal.request import ClassSolver, ComplexStep, ExactSolver, ModalRequest
from slabtrack.modal.solve import modal_basis, model_symmetries
from slabtrack.modal.symmetric import class_workers, scatter_modes, symmetric_real_modes

F_CHECK = 300.0
LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}

pytestmark = pytest.mark.usefixtures("one_blas_thread")


@pytest.fixture(scope="module")
def track():
    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}})
    return cfg, build_track3d(cfg)


@pytest.fixture(scope="module")
def gens(track):
    cfg, m = track
    return model_symmetries(m, cfg.modal)


@pytest.fixture(scope="module")
def exact(track):
    _, m = track
    return la.eigh(m.K.toarray(), m.M.toarray(), eigvals_only=True,
                   subset_by_value=(-np.inf, (2 * np.pi * 2 * F_CHECK) ** 2))


def _dense_solver(f_max):
    return ExactSolver(f_max, method="dense")


class _Projection:
    """A class step that returns the class's projected damping Φ_χᵀ C_χ Φ_χ (to compare it with ΦᵀCΦ)."""

    def __call__(self, real, C=None, projection=None):
        return projection


def _request(gens, step=None):
    return ModalRequest(fmax=F_CHECK, symmetry=tuple(gens), complex_step=step)


def test_both_reflections_are_verified_involutions_that_commute(track, gens):
    _, m = track
    assert [g.name for g in gens] == ["y", "x"]
    ident = np.arange(m.n_dofs)
    for g in gens:
        gg = g.compose(g)
        assert np.array_equal(gg.perm, ident) and np.all(gg.sign == 1)
        assert all(is_symmetry_of(g, A) for A in (m.K, m.M, m.C))
        assert np.any(g.perm != ident)
    a, b = gens[0].compose(gens[1]), gens[1].compose(gens[0])
    assert np.array_equal(a.perm, b.perm) and np.array_equal(a.sign, b.sign)


def test_a_wrong_sign_is_not_a_symmetry(track, gens):
    """The check is not vacuous: flipping the sign of the rail w DOFs breaks K's invariance."""
    _, m = track
    g = gens[0]
    w = m.rails[0].w_dofs
    sign = g.sign.copy()
    sign[w[w >= 0]] *= -1
    bad = type(g)("bad", g.perm, sign)
    assert not is_symmetry_of(bad, m.K)


def test_off_centre_shell_zone_keeps_only_the_lateral_reflection():
    # 8 panels, 3 shell panels from panel 2: 2 beam panels on the left, 3 on the right
    cfg = load_config(None, {"track": {"layout": {**LAYOUT, "shell_panels": 3}, "mesh": {"element_size": 0.5}}})
    m = build_track3d(cfg)
    assert [g.name for g in model_symmetries(m, cfg.modal)] == ["y"]
    assert model_symmetries(m, cfg.updated({"modal": {"symmetry": "off"}}).modal) == []


def test_parity_subspaces_split_the_space_orthogonally(track, gens):
    _, m = track
    classes = parity_classes(gens, m.dof_x)
    assert len(classes) == 4 and sum(c.n_dofs for c in classes) == m.n_dofs
    V = sp.hstack([c.basis for c in classes]).toarray()
    np.testing.assert_allclose(V.T @ V, np.eye(m.n_dofs), atol=1e-13)
    scale = abs(m.K).max()
    for a in range(4):
        for b in range(a + 1, 4):
            cross = classes[a].basis.T @ m.K @ classes[b].basis
            assert cross.nnz == 0 or abs(cross).max() <= 1e-12 * scale


def test_class_solve_gives_the_lapack_eigenvalues(track, gens, exact):
    _, m = track
    f_max = 2 * F_CHECK
    solver = _dense_solver(f_max)
    assert isinstance(solver, ClassSolver) and not solver.provides_flexibility  # declared, not looked up
    stage = symmetric_real_modes(m.K, m.M, m.dof_x, solver, _request(gens))
    real = stage.real
    assert stage.class_outputs is None and stage.static_flexibility is None
    assert np.array_equal(np.bincount(stage.parity_class), [rec["n_modes"] for rec in real.meta["classes"]])
    np.testing.assert_allclose(real.omega2, exact, rtol=1e-9)
    assert real.sturm_count == exact.size
    assert np.all(np.diff(real.omega2) >= 0)
    assert check_m_orthonormal(real.Phi, m.M, 1e-8) < 1e-8
    rq = np.einsum("ij,ij->j", real.Phi, m.K @ real.Phi)
    np.testing.assert_allclose(rq, real.omega2, rtol=1e-8)
    # each mode has one parity: P φ = ±φ for both reflections
    for g in gens:
        P = g.matrix()
        dot = np.einsum("ij,ij->j", real.Phi, m.M @ (P @ real.Phi))
        np.testing.assert_allclose(np.abs(dot), 1.0, atol=1e-9)


def test_forked_workers_match_the_serial_solve(track, gens):
    _, m = track
    if class_workers(2, 4) < 2:
        pytest.skip("fork not available here")
    f_max = 2 * F_CHECK
    solve = _dense_solver(f_max)

    s1 = symmetric_real_modes(m.K, m.M, m.dof_x, solve, _request(gens, _Projection()), C=m.C, workers=1)
    s2 = symmetric_real_modes(m.K, m.M, m.dof_x, solve, _request(gens, _Projection()), C=m.C, workers=2)
    (r1, o1), (r2, o2) = (s1.real, s1.class_outputs), (s2.real, s2.class_outputs)
    assert r2.meta["workers"] == 2
    np.testing.assert_allclose(r2.omega2, r1.omega2, rtol=1e-12)
    for (c1, rows1), (c2, rows2) in zip(o1, o2, strict=True):
        assert np.array_equal(rows1, rows2)
        np.testing.assert_allclose(c2, c1, rtol=1e-10, atol=1e-10 * abs(c1).max())


def test_class_damping_projection_is_the_whole_projection(track, gens):
    """Per class Φ_χᵀC_χΦ_χ equals the blocks of ΦᵀCΦ, and the blocks between classes vanish."""
    _, m = track
    stage = symmetric_real_modes(m.K, m.M, m.dof_x, _dense_solver(2 * F_CHECK), _request(gens, _Projection()),
                                 C=m.C)
    real, out = stage.real, stage.class_outputs
    whole = project_damping(real.Phi, m.C)
    assembled = np.zeros_like(whole)
    for Cr, rows in out:
        assembled[np.ix_(rows, rows)] = Cr
    np.testing.assert_allclose(assembled, whole, atol=1e-9 * abs(whole).max())


def test_complex_modes_by_class_match_one_block(track, gens):
    _, m = track
    step = ComplexStep(F_CHECK, dense_max_modes=2000, per_shift=300, coverage_damping=0.3, decouple_tol=1e-5)
    stage = symmetric_real_modes(m.K, m.M, m.dof_x, _dense_solver(2 * F_CHECK), _request(gens, step), C=m.C)
    real, out = stage.real, stage.class_outputs
    merged = merge_complex_modes(out, real.n_modes)
    whole = complex_modes(real, m.C, F_CHECK, decouple_tol=0.0)
    assert merged.info["n_blocks"] == 4 and whole.info["n_blocks"] == 1
    np.testing.assert_allclose(merged.lam, whole.lam, rtol=1e-9)
    # the same mode shapes (up to a sign: the a_r = 1 normalisation fixes the scale only)
    pick = [0, merged.lam.size // 2, merged.lam.size - 1]
    for r in pick:
        a, b = real.Phi @ merged.Z[:, r], real.Phi @ whole.Z[:, r]
        assert min(np.abs(a - b).max(), np.abs(a + b).max()) <= 1e-6 * np.abs(b).max()


def test_modal_basis_symmetric_matches_whole_model_solve(track):
    cfg, m = track
    on = modal_basis(m, cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse"}}).modal, cache=False)
    off = modal_basis(m, cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse", "symmetry": "off"}}).modal,
                      cache=False)
    assert on.meta["symmetry"]["reflections"] == ["y", "x"] and off.meta["symmetry"] is None
    assert on.meta["cache_key"] != off.meta["cache_key"]
    assert on.meta["sturm_count"] == off.meta["sturm_count"]
    np.testing.assert_allclose(on.lam, off.lam, rtol=1e-8)
    x0 = 0.37 * m.parts.layout.length  # off the mirror plane: all four classes respond
    f = np.linspace(20.0, 250.0, 12)
    h_on = receptance_modal(on, x0, x0 + 1.3, f)
    h_off = receptance_modal(off, x0, x0 + 1.3, f)
    np.testing.assert_allclose(h_on, h_off, rtol=1e-6)


def test_cms_by_class_is_accurate(track, exact):
    cfg, m = track
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "cms", "cms_mode_factor": 4.0}}).modal
    assert mc.symmetry == "auto" and mc.cms_cuts_per_panel is None  # automatic: one cut per panel here
    b = modal_basis(m, mc, cache=False)
    assert b.meta["real_method"] == "cms" and len(b.meta["symmetry"]["classes"]) == 4
    # per class (x ≤ L/2): the beam zone and the two shell panels, uncut (each well below SUBSTRUCTURE_DOFS)
    assert b.meta["cms"]["n_substructures"] == 4 * 3
    lam_c = (2 * np.pi * F_CHECK) ** 2
    nu = int(np.sum(exact < lam_c))
    assert b.meta["sturm_count"] == nu
    f_cms = b.real_frequencies_hz
    f_ref = np.sqrt(exact[: f_cms.size]) / (2 * np.pi)
    assert np.all(f_cms >= f_ref * (1 - 1e-9))  # Ritz upper bounds
    assert np.max(f_cms[:nu] / f_ref[:nu] - 1) < 3e-3


def test_scatter_modes_is_the_sparse_product(track, gens):
    _, m = track
    cls = parity_classes(gens, m.dof_x)[3]
    rng = np.random.default_rng(1)
    Phi_c = rng.standard_normal((cls.n_dofs, 7))
    cols = np.array([9, 0, 4, 2, 7, 5, 1])
    out = np.full((m.n_dofs, 10), np.nan)
    scatter_modes(out, cols, cls.basis, Phi_c)
    np.testing.assert_allclose(out[:, cols], cls.basis @ Phi_c, rtol=0, atol=1e-15)
    assert np.all(np.isnan(out[:, [3, 6, 8]]))


def test_no_forking_inside_a_daemonic_process():
    assert class_workers(1, 4) == 1
    assert class_workers(8, 4) <= 4
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    if ctx is None:
        pytest.skip("fork not available")
    with ctx.Pool(1) as pool:  # pool workers are daemonic
        assert pool.apply(class_workers, (2, 4)) == 1


def test_errors_survive_pickling():
    """Errors raised in a class worker reach the parent with their fields."""
    e = pickle.loads(pickle.dumps(NumericalCheckError("Sturm count", "3 ≠ 4")))
    assert isinstance(e, NumericalCheckError) and e.quantity == "Sturm count" and "3 ≠ 4" in str(e)
    f = pickle.loads(pickle.dumps(SlabtrackInputError("modal.fmax", "must be > 0")))
    assert f.field == "modal.fmax"


def test_automatic_cuts_size_the_substructures_of_the_solved_classes(track, monkeypatch):
    """``cms_cuts_per_panel = None``: each panel is cut into ⌈(largest panel DOFs of a parity class) /
    SUBSTRUCTURE_DOFS⌉ parts, counted on the classes that are solved; the basis and its cache key are those
    of the same number given explicitly."""
    from slabtrack.modal import cms, solve

    cfg, m = track
    classes = parity_classes(solve.symmetry_candidates(m, cfg.modal), m.dof_x)
    dof_xs = [c.dof_x for c in classes]
    joints = cms.track_cuts(m.parts, 1)
    largest = max(int(np.histogram(x, bins=joints)[0].max()) for x in dof_xs)  # counted by hand
    assert cms.cuts_per_panel(m.parts, dof_xs) == 1  # this 0.5 m mesh: far below the default size
    monkeypatch.setattr(cms, "SUBSTRUCTURE_DOFS", largest // 2 + 1)
    assert cms.cuts_per_panel(m.parts, dof_xs) == 2
    assert cms.cuts_per_panel(m.parts, dof_xs, requested=3) == 3
    assert cms.cuts_per_panel(m.parts, [m.dof_x]) >= 3  # the whole track: the y mirror no longer halves a panel
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "cms"}}).modal
    auto = modal_basis(m, mc, cache=False)
    given = modal_basis(m, cfg.updated({"modal": {"fmax": F_CHECK, "method": "cms",
                                                  "cms_cuts_per_panel": 2}}).modal, cache=False)
    assert auto.meta["cache_key"] == given.meta["cache_key"]
    assert auto.meta["cms"]["n_substructures"] == given.meta["cms"]["n_substructures"] > 4 * 3
    np.testing.assert_array_equal(auto.lam, given.lam)


def test_finer_cuts_are_ritz_bounds_that_converge_with_the_cutoff(track, exact):
    """Two substructures per panel: still upper bounds and complete, and (Craig & Bampton) the
    error falls as the substructure cutoff rises."""
    cfg, m = track
    lam_c = (2 * np.pi * F_CHECK) ** 2
    nu = int(np.sum(exact < lam_c))
    err = []
    for factor in (3.0, 5.0):
        mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "cms", "cms_mode_factor": factor,
                                    "cms_cuts_per_panel": 2}}).modal
        b = modal_basis(m, mc, cache=False)
        assert b.meta["sturm_count"] == nu
        f_cms = b.real_frequencies_hz
        f_ref = np.sqrt(exact[: f_cms.size]) / (2 * np.pi)
        assert np.all(f_cms >= f_ref * (1 - 1e-9))
        err.append(np.max(f_cms[:nu] / f_ref[:nu] - 1))
    assert err[1] < err[0]


def test_symmetric_basis_round_trips_the_cache(track, tmp_path):
    cfg, m = track
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse", "cache_dir": str(tmp_path)}}).modal
    first = modal_basis(m, mc, cache=True)
    again = modal_basis(m, mc, cache=True)
    assert not first.meta["cache_hit"] and again.meta["cache_hit"]
    assert again.meta["symmetry"]["reflections"] == ["y", "x"]
    np.testing.assert_array_equal(again.lam, first.lam)


def test_a_cache_hit_skips_the_matrix_check(track, tmp_path, monkeypatch):
    """The key names the coordinate candidates; the (costly) matrix check runs on a miss only."""
    import slabtrack.modal.solve as solve_mod

    cfg, m = track
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "sparse", "cache_dir": str(tmp_path)}}).modal
    calls = []
    real_check = solve_mod.verified_symmetries
    monkeypatch.setattr(solve_mod, "verified_symmetries", lambda *a, **k: calls.append(1) or real_check(*a, **k))
    modal_basis(m, mc, cache=True)
    assert calls == [1]
    hit = modal_basis(m, mc, cache=True)
    assert hit.meta["cache_hit"] and calls == [1]


def test_worker_thread_limit_covers_mkl_once_loaded():
    """The forked class workers run with one thread in every loaded BLAS, MKL (PARDISO) included:
    two workers with MKL's default threads would oversubscribe the cores."""
    pytest.importorskip("pypardiso")
    from pypardiso.pardiso_wrapper import PyPardisoSolver

    from slabtrack.modal.blas import _libraries, blas_threads

    PyPardisoSolver(mtype=-2)  # loads mkl_rt
    libs = _libraries()
    mkl = [(lib, g) for lib, _s, g in libs if "mkl" in lib._name]
    assert mkl, "mkl_rt is loaded but not found"
    before = [int(getattr(lib, g)()) for lib, g in mkl]
    with blas_threads(1):
        assert all(int(getattr(lib, g)()) == 1 for lib, g in mkl)
    assert [int(getattr(lib, g)()) for lib, g in mkl] == before


class _NoStore:
    """A substructure store that never holds anything (every class solves all its substructures)."""

    def get(self, key):
        return None

    def put(self, key, mu, Phi):
        pass

    def remove(self):
        pass

    key = staticmethod(lambda *a: "")


def test_classes_even_and_odd_in_x_share_the_substructures_off_the_mirror_plane(track, monkeypatch):
    """The classes that differ only in the x parity have equal K_ss, M_ss for every substructure whose
    interior does not touch x = 0.  Here (4 shell panels) the plane is a panel joint, whose DOFs are
    interface, so all three substructures of a class (the beam zone and two panels) are solved once per
    y parity: 2 × 3 of the 12.  (With the default 5 panels the centre panel spans the plane: 2 × 3 of 16.)
    The basis is bitwise the one solved without sharing (a hit is the stored result of the same inputs).
    One class worker: the count is deterministic."""
    cfg, m = track
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": "cms", "cms_mode_factor": 4.0, "workers": 1}}).modal
    shared = modal_basis(m, mc, cache=False)
    import slabtrack.modal.solve as solve_mod

    monkeypatch.setattr(solve_mod.SubstructureStore, "temporary", classmethod(lambda cls: _NoStore()))
    alone = modal_basis(m, mc, cache=False)
    assert shared.meta["cms"]["n_substructures"] == alone.meta["cms"]["n_substructures"] == 12
    assert shared.meta["cms"]["n_stored_substructures"] == 2 * 3
    assert alone.meta["cms"]["n_stored_substructures"] == 0
    for name in ("lam", "projection", "rail_shapes", "real_frequencies_hz"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(alone, name), err_msg=name)


def test_substructure_store_keys_the_exact_matrices(tmp_path):
    """The key ignores the storage order of a sparse matrix but not a changed entry; a missing or truncated
    entry is a miss (the substructure is solved), a stored one comes back exactly."""
    from slabtrack.modal.store import SubstructureStore

    rng = np.random.default_rng(0)
    A = sp.random(30, 30, density=0.2, random_state=1, format="csc") + sp.eye(30, format="csc")
    B = sp.csc_matrix(A.toarray())
    k = SubstructureStore.key(A, B, (1.0,))
    shuffled = A.tocoo()
    order = rng.permutation(shuffled.nnz)
    same = sp.csc_matrix((shuffled.data[order], (shuffled.row[order], shuffled.col[order])), shape=A.shape)
    assert SubstructureStore.key(same, B, (1.0,)) == k
    assert SubstructureStore.key(A, B, (2.0,)) != k
    C = A.copy()
    C.data[3] *= 1 + 1e-12
    assert SubstructureStore.key(C, B, (1.0,)) != k
    store = SubstructureStore(tmp_path)
    assert store.get(k) is None
    mu, Phi = rng.random(5), rng.standard_normal((30, 5))
    store.put(k, mu, Phi)
    got = store.get(k)
    np.testing.assert_array_equal(got[0], mu)
    np.testing.assert_array_equal(got[1], Phi)
    (tmp_path / f"{k}.npz").write_bytes((tmp_path / f"{k}.npz").read_bytes()[:100])
    assert store.get(k) is None


def test_static_flexibility_by_parity_class_equals_the_whole_model_solve(track, gens):
    """K⁻¹ at the rail DOFs from the four class factorisations (K is block diagonal in the parity classes)
    equals the one factorisation of the whole K (the residual flexibility of the static correction)."""
    from slabtrack.modal.complex import static_flexibility
    from slabtrack.modal.solve import rail_dofs

    _, m = track
    dofs = rail_dofs(m)
    whole = static_flexibility(m.K, dofs)
    by_class = static_flexibility(m.K, dofs, classes=parity_classes(gens, m.dof_x))
    np.testing.assert_allclose(by_class, whole, rtol=0, atol=1e-10 * np.abs(whole).max())
    assert np.array_equal(by_class, by_class.T)


@pytest.mark.parametrize(("method", "workers"), [("sparse", 1), ("sparse", 2), ("cms", 2)])
def test_class_workers_sum_the_static_flexibility_of_the_basis(track, method, workers):
    """The residual flexibility of a symmetric basis, whose K⁻¹ part the workers compute (jobs of their own,
    or inside each CMS class solve from its partition), equals the one factorisation of the whole K minus the
    kept modes' part (forked workers or not)."""
    from slabtrack.modal.complex import static_flexibility, static_modal_flexibility
    from slabtrack.modal.solve import rail_dofs

    cfg, m = track
    mc = cfg.updated({"modal": {"fmax": F_CHECK, "method": method, "workers": workers}}).modal
    assert mc.static_correction
    b = modal_basis(m, mc, cache=False)
    assert b.meta["symmetry"] is not None and "static_flexibility" not in b.meta
    dofs = rail_dofs(m)
    phi = b.real_shapes[np.searchsorted(b.real_dofs, dofs)] @ b.projection
    want = static_flexibility(m.K, dofs) - static_modal_flexibility(phi, b.lam, b.weight)
    np.testing.assert_array_equal(b.residual_dofs, dofs)
    np.testing.assert_allclose(b.residual_flexibility, want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_a_store_that_cannot_write_only_costs_time(tmp_path):
    """A full or read-only scratch folder: ``put`` does not raise, and ``get`` then misses (the class solves)."""
    from slabtrack.modal.store import SubstructureStore

    store = SubstructureStore(tmp_path / "missing" / "folder")  # writing there fails
    store.put("k", np.zeros(2), np.zeros((3, 2)))
    assert store.get("k") is None
