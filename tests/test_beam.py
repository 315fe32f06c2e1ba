"""Rayleigh–Timoshenko rail element (docs/modal.md, Rayleigh–Timoshenko rail element, docs/verification.md F4–F6).

References: closed-form Timoshenko stiffness matrix (F6), cantilever tip deflection with shear
PL³/3EI + PL/κGA, Timoshenko–Rayleigh dispersion of a simply supported span (F4: 943.1 Hz for the
rail between 0.65 m seats), Hetényi's infinite beam on a Winkler foundation (F5)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements.beam import (
    rail_point_weights,
    rayleigh_timoshenko_matrices,
    rt_shape_psi,
    rt_shape_w,
    shear_parameter,
    timoshenko_stiffness,
    weighted_shape_gram,
)

pytestmark = pytest.mark.usefixtures("one_blas_thread")

EI, KGA, M_R, MR2 = 6.4e6, 250e6, 60.0, 0.24  # rail, paper Section 3 (F2)


def _line(n_el: int, length: float, m=M_R, mr2=MR2, ei=EI, kga=KGA):
    L = np.full(n_el, length / n_el)
    K, M = rayleigh_timoshenko_matrices(L, ei, kga, m, mr2)
    dofs = np.stack([2 * np.arange(n_el), 2 * np.arange(n_el) + 1, 2 * np.arange(n_el) + 2, 2 * np.arange(n_el) + 3], 1)
    n = 2 * (n_el + 1)
    return assemble(K, dofs, n).toarray(), assemble(M, dofs, n).toarray(), L


@pytest.mark.parametrize("Le", [0.05, 0.1625, 0.65, 3.0])
def test_integrated_stiffness_equals_closed_form(Le):
    """F6: ∫ EI N_ψ'ᵀN_ψ' + κGA (N_w' − N_ψ)ᵀ(N_w' − N_ψ) dx equals the closed-form K_e (10⁻¹⁰).

    Derivatives from exact polynomial fits of the shape functions, integrated by 8-point Gauss."""
    Phi = shear_parameter(Le, EI, KGA)
    xs = np.linspace(0, 1, 12)
    Nw = rt_shape_w(xs, Le, Phi)
    Np = rt_shape_psi(xs, Le, Phi)
    g, wg = np.polynomial.legendre.leggauss(8)
    g, wg = 0.5 * (g + 1), 0.5 * wg
    dNw = np.empty((g.size, 4))
    Npg = np.empty((g.size, 4))
    dNp = np.empty((g.size, 4))
    for a in range(4):
        pw = np.polynomial.Polynomial.fit(xs, Nw[:, a], 3)
        pp = np.polynomial.Polynomial.fit(xs, Np[:, a], 2)
        dNw[:, a] = pw.deriv()(g) / Le
        Npg[:, a] = pp(g)
        dNp[:, a] = pp.deriv()(g) / Le
    gam = dNw - Npg
    K_int = Le * (EI * np.einsum("g,gi,gj->ij", wg, dNp, dNp) + KGA * np.einsum("g,gi,gj->ij", wg, gam, gam))
    K_cf = timoshenko_stiffness(Le, EI, KGA)[0]
    assert np.allclose(K_int, K_cf, rtol=1e-10, atol=1e-10 * np.abs(K_cf).max())


def test_free_beam_has_two_rigid_body_modes():
    """F6: a free beam has exactly 2 zero eigenvalues (translation, rotation)."""
    K, M, _ = _line(7, 2.0)
    w = la.eigh(K, M, eigvals_only=True)
    assert np.sum(np.abs(w) < 1e-6 * w.max()) == 2
    assert w[2] > 1e-3 * w.max() * 1e-6


def test_shape_functions_nodal_values_and_rigid_motions():
    """N_w interpolates nodal values and reproduces rigid translation and rotation exactly."""
    L, Phi = 0.1625, shear_parameter(0.1625, EI, KGA)
    assert np.allclose(rt_shape_w(0.0, L, Phi), [1, 0, 0, 0])
    assert np.allclose(rt_shape_w(1.0, L, Phi), [0, 0, 1, 0])
    xi = np.linspace(0, 1, 9)
    N = rt_shape_w(xi, L, Phi)
    assert np.allclose(N @ [1, 0, 1, 0], 1.0)
    assert np.allclose(N @ [0, 1, L, 1], xi * L)
    assert np.allclose(rt_shape_psi(xi, L, Phi) @ [0, 1, L, 1], 1.0)


@pytest.mark.parametrize("n_el", [1, 5])
def test_cantilever_tip_deflection_with_shear(n_el):
    """Closed form δ = PL³/(3EI) + PL/κGA; the interdependent element is exact (10⁻¹⁰)."""
    length, P, kga = 1.3, 1e4, 5e7
    K, _, _ = _line(n_el, length, kga=kga)
    free = np.arange(2, K.shape[0])
    f = np.zeros(K.shape[0])
    f[-2] = P
    u = np.zeros_like(f)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    assert u[-2] == pytest.approx(P * length**3 / (3 * EI) + P * length / kga, rel=1e-10)


def _timoshenko_ss_frequency(n: int, length: float) -> float:
    """Lower root of EI k⁴ − ω²(m + (m r² + EI m/κGA) k²) + ω⁴ m r² m/κGA = 0, k = nπ/length."""
    k = n * np.pi / length
    a = MR2 * M_R / KGA
    b = M_R + (MR2 + EI * M_R / KGA) * k**2
    c = EI * k**4
    w2 = (b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    return np.sqrt(w2) / (2 * np.pi)


def test_pinned_pinned_frequency_closed_form():
    """F4 (docs/verification.md): 943.1 Hz at l = 0.65 m and 1071.8 Hz at 0.60 m (10⁻³)."""
    assert _timoshenko_ss_frequency(1, 0.65) == pytest.approx(943.1, rel=1e-3)
    assert _timoshenko_ss_frequency(1, 0.60) == pytest.approx(1071.8, rel=1e-3)


@pytest.mark.parametrize("span", [0.65, 0.60])
def test_pinned_pinned_frequency_fe(span):
    """F4 by FE: a simply supported span of rail, 64 RT elements, modes 1–3 vs the dispersion (10⁻³).

    With short, shear-dominated elements (Φ ≫ 1) the interdependent N_w tends to linear, so the
    consistent mass converges as h² (see the convergence test); 64 elements keep mode 3 below 10⁻³."""
    K, M, _ = _line(64, span)
    free = np.setdiff1d(np.arange(K.shape[0]), [0, K.shape[0] - 2])  # w = 0 at both ends
    w = la.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    f = np.sqrt(w[:3]) / (2 * np.pi)
    ref = [_timoshenko_ss_frequency(n, span) for n in (1, 2, 3)]
    assert f == pytest.approx(ref, rel=1e-3)
    if span == 0.65:
        assert f[0] == pytest.approx(943.1, rel=1e-3)


def test_rail_on_smeared_pads_hetenyi():
    """F5: Euler–Bernoulli rail (κGA → ∞) on k = 34/0.65 MN/m² (consistent Winkler with N_w), P = 83.88 kN:
    β = 1.1956 m⁻¹, deflection Pβ/2k = 0.959 mm, moment P/4β = 17.54 kNm (Hetényi, 10⁻³)."""
    k, P, length, n_el = 34e6 / 0.65, 83.88e3, 30.0, 300
    kga = 1e15
    K, _, L = _line(n_el, length, kga=kga)
    beta = (k / (4 * EI)) ** 0.25
    assert beta == pytest.approx(1.1956, rel=1e-3)
    G = weighted_shape_gram(L, shear_parameter(L, EI, kga), k)
    dofs = np.stack([2 * np.arange(n_el), 2 * np.arange(n_el) + 1, 2 * np.arange(n_el) + 2, 2 * np.arange(n_el) + 3], 1)
    Kt = K + assemble(G, dofs, K.shape[0]).toarray()
    f = np.zeros(K.shape[0])
    mid = n_el // 2
    f[2 * mid] = P
    u = np.linalg.solve(Kt, f)
    assert u[2 * mid] == pytest.approx(P * beta / (2 * k), rel=1e-3)
    assert u[2 * mid] * 1e3 == pytest.approx(0.959, rel=1e-3)
    Ke = timoshenko_stiffness(L[mid], EI, kga)[0]
    end_forces = Ke @ u[dofs[mid]] + G[mid] @ u[dofs[mid]]
    assert abs(end_forces[1]) == pytest.approx(P / (4 * beta), rel=2e-3)
    assert abs(end_forces[1]) / 1e3 == pytest.approx(17.54, rel=2e-3)


def test_point_weights_distribute_force_consistently():
    """Virtual work: a force P at x gives nodal loads P N_wᵀ whose resultant is P and whose moment about
    the left node is P (x − x_i) (statics of the equivalent load)."""
    x = np.linspace(0, 1.3, 9)
    nodes, N = rail_point_weights(x, 0.5, EI, KGA)
    i, j = nodes
    L = x[j] - x[i]
    assert N[0] + N[2] == pytest.approx(1.0)
    assert N[1] + N[3] + L * N[2] == pytest.approx(0.5 - x[i])


def test_frequency_convergence_rate():
    """Mesh refinement (reference: the Timoshenko dispersion): the error falls monotonically, at least
    as h² (ratio ≥ 3.8 per halving) in the shear-dominated range and h⁴ in the Euler–Bernoulli limit."""
    errs = {}
    for kga in (KGA, 1e15):
        e = []
        for n in (8, 16, 32):
            K, M, _ = _line(n, 0.65, kga=kga)
            free = np.setdiff1d(np.arange(K.shape[0]), [0, K.shape[0] - 2])
            w = la.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
            k = np.pi / 0.65
            a, b, c = MR2 * M_R / kga, M_R + (MR2 + EI * M_R / kga) * k**2, EI * k**4
            ref = np.sqrt((b - np.sqrt(b * b - 4 * a * c)) / (2 * a))
            e.append(np.sqrt(w[0]) / ref - 1)
        errs[kga] = np.array(e)
    assert np.all(errs[KGA] > 0) and np.all(errs[KGA][:-1] / errs[KGA][1:] > 3.8)
    assert np.all(errs[1e15][:-1] / errs[1e15][1:] > 14)
