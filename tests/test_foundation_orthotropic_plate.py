"""Orthotropic plate bending in the 8-node shell (``shell8.orthotropic_bending``, the base of partly
cracked panels whose longitudinal and lateral rigidities differ).

References:
* the Navier double series of a simply supported orthotropic Reissner–Mindlin plate under uniform load
  (hard support; modes w = W sin αx sin γy, β_x = X cos αx sin γy, β_y = Y sin αx cos γy solve the plate
  equations exactly per (m, n) for D16 = D26 = 0; Kirchhoff limit W = q_mn/(D11α⁴ + 2(D12 + 2D66)α²γ² + D22γ⁴),
  Timoshenko & Woinowsky-Krieger, *Theory of Plates and Shells*, §87);
* Huber's rule D12 = ν√(D11 D22), D66 = (1 − ν)/2 √(D11 D22), which for D11 = D22 is the isotropic plate.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements import shell8
from slabtrack.fe.mesh import structured_quad8

E, NU, T, A, Q0 = 30e9, 0.3, 0.04, 2.0, 1e4


def _navier_mindlin(Db, S, x, y, n_terms=99):
    """Centre deflection and (M_xx, M_yy) of the orthotropic Mindlin plate at (x, y) (module doc)."""
    D11, D22, D12, D66 = Db[0, 0], Db[1, 1], Db[0, 1], Db[2, 2]
    w = mx = my = 0.0
    for m in range(1, n_terms + 1, 2):
        for n in range(1, n_terms + 1, 2):
            a, g = m * np.pi / A, n * np.pi / A
            qmn = 16 * Q0 / (np.pi**2 * m * n)
            K = np.array([
                [S * (a**2 + g**2), S * a, S * g],
                [S * a, D11 * a**2 + D66 * g**2 + S, (D12 + D66) * a * g],
                [S * g, (D12 + D66) * a * g, D66 * a**2 + D22 * g**2 + S],
            ])
            W, X, Y = np.linalg.solve(K, [qmn, 0.0, 0.0])
            s = np.sin(a * x) * np.sin(g * y)
            w += W * s
            mx += (-D11 * a * X - D12 * g * Y) * s
            my += (-D12 * a * X - D22 * g * Y) * s
    return w, mx, my


def _plate(nx, Db):
    m = structured_quad8(np.linspace(0, A, nx + 1), np.linspace(0, A, nx + 1))
    xy, conn = m.nodes, m.elements
    mats = shell8.shell8_matrices(xy[conn], T, E, NU, 2400.0, bending=Db)
    K, _ = mats.full()
    dofs = (conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)
    n = xy.shape[0] * 5
    Kg = assemble(K, dofs, n)
    x, y = xy[:, 0], xy[:, 1]
    ex, ey = np.isclose(x, 0) | np.isclose(x, A), np.isclose(y, 0) | np.isclose(y, A)
    nodes = np.arange(xy.shape[0])
    fixed = np.unique(np.concatenate([nodes * 5, nodes * 5 + 1, nodes[ex | ey] * 5 + 2,
                                      nodes[ex] * 5 + 3, nodes[ey] * 5 + 4]))
    f = np.zeros(n)
    np.add.at(f, conn.ravel() * 5 + 2, Q0 * shell8.shell8_load_gram(xy[conn]).ravel())
    free = np.setdiff1d(np.arange(n), fixed)
    q = np.zeros(n)
    q[free] = sla.spsolve(Kg[free][:, free].tocsc(), f[free])
    return m, q, dofs


def test_the_series_gives_the_textbook_coefficients():
    """Kirchhoff limit (S = 10¹³ N/m ≫ D α²) of the isotropic series: w = 0.00406 q a⁴/D, M = 0.0479 q a² (ν = 0.3,
    Timoshenko & Woinowsky-Krieger, Table 8)."""
    D = E * T**3 / (12 * (1 - NU**2))
    w, mx, my = _navier_mindlin(shell8.orthotropic_bending(D, D, NU)[0], 1e13, A / 2, A / 2)
    assert w * D / (Q0 * A**4) == pytest.approx(0.00406, abs=1e-5)
    assert mx / (Q0 * A**2) == pytest.approx(0.0479, abs=1e-4) and my == pytest.approx(mx, rel=1e-9)


def test_huber_rule_with_equal_rigidities_is_the_isotropic_plate():
    D = E * T**3 / (12 * (1 - NU**2))
    xy = structured_quad8(np.linspace(0, 1, 3), np.linspace(0, 0.7, 3)).nodes
    conn = structured_quad8(np.linspace(0, 1, 3), np.linspace(0, 0.7, 3)).elements
    iso = shell8.shell8_matrices(xy[conn], T, E, NU, 2400.0)
    ort = shell8.shell8_matrices(xy[conn], T, E, NU, 2400.0, bending=shell8.orthotropic_bending(D, D, NU))
    np.testing.assert_allclose(ort.K_plate, iso.K_plate, rtol=1e-13, atol=1e-13 * abs(iso.K_plate).max())
    np.testing.assert_array_equal(ort.K_membrane, iso.K_membrane)


@pytest.mark.parametrize("ratio", [0.35, 2.5])
def test_orthotropic_plate_against_navier(ratio):
    """D22 = ratio · D11 (a panel cracked across or along); 12 × 12 elements, a/t = 50: centre deflection
    and M_xx, M_yy at the Gauss point nearest the centre within 0.5 % of the series."""
    D = E * T**3 / (12 * (1 - NU**2))
    Db = shell8.orthotropic_bending(D, ratio * D, NU)[0]
    S = 5 / 6 * E / (2 * (1 + NU)) * T
    m, q, dofs = _plate(12, Db)
    c = np.flatnonzero(np.isclose(m.nodes[:, 0], A / 2) & np.isclose(m.nodes[:, 1], A / 2))[0]
    w_ref, _, _ = _navier_mindlin(Db, S, A / 2, A / 2)
    assert q[c * 5 + 2] == pytest.approx(w_ref, rel=5e-3)
    op = shell8.resultant_operator(m.nodes[m.elements], T, E, NU, at="gauss", bending=Db)
    res = shell8.recover_resultants(op, q[dofs])
    N, _ = shell8.shape_functions(shell8.GAUSS2_XI)
    gx = np.einsum("pn,enb->epb", N, m.nodes[m.elements])
    e, p = np.unravel_index(np.linalg.norm(gx - A / 2, axis=-1).argmin(), gx.shape[:2])
    _, mx, my = _navier_mindlin(Db, S, *gx[e, p])
    assert res[e, p, 3] == pytest.approx(mx, rel=5e-3)
    assert res[e, p, 4] == pytest.approx(my, rel=5e-3)
    # the orthotropy is resolved: the stiffer direction carries more of the load
    assert (res[e, p, 4] > res[e, p, 3]) == (ratio > 1)
