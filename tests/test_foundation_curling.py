"""Curling of the panel as a static FE load case (slabtrack.fe.thermal, shell8.initial_curvature_load,
slabtrack.stress.static_cases.curling_case; docs/fe_model.md, Curling).

References:
* patch test: a free plate under a uniform imposed curvature κ₀ takes κ = κ₀ exactly with zero moments;
* Westergaard (1926) / Bradbury (1938): a long strip of width B on a Winkler bed (cylindrical bending, free
  edges) with the stress-free curvature κ₀ is a beam on elastic foundation with the imposed curvature
  (1 + ν)κ₀: at its centre M_yy = −D(1 + ν)κ₀·C(λ), λ = B/(√8 ℓ), ℓ = (D/k)^¼, C the coefficient
  ``codes.en16432.bradbury_coefficient``; with κ_xx = 0 there, M_xx = −D(1 + ν)κ₀·(1 − ν(1 − C));
* a direct sparse solve of the 3D track under the same load.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.codes.en16432 import bradbury_coefficient, bradbury_lambda
from slabtrack.config import load_config
from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements import interface, shell8
from slabtrack.fe.mesh import structured_quad8
from slabtrack.fe.thermal import curling_curvature, curling_load, curling_moment_offset
from slabtrack.fe.track3d import build_track3d
from slabtrack.stress.recovery import shell_recovery
from slabtrack.stress.static_cases import curling_case

E, NU, T = 31e9, 0.15, 0.19
D = E * T**3 / (12 * (1 - NU**2))


def _plate(xs, ys, k=0.0):
    m = structured_quad8(xs, ys)
    xy, conn = m.nodes, m.elements
    K, _ = shell8.shell8_matrices(xy[conn], T, E, NU, 2400.0).full()
    dofs = (conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)
    n = xy.shape[0] * 5
    Kg = assemble(K, dofs, n)
    if k:
        loc, Kw = interface.winkler_block(xy[conn], k)
        Kg = Kg + assemble(Kw, dofs[:, loc], n)
    return m, Kg, dofs, n


def _solve(Kg, f, n, fixed):
    free = np.setdiff1d(np.arange(n), fixed)
    q = np.zeros(n)
    q[free] = sla.spsolve(Kg[free][:, free].tocsc(), f[free])
    return q


def _load(m, dofs, n, kappa):
    f = np.zeros(n)
    fe = shell8.initial_curvature_load(m.nodes[m.elements], T, E, NU, kappa)
    np.add.at(f, dofs[:, shell8.PLATE_DOFS], fe)
    return f


def test_free_plate_takes_the_imposed_curvature_without_moments():
    m, Kg, dofs, n = _plate(np.linspace(0, 2.0, 5), np.linspace(0, 1.3, 4))
    kappa = (2e-4, -1e-4, 3e-5)
    x, y = m.nodes[:, 0], m.nodes[:, 1]
    corners = [int(np.argmin(x**2 + y**2)), int(np.argmin((x - 2) ** 2 + y**2)), int(np.argmin(x**2 + (y - 1.3) ** 2))]
    fixed = np.concatenate([np.arange(0, n, 5), np.arange(1, n, 5), np.array(corners) * 5 + 2])
    q = _solve(Kg, _load(m, dofs, n, kappa), n, fixed)
    op = shell8.resultant_operator(m.nodes[m.elements], T, E, NU, at="gauss")
    R = shell8.recover_resultants(op, q[dofs])
    M = R[..., 3:6] - shell8.initial_curvature_moments(T, E, NU, kappa)[0]
    assert np.abs(M).max() < 1e-9 * D * 2e-4
    # θy,x = κ_xx: the slope θy = −w,x is linear in x
    th = q[4::5]
    np.testing.assert_allclose(th - th[corners[0]], kappa[0] * x + kappa[2] / 2 * y, atol=1e-12)


def test_long_strip_on_winkler_against_westergaard():
    """B = 2.6 m, 20.8 m long, k = 100 MN/m³ (λ = 1.41, C = 0.434): centre M_yy and M_xx within 1 %."""
    k, B, L = 100e6, 2.6, 20.8
    m, Kg, dofs, n = _plate(np.linspace(0, L, 105), np.linspace(-B / 2, B / 2, 27), k)
    kappa = curling_curvature(10.0, 1e-5, T)  # a warm top, 10 K
    fixed = np.concatenate([np.arange(0, n, 5), np.arange(1, n, 5)])
    q = _solve(Kg, _load(m, dofs, n, (kappa, kappa, 0.0)), n, fixed)
    op = shell8.resultant_operator(m.nodes[m.elements], T, E, NU, at="nodes")
    R = shell8.average_to_nodes(shell8.recover_resultants(op, q[dofs]), m.elements, m.nodes.shape[0])
    c = int(np.argmin((m.nodes[:, 0] - L / 2) ** 2 + m.nodes[:, 1] ** 2))
    M = R[c, 3:5] - shell8.initial_curvature_moments(T, E, NU, (kappa, kappa, 0.0))[0, :2]
    C = float(bradbury_coefficient(bradbury_lambda(B, (D / k) ** 0.25)))
    assert 0.3 < C < 0.8  # the finite width matters
    restrained = -D * (1 + NU) * kappa
    assert restrained > 0  # warm top: sagging (bottom in tension) where the weightless strip is held
    assert M[1] == pytest.approx(restrained * C, rel=1e-2)
    assert M[0] == pytest.approx(restrained * (1 - NU * (1 - C)), rel=1e-2)


def test_track_curling_case_against_a_direct_solve():
    cfg = load_config(None, {"track": {"layout": {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4},
                                       "mesh": {"element_size": 0.5}}})
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    case = curling_case(model, 10.0, 1e-5, rec)
    q = sla.spsolve(model.K.tocsc(), curling_load(model, 10.0, 1e-5))
    np.testing.assert_allclose(case.q, q, rtol=1e-8, atol=1e-10 * abs(q).max())
    R = rec.resultants(q)
    panel = rec.point_panel >= 0
    R[panel, 3:6] -= curling_moment_offset(model, 10.0, 1e-5)
    np.testing.assert_allclose(case.resultants, R, atol=1e-9 * abs(R).max())
    # a warm top on the heavy-free track: the bed holds the panel down in the middle (sagging there)
    mid = panel & (np.abs(rec.xyz[:, 1]) < 0.1)
    assert np.median(case.resultants[mid, 3]) > 0
