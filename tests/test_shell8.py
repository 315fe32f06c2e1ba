"""8-node serendipity flat shell (S8R-equivalent), docs/fe_model.md, Shells, interfaces and joints.

Every test names its independent reference: patch tests (exact polynomial fields), Navier double
series for simply supported plates (Kirchhoff / Mindlin, Timoshenko & Woinowsky-Krieger §30–31),
closed-form plate frequencies, Hertz's infinite plate on a Winkler foundation w = P/(8√(kD)), and the
known zero-energy-mode count of 2 × 2-integrated quad8 elements."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements import shell8
from slabtrack.fe.mesh import structured_quad8

E, NU, RHO = 30e9, 0.3, 2400.0


def _distorted_patch() -> tuple[np.ndarray, np.ndarray]:
    """2 × 2 patch of a 2 × 1.6 m rectangle whose centre node is moved off-grid (straight edges,
    mid-side nodes at edge midpoints)."""
    m = structured_quad8(np.array([0.0, 1.0, 2.0]), np.array([0.0, 0.8, 1.6]))
    xy = m.nodes.copy()
    g = m.grid
    xy[g[2, 2]] = [1.23, 0.65]
    for (i, j) in [(1, 2), (3, 2), (2, 1), (2, 3)]:  # mid-sides of the edges meeting at the centre
        a = g[i - 1, j] if i % 2 else g[i, j - 1]
        b = g[i + 1, j] if i % 2 else g[i, j + 1]
        xy[g[i, j]] = 0.5 * (xy[a] + xy[b])
    return xy, m.elements


def _global(xy, conn, t, E=E, nu=NU, rho=RHO):
    mats = shell8.shell8_matrices(xy[conn], t, E, nu, rho)
    K, M = mats.full()
    dofs = (conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)
    n = xy.shape[0] * 5
    return assemble(K, dofs, n), assemble(M, dofs, n), dofs


def _solve_prescribed(K, n, fixed, values, f=None):
    free = np.setdiff1d(np.arange(n), fixed)
    q = np.zeros(n)
    q[fixed] = values
    rhs = (np.zeros(n) if f is None else f) - K @ q
    q[free] = sla.splu(K[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}).solve(rhs[free])
    return q


def test_shape_functions_partition_and_interpolation():
    """Reference: serendipity definition — N_i(ξ_j) = δ_ij, Σ N_i = 1, and x(ξ) reproduces any
    quadratic of the serendipity space on a parallelogram."""
    N, dN = shell8.shape_functions(shell8.NODE_XI)
    assert np.allclose(N, np.eye(8))
    pts = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    N, dN = shell8.shape_functions(pts)
    assert np.allclose(N.sum(-1), 1.0)
    assert np.allclose(dN.sum(-2), 0.0)


def test_membrane_patch_test_distorted():
    """Reference: membrane patch test — a linear displacement field on the boundary must give the
    exact linear field inside and constant stress N = D_m ε everywhere (distorted 2 × 2 patch)."""
    xy, conn = _distorted_patch()
    K, _, _ = _global(xy, conn, 0.1)
    n = xy.shape[0] * 5
    u = 1e-4 * (1 + 2 * xy[:, 0] - 3 * xy[:, 1])
    v = 1e-4 * (-1 + 0.5 * xy[:, 0] + 4 * xy[:, 1])
    exact = np.zeros((xy.shape[0], 5))
    exact[:, 0], exact[:, 1] = u, v
    boundary = np.unique(np.concatenate([np.flatnonzero(np.isclose(xy[:, 0], 0) | np.isclose(xy[:, 0], 2)),
                                         np.flatnonzero(np.isclose(xy[:, 1], 0) | np.isclose(xy[:, 1], 1.6))]))
    fixed = np.concatenate([(boundary[:, None] * 5 + np.array([0, 1])).ravel(),
                            (np.arange(xy.shape[0])[:, None] * 5 + np.array([2, 3, 4])).ravel()])
    q = _solve_prescribed(K, n, fixed, exact.ravel()[fixed])
    assert np.allclose(q, exact.ravel(), atol=1e-15)
    op = shell8.resultant_operator(xy[conn], 0.1, E, NU, at="gauss")
    res = shell8.recover_resultants(op, q[(conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)])
    eps = np.array([2e-4, 4e-4, -3e-4 + 0.5e-4])
    c = E * 0.1 / (1 - NU**2)
    N_exact = c * np.array([eps[0] + NU * eps[1], eps[1] + NU * eps[0], (1 - NU) / 2 * eps[2]])
    assert np.allclose(res[..., 0:3], N_exact, rtol=1e-10)


def _skewed_patch() -> tuple[np.ndarray, np.ndarray]:
    """3 × 2 irregular patch of parallelograms (uneven spacing, sheared by x' = x + 0.3 y)."""
    m = structured_quad8(np.array([0.0, 0.5, 1.3, 2.0]), np.array([0.0, 0.55, 1.6]))
    xy = m.nodes.copy()
    xy[:, 0] += 0.3 * xy[:, 1]
    return xy, m.elements


def test_bending_patch_test_distorted():
    """Reference: bending patch test — w = −(a x² + b y² + c xy)/2 with θy = −w,x, θx = w,y has zero
    shear and constant curvature κ = (a, b, c); it must be reproduced exactly, with M = D_b κ.

    The mesh is irregular but made of parallelograms: the serendipity element keeps quadratic
    completeness only under affine maps (Lee & Bathe 1993); on the trapezoidal patch the quadratic w
    is not in the element space (measured error 1.4·10⁻⁴ of max |w|, documented in docs/fe_model.md)."""
    xy, conn = _skewed_patch()
    t = 0.05
    K, _, _ = _global(xy, conn, t)
    n = xy.shape[0] * 5
    a, b, c = 1e-3, -2e-3, 0.5e-3
    x, y = xy[:, 0], xy[:, 1]
    exact = np.zeros((xy.shape[0], 5))
    exact[:, 2] = -(a * x**2 + b * y**2 + c * x * y) / 2
    exact[:, 4] = a * x + c * y / 2  # θy = −w,x
    exact[:, 3] = -(b * y + c * x / 2)  # θx = w,y
    boundary = np.flatnonzero(np.isclose(x - 0.3 * y, 0) | np.isclose(x - 0.3 * y, 2) | np.isclose(y, 0)
                              | np.isclose(y, 1.6))
    fixed = np.concatenate([(boundary[:, None] * 5 + np.array([2, 3, 4])).ravel(),
                            (np.arange(xy.shape[0])[:, None] * 5 + np.array([0, 1])).ravel()])
    q = _solve_prescribed(K, n, fixed, exact.ravel()[fixed])
    assert np.abs(q - exact.ravel()).max() < 1e-12 * np.abs(exact).max(), np.abs(q - exact.ravel()).max()
    op = shell8.resultant_operator(xy[conn], t, E, NU, at="nodes")
    res = shell8.recover_resultants(op, q[(conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)])
    D = E * t**3 / (12 * (1 - NU**2))
    M_exact = D * np.array([a + NU * b, b + NU * a, (1 - NU) / 2 * c])
    assert np.allclose(res[..., 3:6], M_exact, rtol=1e-9)
    assert np.allclose(res[..., 6:8], 0.0, atol=1e-9 * np.abs(M_exact).max())


@pytest.mark.parametrize(("n", "expected"), [(1, 8), (2, 6), (3, 6)])
def test_zero_energy_modes(n, expected):
    """Reference: a free flat shell with 5 DOFs/node has 6 rigid-body modes; the 2 × 2-integrated
    quad8 has in addition one membrane and one plate mechanism per single element (known S8R
    behaviour), which are non-communicable: patches of ≥ 2 × 2 elements have exactly 6 zero modes."""
    m = structured_quad8(np.linspace(0, 1.0, n + 1), np.linspace(0, 0.7, n + 1))
    xy = m.nodes.copy()
    xy[:, 0] += 0.05 * xy[:, 1] ** 2  # mild distortion (curved edges) against accidental symmetry
    K, _, _ = _global(xy, m.elements, 0.05)
    ev = np.linalg.eigvalsh(K.toarray())
    assert np.sum(np.abs(ev) < 1e-9 * ev.max()) == expected


def _ss_plate(nx, a, t, load="uniform", P=1.0, q0=1.0):
    """Simply supported (hard: w = 0 and the tangential rotation = 0 on the edges) square plate."""
    m = structured_quad8(np.linspace(0, a, nx + 1), np.linspace(0, a, nx + 1))
    xy = m.nodes
    K, M, dofs = _global(xy, m.elements, t)
    n = xy.shape[0] * 5
    x, y = xy[:, 0], xy[:, 1]
    ex = np.isclose(x, 0) | np.isclose(x, a)
    ey = np.isclose(y, 0) | np.isclose(y, a)
    nodes = np.arange(xy.shape[0])
    fixed = np.unique(np.concatenate([nodes * 5, nodes * 5 + 1, nodes[ex | ey] * 5 + 2,
                                      nodes[ex] * 5 + 3, nodes[ey] * 5 + 4]))
    f = np.zeros(n)
    if load == "uniform":
        wts = shell8.shell8_load_gram(xy[m.elements])
        np.add.at(f, m.elements.ravel() * 5 + 2, q0 * wts.ravel())
    else:
        c = np.flatnonzero(np.isclose(x, a / 2) & np.isclose(y, a / 2))[0]
        f[c * 5 + 2] = P
    q = _solve_prescribed(K, n, fixed, 0.0, f)
    return m, q, dofs, K, M, fixed


def _navier(a, t, xp, yp, load, P=1.0, q0=1.0, n_terms=199, mindlin=True):
    """Navier double series for a simply supported square plate (Timoshenko & Woinowsky-Krieger),
    with the Mindlin shear term (1 + D k²/(κGt)) on the deflection (exact for hard simple support)."""
    D = E * t**3 / (12 * (1 - NU**2))
    G = E / (2 * (1 + NU))
    m = np.arange(1, n_terms + 1)
    M_, N_ = np.meshgrid(m, m, indexing="ij")
    if load == "uniform":
        odd = (M_ % 2 == 1) & (N_ % 2 == 1)
        qmn = np.where(odd, 16 * q0 / (np.pi**2 * M_ * N_), 0.0)
    else:
        qmn = 4 * P / a**2 * np.sin(M_ * np.pi / 2) * np.sin(N_ * np.pi / 2)
    am, bn = M_ * np.pi / a, N_ * np.pi / a
    k2 = am**2 + bn**2
    wk = qmn / (D * k2**2)
    s = np.sin(am * xp) * np.sin(bn * yp)
    w = np.sum(wk * (1 + (D * k2 / (5 / 6 * G * t) if mindlin else 0.0)) * s)
    Mxx = np.sum(D * wk * (am**2 + NU * bn**2) * s)
    return w, Mxx, D


def test_navier_uniform_load_deflection_and_moment():
    """Reference: Navier series, simply supported square plate under uniform load q — centre
    deflection (Mindlin form) and M_xx at the Gauss point nearest the centre (the series gives the
    textbook centre value 0.0479 q a² for ν = 0.3)."""
    a, t, q0 = 2.0, 0.04, 1e4
    m, q, dofs, *_ = _ss_plate(8, a, t, "uniform", q0=q0)
    c = np.flatnonzero(np.isclose(m.nodes[:, 0], a / 2) & np.isclose(m.nodes[:, 1], a / 2))[0]
    w_ref, M_ref, D = _navier(a, t, a / 2, a / 2, "uniform", q0=q0)
    assert abs(M_ref / (q0 * a**2) - 0.0479) < 2e-4  # the series itself (textbook coefficient)
    assert q[c * 5 + 2] == pytest.approx(w_ref, rel=2e-3)
    # moments at the 2 × 2 Gauss points (the S8R sampling points) vs the series at those points
    e, g, xg = _gauss_nearest(m, q, dofs, t, (a / 2, a / 2))
    _, Mg, _ = _navier(a, t, xg[0], xg[1], "uniform", q0=q0)
    assert e[g, 3] == pytest.approx(Mg, rel=1e-3)


def _gauss_nearest(m, q, dofs, t, point):
    op = shell8.resultant_operator(m.nodes[m.elements], t, E, NU, at="gauss")
    res = shell8.recover_resultants(op, q[dofs])
    N, _ = shell8.shape_functions(shell8.GAUSS2_XI)
    gx = np.einsum("pn,enb->epb", N, m.nodes[m.elements])
    d = np.linalg.norm(gx - np.asarray(point), axis=-1)
    e, p = np.unravel_index(d.argmin(), d.shape)
    return res[e], p, gx[e, p]


def test_nodal_moment_converges_to_navier():
    """Reference: Navier centre moment M_xx = M_yy (uniform load); the nodal values extrapolated from
    the Gauss points and averaged must converge at least quadratically (measured 7.8 %, 1.8 %, 0.44 %
    on 4, 8, 16 elements per side)."""
    a, t, q0 = 2.0, 0.04, 1e4
    _, M_ref, _ = _navier(a, t, a / 2, a / 2, "uniform", q0=q0)
    errs = []
    for nx in (4, 8, 16):
        m, q, dofs, *_ = _ss_plate(nx, a, t, "uniform", q0=q0)
        c = np.flatnonzero(np.isclose(m.nodes[:, 0], a / 2) & np.isclose(m.nodes[:, 1], a / 2))[0]
        op = shell8.resultant_operator(m.nodes[m.elements], t, E, NU, at="nodes")
        nodal = shell8.average_to_nodes(shell8.recover_resultants(op, q[dofs]), m.elements, m.nodes.shape[0])
        assert nodal[c, 3] == pytest.approx(nodal[c, 4], rel=1e-10)  # symmetry
        errs.append(abs(nodal[c, 3] / M_ref - 1))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates >= 1.8), (errs, rates)
    assert errs[-1] < 1e-2


def test_navier_point_load_deflection_and_moment():
    """Reference: Navier series, central point load P on a simply supported square plate — centre
    deflection (0.01160 P a²/D, Kirchhoff; the shear part ~P ln(a/h)/(2πκGt) is < 0.1 % at a/t = 100)
    and M_xx at the Gauss point nearest (a/4, a/2), away from the load where the series converges."""
    a, t, P = 2.0, 0.02, 1e3
    m, q, dofs, *_ = _ss_plate(12, a, t, "point", P=P)
    c = np.flatnonzero(np.isclose(m.nodes[:, 0], a / 2) & np.isclose(m.nodes[:, 1], a / 2))[0]
    w_ref, _, D = _navier(a, t, a / 2, a / 2, "point", P=P, n_terms=399, mindlin=False)
    assert w_ref * D / (P * a**2) == pytest.approx(0.01160, rel=1e-3)
    assert q[c * 5 + 2] == pytest.approx(w_ref, rel=5e-3)
    e, g, xg = _gauss_nearest(m, q, dofs, t, (a / 4, a / 2))
    _, M_ref, _ = _navier(a, t, xg[0], xg[1], "point", P=P, n_terms=399)
    assert e[g, 3] == pytest.approx(M_ref, rel=5e-3)


def test_convergence_rate_uniform_load():
    """Reference: Navier (Mindlin) centre deflection; the error must fall at least quadratically
    under uniform refinement (quadratic element)."""
    a, t = 2.0, 0.04
    w_ref, _, _ = _navier(a, t, a / 2, a / 2, "uniform", q0=1.0)
    errs = []
    for nx in (2, 4, 8):
        m, q, *_ = _ss_plate(nx, a, t, "uniform", q0=1.0)
        c = np.flatnonzero(np.isclose(m.nodes[:, 0], a / 2) & np.isclose(m.nodes[:, 1], a / 2))[0]
        errs.append(abs(q[c * 5 + 2] - w_ref) / w_ref)
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(rates >= 2.0), (errs, rates)


def test_plate_natural_frequencies():
    """Reference: Kirchhoff closed form for a simply supported square plate,
    ω_mn = π²(m² + n²)/a² √(D/(ρt)); at a/t = 100 the shear/rotary-inertia correction is < 0.1 %."""
    a, t = 2.0, 0.02
    m, q, dofs, K, M, fixed = _ss_plate(8, a, t, "uniform")
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    ev = sla.eigsh(K[free][:, free].tocsc(), k=4, M=M[free][:, free].tocsc(), sigma=0, which="LM")[0]
    f = np.sort(np.sqrt(ev)) / (2 * np.pi)
    D = E * t**3 / (12 * (1 - NU**2))
    f_ref = np.pi**2 * np.array([2, 5, 5, 8]) / a**2 * np.sqrt(D / (RHO * t)) / (2 * np.pi)
    assert np.allclose(f, f_ref, rtol=5e-3)


def test_plate_on_winkler_point_load():
    """Reference: infinite plate on a Winkler foundation under an interior point load (Hertz),
    w_max = P/(8√(kD)).  Free plate ±7ℓ (ℓ = (D/k)^¼; the free-edge effect decays like e^{−r/(ℓ√2)},
    < 1 % at 7ℓ), mesh graded towards the load (h ≈ 0.18ℓ there); the Mindlin shear addition
    ~P ln(ℓ/h)/(2πκGt) is ≈ 0.8 %, so the tolerance is 2 %."""
    from slabtrack.fe.elements import interface

    t, k, P = 0.2, 1e6, 1e4
    D = E * t**3 / (12 * (1 - NU**2))
    ell = (D / k) ** 0.25
    s = np.sinh(np.linspace(-2.5, 2.5, 33))
    lines = 7 * ell * s / s[-1]
    mesh = structured_quad8(lines, lines)
    K, _, dofs = _global(mesh.nodes, mesh.elements, t)
    loc, Kw = interface.winkler_block(mesh.nodes[mesh.elements], k)
    K = K + assemble(Kw, dofs[:, loc], K.shape[0])
    n = K.shape[0]
    nodes = np.arange(mesh.nodes.shape[0])
    fixed = np.concatenate([nodes * 5, nodes * 5 + 1])
    c = np.flatnonzero(np.isclose(mesh.nodes[:, 0], 0) & np.isclose(mesh.nodes[:, 1], 0))[0]
    f = np.zeros(n)
    f[c * 5 + 2] = P
    q = _solve_prescribed(K, n, fixed, 0.0, f)
    assert q[c * 5 + 2] == pytest.approx(P / (8 * np.sqrt(k * D)), rel=2e-2)


def test_recovery_many_modes_and_points():
    """Reference: linearity — the per-mode form equals the single-vector form column by column, and
    Gauss-point values extrapolated to the corners reproduce a bilinear field exactly."""
    xy, conn = _distorted_patch()
    rng = np.random.default_rng(3)
    U = rng.normal(size=(xy.shape[0] * 5, 4))
    dofs = (conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)
    ue = shell8.element_vectors(U, dofs)
    op = shell8.resultant_operator(xy[conn], 0.1, E, NU)
    many = shell8.recover_resultants(op, ue)
    for j in range(4):
        assert np.allclose(many[..., j], shell8.recover_resultants(op, ue[..., j]))
    bil = lambda p: 1 + 2 * p[..., 0] - p[..., 1] + 0.5 * p[..., 0] * p[..., 1]  # noqa: E731
    assert np.allclose(shell8.EXTRAPOLATION @ bil(shell8.GAUSS2_XI), bil(shell8.NODE_XI))


def test_point_weights_inverse_mapping():
    """Reference: isoparametric interpolation — the weights of a point reproduce its coordinates and
    any linear field, also in a distorted element."""
    xy, conn = _distorted_patch()
    e = xy[conn][:, :, :]
    pts = np.einsum("n,enb->eb", shell8.shape_functions(np.array([0.3, -0.4]))[0], e)
    w = shell8.point_weights(e, pts)
    assert np.allclose(np.einsum("en,enb->eb", w, e), pts)
    assert np.allclose(shell8.natural_coordinates(e, pts), [0.3, -0.4])
