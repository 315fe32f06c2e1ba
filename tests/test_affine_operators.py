"""The parameter dependence of the 3D track's operators (slabtrack.fe.affine; docs/modal.md
"Parameter dependence of the operators").

References: a direct assembly (``build_track3d`` of the configuration with the changed t1, t2, k_f,
roadbed modulus and ``panel_E``) at random designs of the box; the element matrices of
``shell8.shell8_matrices`` at random thickness and modulus per element; the Galerkin projection
Vᵀ K(μ) V of the directly assembled operators.  Tolerances: the stated round-off bound
``ASSEMBLY_BOUND`` = 10⁻¹² (relative, Frobenius norm).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.affine import ASSEMBLY_BOUND, AffineTerm, TrackParameters, affine_operators
from slabtrack.fe.elements import shell8
from slabtrack.fe.symmetry import parity_classes
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.solve import model_symmetries

#: β ≠ 0 and an in-plane slab-mat ratio ≠ 1, so that every damping and shear term is exercised.
TRACK = {"mesh": {"element_size": 0.5}, "concrete_damping": 2e-4, "slab_mat": {"shear_stiffness_ratio": 0.4}}
WITH_BEAMS = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
ALL_SHELLS = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 8}
#: The design box sampled (t1, t2 in m; E in Pa; k_f in N/m³).
BOX = {"t1": (0.12, 0.35), "t2": (0.15, 0.45), "E_panel": (27e9, 44e9), "k_f": (40e6, 300e6),
       "E_roadbed": (2e9, 15e9)}


def _config(layout):
    return load_config(None, {"track": {**TRACK, "layout": layout}})


def _random_mu(rng) -> TrackParameters:
    return TrackParameters(**{k: float(rng.uniform(*b)) for k, b in BOX.items()})


def _direct(cfg, mu: TrackParameters):
    changed = cfg.updated({"design": {"t1": mu.t1, "t2": mu.t2},
                           "track": {"foundation": {"stiffness": mu.k_f}, "roadbed_E": mu.E_roadbed}})
    return build_track3d(changed, panel_E=mu.E_panel)


def _rel(a, b) -> float:
    diff = a - b
    na = sla.norm(diff) if hasattr(diff, "nnz") else np.linalg.norm(diff)
    nb = sla.norm(b) if hasattr(b, "nnz") else np.linalg.norm(b)
    return float(na / nb)


@pytest.fixture(scope="module")
def shells_only():
    cfg = _config(ALL_SHELLS)
    m = build_track3d(cfg)
    return cfg, m, affine_operators(m, cfg)


@pytest.fixture(scope="module")
def with_beams():
    cfg = _config(WITH_BEAMS)
    m = build_track3d(cfg)
    return cfg, m, affine_operators(m, cfg)


def test_shell_terms_are_the_element_matrices_at_any_thickness_and_modulus():
    """Reference: shell8_matrices at random t, E per element (distorted elements): membrane = E t ×,
    plate = E t³ × bending + E t × shear, mass gram as returned."""
    rng = np.random.default_rng(7)
    base = np.array(shell8.NODE_XI * 0.3)
    xy = base[None] + rng.uniform(-0.03, 0.03, (5, 8, 2))
    t, E, nu = rng.uniform(0.1, 0.5, 5), rng.uniform(10e9, 40e9, 5), 0.2
    full = shell8.shell8_matrices(xy, t, E, nu, 2400.0)
    terms = shell8.shell8_terms(xy, nu)
    Et, Et3 = (E * t)[:, None, None], (E * t**3)[:, None, None]
    assert _rel(Et * terms.membrane, full.K_membrane) < 1e-13
    assert _rel(Et3 * terms.bending + Et * terms.shear, full.K_plate) < 1e-13
    assert _rel(terms.gram, full.mass_gram) < 1e-14


def test_track_of_shells_is_affine_in_the_design_parameters(shells_only):
    """Reference: the direct assembly at 3 random designs of the box.  Every panel is a shell, so
    the remainder is empty and the monomial terms alone are the whole operator."""
    cfg, _, ops = shells_only
    assert ops.remainder.dofs.size == 0
    names = {t.name for t in ops.terms}
    assert {"1", "t1·E_panel", "t1^3·E_panel", "t2·E_roadbed", "t2^3·E_roadbed", "t1", "t1^3", "t2", "t2^3",
            "t1^2", "t2^2", "t1·t2", "k_f"} == names
    rng = np.random.default_rng(2024)
    for _ in range(3):
        mu = _random_mu(rng)
        direct = _direct(cfg, mu)
        for got, ref in zip(ops.assemble(mu), (direct.K, direct.C, direct.M), strict=True):
            assert _rel(got, ref) < ASSEMBLY_BOUND


def test_beam_zones_are_the_exact_remainder(with_beams):
    """Reference: the direct assembly at 3 random designs; the whole operator (terms + beam-zone
    remainder re-assembled at μ) within the stated bound, and the remainder confined to the beam
    DOFs (a few hundred of the model's)."""
    cfg, m, ops = with_beams
    assert 0 < ops.remainder.dofs.size < m.n_dofs / 4
    rng = np.random.default_rng(99)
    for _ in range(3):
        mu = _random_mu(rng)
        direct = _direct(cfg, mu)
        for got, ref in zip(ops.assemble(mu), (direct.K, direct.C, direct.M), strict=True):
            assert _rel(got, ref) < ASSEMBLY_BOUND


def test_reference_design_is_the_configuration(with_beams):
    """Reference: the configuration's own values (t1, t2, E_cm of the panel class, k_f, roadbed E)."""
    cfg, m, ops = with_beams
    mu = ops.reference
    assert (mu.t1, mu.t2, mu.k_f) == (cfg.design.t1, cfg.design.t2, cfg.track.foundation.stiffness)
    assert mu.E_panel == cfg.materials.concrete_class(cfg.design.panel_class).E_cm
    assert mu.E_roadbed == cfg.materials.roadbed.E
    for got, ref in zip(ops.assemble(mu), (m.K, m.C, m.M), strict=True):
        assert _rel(got, ref) < ASSEMBLY_BOUND


def test_projected_terms_are_the_galerkin_projection(with_beams):
    """Reference: Vᵀ A(μ) V of the directly assembled K, C, M for an orthonormal V (QR of a seeded
    Gaussian matrix) — the reduced terms plus the projected remainder."""
    cfg, m, ops = with_beams
    rng = np.random.default_rng(5)
    V, _ = np.linalg.qr(rng.standard_normal((m.n_dofs, 12)))
    red = ops.project(V)
    assert all(isinstance(t, AffineTerm) and t.K.shape == (12, 12) for t in red.terms)
    mu = _random_mu(rng)
    direct = _direct(cfg, mu)
    for got, ref in zip(red.assemble(mu), (direct.K, direct.C, direct.M), strict=True):
        assert _rel(got, V.T @ (ref @ V)) < ASSEMBLY_BOUND


def test_bad_parameters_and_models_are_refused(with_beams):
    """A non-positive parameter is named; a cracked-state build (panel override) is refused."""
    with pytest.raises(SlabtrackInputError, match="t1"):
        TrackParameters(-0.1, 0.26, 33e9, 100e6, 10e9)
    cfg, m, ops = with_beams
    with pytest.raises(ValueError, match="V must be"):
        ops.project(np.zeros((m.n_dofs + 1, 2)))
    cracked = build_track3d(cfg, panel_E=20e9)
    with pytest.raises(SlabtrackInputError, match="uncracked"):
        affine_operators(cracked, cfg)


def test_sparse_projection_on_a_parity_class_is_the_class_model(with_beams):
    """Reference: V_χᵀ A(μ) V_χ of the directly assembled operators, V_χ a parity-class subspace
    (fe.symmetry): projected on a sparse V the terms stay sparse and sum to the class model."""
    cfg, m, ops = with_beams
    V = parity_classes(model_symmetries(m, cfg.modal), m.dof_x)[1].basis
    red = ops.project(V)
    mu = _random_mu(np.random.default_rng(17))
    direct = _direct(cfg, mu)
    for got, ref in zip(red.assemble(mu), (direct.K, direct.C, direct.M), strict=True):
        assert sp.issparse(got) and got.shape == (V.shape[1],) * 2
        assert _rel(got, V.T @ ref @ V) < ASSEMBLY_BOUND
    # projected further on W: the projection of the model's terms on V W
    W = np.random.default_rng(3).standard_normal((V.shape[1], 6))
    Z = np.asarray(V @ W)
    for got, ref in zip(red.project(W).assemble(mu), (direct.K, direct.C, direct.M), strict=True):
        assert _rel(got, Z.T @ (ref @ Z)) < ASSEMBLY_BOUND


@pytest.mark.parametrize("layout", [WITH_BEAMS, ALL_SHELLS])
def test_free_ends_keep_the_decomposition(layout):
    """Reference: the direct assembly of the free-ended track (other supports, so other eliminated
    DOFs) at a random design of the box."""
    cfg = _config(layout | {"end_condition": "free"})
    ops = affine_operators(build_track3d(cfg), cfg)
    mu = _random_mu(np.random.default_rng(31))
    direct = _direct(cfg, mu)
    for got, ref in zip(ops.assemble(mu), (direct.K, direct.C, direct.M), strict=True):
        assert _rel(got, ref) < ASSEMBLY_BOUND


def test_a_non_uniform_bed_is_refused():
    """The single k_f term is exact only for a uniform bed (docs/modal.md, "Parameter dependence of the
    operators"): a model with a foundation zone must be refused, not given the uniform bed's terms."""
    cfg = _config(ALL_SHELLS).updated({"track": {"foundation": {"zones": [
        {"x_min": 0.0, "x_max": 1.0, "y_min": -1.0, "y_max": 1.0, "stiffness": 5e7}]}}})
    with pytest.raises(SlabtrackInputError) as err:
        affine_operators(build_track3d(cfg), cfg)
    assert err.value.field == "track.foundation"
