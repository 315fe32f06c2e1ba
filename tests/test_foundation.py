"""Non-uniform Winkler foundation (slabtrack.fe.foundation; docs/fe_model.md, Non-uniform support).

References:
* today's uniform assembly: zones or a map that equal the uniform bed reproduce its K and C to round-off,
  and a uniform track keeps its model inputs (and so its cache keys, tests/test_stable_keys.py);
* the support's resultant under a rigid vertical translation: uᵀKu = ∫ k_f dA over the supported area
  (rails, pads, slab mat and concrete are strain-free in a rigid motion), exact for element-aligned voids;
* lognormal statistics (e.g. Vanmarcke, *Random Fields*, 1983; Fenton & Griffiths, *Risk Assessment in
  Geotechnical Engineering*, 2008): E[k] = k̄, CoV, the correlation of ln k at a lag equal to the
  gstools model's, ρ_k = (exp(σ²ρ_g) − 1)/(exp(σ²) − 1); each within its sampling interval;
* mirror symmetry (Zienkiewicz & Taylor, "symmetry and repeatability"): a void under one rail keeps
  only the reflections that map it onto itself, and the parity-class solve keeps the Sturm count of
  the whole-model solve.
"""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.foundation import foundation_support, lognormal_factor
from slabtrack.fe.track2d import build_track2d
from slabtrack.fe.track3d import build_track3d

# 8 panels of 3 seats (15.6 m), 4 shell panels in the middle, 0.5 m elements: a few thousand DOFs
LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
BASE = {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}}
L_MODEL, W2 = 24 * 0.65, 3.2


def _cfg(foundation: dict | None = None, **track):
    t = {**BASE["track"], **track}
    if foundation is not None:
        t["foundation"] = foundation
    return load_config(None, {"track": t})


@pytest.fixture(scope="module")
def uniform3d():
    return build_track3d(_cfg())


def _assert_same(A, B):
    d = abs(A - B)
    assert d.nnz == 0 or d.max() <= 1e-13 * abs(B).max()


WHOLE = {"x_min": 0.0, "x_max": L_MODEL, "y_min": -W2 / 2, "y_max": W2 / 2}


def test_uniform_zone_reproduces_todays_matrices(uniform3d):
    """Reference: the uniform assembly (beam_layer_matrices, winkler_block) of today's builder."""
    m = build_track3d(_cfg({"zones": [{**WHOLE, "stiffness": 100e6}]}))
    _assert_same(m.K, uniform3d.K)
    _assert_same(m.C, uniform3d.C)
    _assert_same(m.M, uniform3d.M)
    assert "foundation" not in uniform3d.inputs and "foundation" in m.inputs
    assert uniform3d.parts.foundation is None


def test_uniform_map_reproduces_todays_matrices(uniform3d, tmp_path):
    x, y = np.meshgrid([0.0, 5.0, L_MODEL], [-1.6, 0.3, 1.6], indexing="ij")
    path = tmp_path / "k.csv"
    rows = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 100e6)])
    np.savetxt(path, rows, delimiter=",", header="x_m,y_m,stiffness_N_per_m3", comments="")
    m = build_track3d(_cfg({"map": str(path)}))
    _assert_same(m.K, uniform3d.K)
    _assert_same(m.C, uniform3d.C)  # damping from the uniform ratio c_f/k_f


def test_uniform_zone_reproduces_the_2d_matrices():
    """Reference: today's uniform 2D foundation (weighted_shape_gram)."""
    base = build_track2d(_cfg())
    m = build_track2d(_cfg({"zones": [{**WHOLE, "stiffness": 100e6, "damping": 82e3}]}))
    _assert_same(m.K, base.K)
    _assert_same(m.C, base.C)


def _rigid_w(model) -> np.ndarray:
    """Reduced vector of a unit rigid vertical translation of the whole track."""
    p = model.parts
    q = np.zeros(p.dofs.n_full_dofs)
    q[p.rails.node_dofs[..., 0]] = 1.0
    q[p.beams.node_dofs[:, 2]] = 1.0
    q[p.shell.node_dofs[:, 2]] = 1.0
    return q[p.dofs.retained]


def test_void_removes_exactly_its_springs():
    """Reference: uᵀKu of a rigid translation = k_f × supported area (free ends: the translation is
    admissible).  Voids on element edges: one in the shell zone (0.5 m grid from x = 3.9 m, y = ±1.6 m;
    ~0.4 m panel elements do not matter, the roadbed grid does) and one in a beam zone (whole section)."""
    free = {"end_condition": "free"}
    lay = {**LAYOUT, **free}
    m0 = build_track3d(_cfg(layout=lay))
    xs0 = m0.parts.layout.shell_x[0]
    sh = m0.parts.shell
    corners = sh.nodes[np.unique(sh.elements[sh.n_panel_elements:, :4])]  # roadbed element corners
    road_x, road_y = np.unique(corners[:, 0]), np.unique(corners[:, 1])
    x0, x1 = road_x[road_x > xs0 + 1.0][[0, 2]]
    y0, y1 = road_y[road_y > 0.2][[0, 2]]
    voids = [{"x_min": x0, "x_max": x1, "y_min": y0, "y_max": y1},
             {"x_min": 0.0, "x_max": 1.3, "y_min": -W2 / 2, "y_max": W2 / 2}]
    m = build_track3d(_cfg({"voids": voids}, layout=lay))
    u0, u = _rigid_w(m0), _rigid_w(m)
    k = 100e6
    assert u0 @ (m0.K @ u0) == pytest.approx(k * L_MODEL * W2, rel=1e-12)
    area = L_MODEL * W2 - (x1 - x0) * (y1 - y0) - 1.3 * W2
    assert u @ (m.K @ u) == pytest.approx(k * area, rel=1e-12)
    assert u @ (m.C @ u) == pytest.approx(82e3 * area, rel=1e-12)
    assert np.all(np.linalg.eigvalsh(m.K[:200, :200].toarray()) > -1e-6 * abs(m.K).max())


def test_zone_damping_and_override_order():
    sup = foundation_support(_cfg({"zones": [{**WHOLE, "stiffness": 50e6},
                                             {"x_min": 1, "x_max": 2, "y_min": 0, "y_max": 1, "stiffness": 200e6,
                                              "damping": 1e5}],
                                   "voids": [{"x_min": 1.5, "x_max": 1.8, "y_min": 0, "y_max": 0.5}]}).track.foundation,
                             L_MODEL, W2)
    k, c = sup.at(np.array([0.5, 1.2, 1.6]), np.array([0.0, 0.5, 0.2]))
    np.testing.assert_array_equal(k, [50e6, 200e6, 0.0])
    np.testing.assert_allclose(c, [82e3 / 2, 1e5, 0.0])


@pytest.mark.parametrize(
    "body, message",
    [
        ("x_m,y_m,stiffness_N_per_m3\n0,-2,1e8\n20,-2,1e8\n0,2,1e8\n", "not a complete grid"),
        ("x_m,y_m,stiffness_N_per_m3\n0,-2,1e8\n20,-2,nan\n0,2,1e8\n20,2,1e8\n", "NaN"),
        ("x_m,y_m,stiffness_N_per_m3\n0,-2,1e8\n20,-2,-1\n0,2,1e8\n20,2,1e8\n", "negative"),
        ("x_m,y_m,stiffness_N_per_m3\n0,-2,1e8\n10,-2,1e8\n0,2,1e8\n10,2,1e8\n", "the model 0"),
        ("x_m,y_m,stiffness_N_per_m3\n0,-1,1e8\n20,-1,1e8\n0,1,1e8\n20,1,1e8\n", "the roadbed"),
        ("x,y,k\n0,0,1\n", "columns must be"),
    ],
)
def test_bad_maps_are_one_line_errors(tmp_path, body, message):
    path = tmp_path / "k.csv"
    path.write_text(body)
    with pytest.raises(SlabtrackInputError) as e:
        build_track3d(_cfg({"map": str(path)}))
    assert e.value.field == "track.foundation.map" and message in e.value.message
    assert "\n" not in str(e.value)


def test_missing_map_and_zone_outside_the_model(tmp_path):
    with pytest.raises(SlabtrackInputError, match="file not found"):
        build_track2d(_cfg({"map": str(tmp_path / "none.csv")}))
    with pytest.raises(SlabtrackInputError) as e:
        build_track3d(_cfg({"voids": [{"x_min": 10, "x_max": 30, "y_min": -1, "y_max": 1}]}))
    assert e.value.field == "track.foundation.voids.0.x_max"
    with pytest.raises(ValueError, match="cov"):
        _cfg({"field": {"cov": 2.5, "correlation_length_x": 5, "correlation_length_y": 1}})


def test_a_map_along_x_is_interpolated_linearly(tmp_path):
    path = tmp_path / "k.csv"
    path.write_text("x_m,y_m,stiffness_N_per_m3,damping\n0,0,50e6,4e4\n20,0,150e6,12e4\n")
    sup = foundation_support(_cfg({"map": str(path)}).track.foundation, L_MODEL, W2)
    k, c = sup.at(np.array([5.0, 10.0]), np.array([1.5, -0.3]))
    np.testing.assert_allclose(k, [75e6, 100e6], rtol=1e-14)
    np.testing.assert_allclose(c, [6e4, 8e4], rtol=1e-14)


@pytest.mark.parametrize("model", ["exponential", "gaussian"])
def test_random_field_statistics(model):
    """Reference: the lognormal target (mean k̄, CoV) and the gstools correlation of ln k at a lag
    (exp(−τ/ℓ) or exp(−πτ²/4ℓ²)), over 400 realisations (seeds 0…399); intervals ±3.5 standard errors."""
    from types import SimpleNamespace

    n, cov, lx, ly, lag = 400, 0.3, 4.0, 1.0, 3.0
    x = np.array([5.0, 5.0 + lag, 5.0])
    y = np.array([0.0, 0.0, 0.6])
    f = np.array([
        lognormal_factor(SimpleNamespace(cov=cov, correlation_length_x=lx, correlation_length_y=ly, model=model,
                                         seed=s), x, y)
        for s in range(n)
    ])
    assert np.all(f > 0)
    k = f[:, 0]
    assert abs(k.mean() - 1.0) <= 3.5 * cov / np.sqrt(n)
    s2 = np.log1p(cov**2)
    # CoV: standard error of a sample SD of ln k ≈ σ/√(2n); compare in the log domain
    g = np.log(f) + 0.5 * s2
    assert abs(g[:, 0].std(ddof=1) - np.sqrt(s2)) <= 3.5 * np.sqrt(s2) / np.sqrt(2 * n)
    # sample CoV: SE ≈ CoV·√((1 + 2 CoV²)/(2n)) (delta method, near-normal sample)
    assert abs(k.std(ddof=1) / k.mean() - cov) <= 3.5 * cov * np.sqrt((1 + 2 * cov**2) / (2 * n))
    rho_target = np.exp(-lag / lx) if model == "exponential" else np.exp(-np.pi * lag**2 / (4 * lx**2))
    r = np.corrcoef(g[:, 0], g[:, 1])[0, 1]
    # Fisher z: SE 1/√(n − 3)
    assert abs(np.arctanh(r) - np.arctanh(rho_target)) <= 3.5 / np.sqrt(n - 3)
    rho_k = (np.exp(s2 * rho_target) - 1) / (np.exp(s2) - 1)
    assert abs(np.arctanh(np.corrcoef(f[:, 0], f[:, 1])[0, 1]) - np.arctanh(rho_k)) <= 3.5 / np.sqrt(n - 3)
    rho_y = np.exp(-0.6 / ly) if model == "exponential" else np.exp(-np.pi * 0.36 / (4 * ly**2))
    assert abs(np.arctanh(np.corrcoef(g[:, 0], g[:, 2])[0, 1]) - np.arctanh(rho_y)) <= 3.5 / np.sqrt(n - 3)


def test_random_field_in_the_model_is_one_realisation():
    """The shell and beam zones sample one continuous realisation; damping follows stiffness."""
    cfg = _cfg({"field": {"cov": 0.3, "correlation_length_x": 5.0, "correlation_length_y": 2.0, "seed": 7}})
    sup = foundation_support(cfg.track.foundation, L_MODEL, W2)
    x = np.linspace(0, L_MODEL, 50)
    k1, c1 = sup.at(x, 0 * x)
    k2, _ = sup.at(x[::-1], 0 * x)
    np.testing.assert_array_equal(k1, k2[::-1])
    np.testing.assert_allclose(c1 / k1, 82e3 / 100e6, rtol=1e-14)
    assert np.all(k1 > 0) and k1.std() > 0.05 * 100e6
    m = build_track3d(cfg)
    assert m.inputs["foundation"]["gstools"]


@pytest.mark.parametrize("void, kept", [
    ({"x_min": L_MODEL / 2 - 0.5, "x_max": L_MODEL / 2 + 0.5, "y_min": 0.5, "y_max": 1.0}, ["x"]),
    ({"x_min": 5.0, "x_max": 6.0, "y_min": -1.0, "y_max": 1.0}, ["y"]),
    ({"x_min": 7.2, "x_max": 7.75, "y_min": 0.5, "y_max": 1.0}, []),
])
def test_void_keeps_only_the_reflections_that_hold(void, kept):
    """Reference: the void maps onto itself under x → L − x only (centred under one rail), under y → −y
    only (centred laterally), or neither (under one rail seat); the check of K, M, C decides."""
    from slabtrack.modal.solve import model_symmetries

    cfg = _cfg({"voids": [void]})
    m = build_track3d(cfg)
    assert [g.name for g in model_symmetries(m, cfg.modal)] == kept


def test_void_under_one_rail_keeps_the_sturm_certificate():
    """Reference: the whole-model sparse solve (symmetry off) of the same model: Sturm count and
    eigenvalues of the parity-class solve with the one reflection that holds."""
    from slabtrack.modal.solve import modal_basis

    small = {"n_seats": 12, "seats_per_panel": 3, "shell_panels": 2}  # 7.8 m, 4 panels, 2 shells centred
    void = {"x_min": 3.9 - 0.5, "x_max": 3.9 + 0.5, "y_min": 0.5, "y_max": 1.0}
    cfg = _cfg({"voids": [void]}, layout=small)
    m = build_track3d(cfg)
    on = modal_basis(m, cfg.updated({"modal": {"fmax": 120.0, "method": "sparse", "static_correction": False}}).modal, cache=False)
    off = modal_basis(m, cfg.updated({"modal": {"fmax": 120.0, "method": "sparse", "static_correction": False, "symmetry": "off"}}).modal,
                      cache=False)
    assert on.meta["symmetry"]["reflections"] == ["x"]
    assert on.meta["sturm_count"] == off.meta["sturm_count"] > 0
    np.testing.assert_allclose(on.lam, off.lam, rtol=1e-8)
