"""Stress recovery from the 8-node shells (slabtrack.stress.recovery) against closed forms.

References (independent of our code):
* Navier double sine series of a simply supported Kirchhoff plate (Timoshenko & Woinowsky-Krieger,
  *Theory of Plates and Shells*, §28–30), uniform and central patch load;
* the same series with a Winkler foundation, w_mn = q_mn / (D π⁴ (m²/a² + n²/b²)² + k) (exact for
  a simply supported rectangle on a Winkler bed, Hetényi / T&W-K §57);
* infinite beam on a Winkler foundation (Hetényi 1946): M_max = P/(4β), β = (k/4D)^{1/4}, hence the
  2^{-1/4} scaling when k doubles (docs/verification.md T8);
* 6M/t² (docs/verification.md T6), symmetry of a symmetric load case.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.fe.assembly import assemble, transformation_matrix
from slabtrack.fe.elements import shell8
from slabtrack.fe.mesh import structured_quad8
from slabtrack.fe.model import (
    BeamZone,
    DofMap,
    ModelLayout,
    Pads,
    Rails,
    ShellZone,
    Track3DParts,
    TrackModel,
)
from slabtrack.stress.recovery import principal_max, shell_recovery, surface_stresses

E, NU = 31e9, 0.15


def _plate_parts(shell, n_full, retained):
    """Track parts holding only the plate's shell zone (no rails, beams or pads)."""
    none = np.zeros(0, dtype=np.int64)
    return Track3DParts(
        rails=Rails(x=np.zeros(0), y=np.zeros(0), node_dofs=np.zeros((0, 0, 2), dtype=np.int64)),
        beams=BeamZone(nodes=np.zeros((0, 3)), elements=np.zeros((0, 2), dtype=np.int64),
                       node_dofs=np.zeros((0, 6), dtype=np.int64), is_panel=np.zeros(0, bool), panel_id=none),
        shell=shell, pads=Pads(seat_x=np.zeros(0), in_shell=np.zeros(0, bool), offsets=np.zeros((0, 2))),
        layout=ModelLayout(length=float(shell.nodes[:, 0].max()), panel_length=float(shell.nodes[:, 0].max()),
                           seat_spacing=1.0, n_panels=1, shell_x=(0.0, float(shell.nodes[:, 0].max())),
                           shell_panel_ids=(0,), panel_x0=(0.0,)),
        dofs=DofMap(n_full_dofs=n_full, retained=retained, dof_x=np.zeros(retained.size)),
        sizes={},
    )


def _plate(nx, ny, a, b, t, k=0.0, nu=NU, support="ss"):
    """Plate model (TrackModel with a 'shell' part) and its mesh; returns (model, mesh, load_fn)."""
    mesh = structured_quad8(np.linspace(0, a, nx + 1), np.linspace(0, b, ny + 1))
    n_nodes = mesh.nodes.shape[0]
    node_dofs = np.arange(5 * n_nodes).reshape(n_nodes, 5)
    el_dofs = node_dofs[mesh.elements].reshape(-1, 40)
    xy = mesh.element_xy()
    m = shell8.shell8_matrices(xy, t, E, nu, 2400.0)
    Ke, Me = m.full()
    if k:
        wl = np.arange(8) * 5 + 2
        Ke[:, wl[:, None], wl[None, :]] += k * m.mass_gram
    n = 5 * n_nodes
    K = assemble(Ke, el_dofs, n)
    M = assemble(Me, el_dofs, n)
    fixed = [node_dofs[:, 0], node_dofs[:, 1]]  # membrane unloaded
    if support == "ss":
        for side, rot in (("x0", 3), ("x1", 3), ("y0", 4), ("y1", 4)):
            en = mesh.edge_nodes(side)
            fixed += [node_dofs[en, 2], node_dofs[en, rot]]
    T, retained = transformation_matrix(n, [], [], [], np.unique(np.concatenate(fixed)))
    Kr = (T.T @ K @ T).tocsr()
    n_el = mesh.elements.shape[0]
    shell = ShellZone(
        nodes=np.column_stack([mesh.nodes, np.zeros(n_nodes)]), elements=mesh.elements,
        node_dofs=node_dofs, element_dofs=el_dofs, thickness=np.full(n_el, t), E=np.full(n_el, E),
        nu=np.full(n_el, nu), density=np.full(n_el, 2400.0), is_panel=np.ones(n_el, bool),
        panel_id=np.zeros(n_el, dtype=np.int64), n_panel_elements=n_el)
    parts = _plate_parts(shell, n, retained)
    model = TrackModel(K=Kr, C=sp.csr_matrix(Kr.shape), M=(T.T @ M @ T).tocsr(), rails=(), T=T, parts=parts)

    def patch_load(q, x0, x1, y0, y1):
        c = xy.mean(axis=1)
        sel = (c[:, 0] > x0) & (c[:, 0] < x1) & (c[:, 1] > y0) & (c[:, 1] < y1)
        f = np.zeros(n)
        np.add.at(f, el_dofs[sel][:, np.arange(8) * 5 + 2], q * shell8.shell8_load_gram(xy[sel]))
        return T.T @ f

    return model, mesh, patch_load


def _navier(a, b, D, q, x0, x1, y0, y1, x, y, k=0.0, nu=NU, n_terms=301):
    """(M_x, M_y) of a simply supported plate (optionally on Winkler k) under a rectangular patch."""
    m = np.arange(1, n_terms + 1)[:, None]
    nn = np.arange(1, n_terms + 1)[None, :]
    am, bn = m * np.pi / a, nn * np.pi / b
    qmn = 4 * q / (a * b) * ((np.cos(am * x0) - np.cos(am * x1)) / am) * ((np.cos(bn * y0) - np.cos(bn * y1)) / bn)
    wmn = qmn / (D * (am**2 + bn**2) ** 2 + k)
    s = np.sin(am * x) * np.sin(bn * y)
    return D * np.sum(wmn * (am**2 + nu * bn**2) * s), D * np.sum(wmn * (bn**2 + nu * am**2) * s)


def _at(rec, x, y):
    d = np.hypot(rec.xyz[:, 0] - x, rec.xyz[:, 1] - y)
    i = int(np.argmin(d))
    assert d[i] < 1e-9
    return i


@pytest.mark.parametrize("case", ["uniform", "patch", "winkler_patch"])
def test_plate_moments_match_navier(case):
    """Centre moments of a thin simply supported plate vs the Navier series (± Winkler)."""
    a = b = 2.0
    t = 0.02
    D = E * t**3 / (12 * (1 - NU**2))
    k = 4.0e6 if case == "winkler_patch" else 0.0
    # 32 × 32: the patch-load discretisation error is +1.8 % at 16 × 16 and +0.45 % at 32 × 32
    model, mesh, load = _plate(32, 32, a, b, t, k=k)
    lim = (0, a, 0, b) if case == "uniform" else (0.75, 1.25, 0.75, 1.25)
    q = 1.0e4
    u = sla.spsolve(model.K.tocsc(), load(q, *lim))
    rec = shell_recovery(model, "nodes", ("panel",))
    R = rec.resultants(u)
    i = _at(rec, 1.0, 1.0)
    Mx, My = _navier(a, b, D, q, *lim, 1.0, 1.0, k=k)
    assert R[i, 3] == pytest.approx(Mx, rel=0.01)
    assert R[i, 4] == pytest.approx(My, rel=0.01)
    # Gauss-point path: the 4 points around the centre average to the same value within 2 %
    rg = shell_recovery(model, "gauss", ("panel",))
    Rg = rg.resultants(u)
    near = np.hypot(rg.xyz[:, 0] - 1.0, rg.xyz[:, 1] - 1.0) < 0.03
    assert near.sum() == 4
    assert Rg[near, 3].mean() == pytest.approx(Mx, rel=0.02)


def test_plate_off_centre_point_winkler():
    """A point off the centre (x = 0.5, y = 1.25) of the Winkler plate: Navier–Winkler series."""
    a = b = 2.0
    t = 0.02
    D = E * t**3 / (12 * (1 - NU**2))
    model, mesh, load = _plate(32, 32, a, b, t, k=4.0e6)
    u = sla.spsolve(model.K.tocsc(), load(1.0e4, 0.25, 1.0, 0.75, 1.5))
    rec = shell_recovery(model)
    R = rec.resultants(u)
    Mx, My = _navier(a, b, D, 1.0e4, 0.25, 1.0, 0.75, 1.5, 0.5, 1.25, k=4.0e6)
    i = _at(rec, 0.5, 1.25)
    assert R[i, 3] == pytest.approx(Mx, rel=0.01)
    assert R[i, 4] == pytest.approx(My, rel=0.01)


def test_beam_on_winkler_scaling_T8():
    """Strip (ν = 0) on a Winkler bed under a line load: M_max = P/(4β) and the 2^{-1/4} scaling
    when k doubles (Hetényi; docs/verification.md T8 0.841)."""
    t, L, w = 0.05, 12.0, 0.2
    D = E * t**3 / 12
    P = 1.0e4  # N per metre of width
    out = []
    for k in (1.29e6, 2.58e6):
        model, mesh, _ = _plate(240, 2, L, w, t, k=k, nu=0.0, support="free")
        line = mesh.grid[mesh.grid.shape[0] // 2, :]
        line = line[line >= 0]
        T = model.T
        f = np.zeros(T.shape[0])
        # consistent line load across the width: quadratic edge weights 1/6, 2/3, 1/6 per element
        f[5 * line + 2] = P * w / 2 * np.array([1 / 6, 2 / 3, 1 / 3, 2 / 3, 1 / 6])
        u = sla.spsolve(model.K.tocsc(), T.T @ f)
        rec = shell_recovery(model)
        R = rec.resultants(u)
        Mmax = R[:, 3].max()
        beta = (k / (4 * D)) ** 0.25
        assert Mmax == pytest.approx(P / (4 * beta), rel=0.02)
        out.append(Mmax)
    assert out[1] / out[0] == pytest.approx(2 ** -0.25, rel=3e-3)


def test_symmetric_load_gives_symmetric_field():
    """Two patches symmetric about both centre lines: the moment field is mirror-symmetric."""
    a, b = 2.0, 1.5
    model, mesh, load = _plate(16, 12, a, b, 0.05, k=2e7)
    f = load(1e4, 0.25, 0.5, 0.25, 0.5) + load(1e4, 1.5, 1.75, 0.25, 0.5) \
        + load(1e4, 0.25, 0.5, 1.0, 1.25) + load(1e4, 1.5, 1.75, 1.0, 1.25)
    u = sla.spsolve(model.K.tocsc(), f)
    rec = shell_recovery(model)
    R = rec.resultants(u)
    xy = rec.xyz[:, :2]
    key = {(round(x, 6), round(y, 6)): i for i, (x, y) in enumerate(xy)}
    mirror_x = np.array([key[(round(a - x, 6), round(y, 6))] for x, y in xy])
    mirror_y = np.array([key[(round(x, 6), round(b - y, 6))] for x, y in xy])
    scale = np.abs(R[:, 3:5]).max()
    assert np.abs(R[:, 3:5] - R[mirror_x, 3:5]).max() < 1e-8 * scale
    assert np.abs(R[:, 3:5] - R[mirror_y, 3:5]).max() < 1e-8 * scale
    # twisting moment is antisymmetric
    assert np.abs(R[:, 5] + R[mirror_x, 5]).max() < 1e-8 * scale


def test_surface_stress_T6_and_principal():
    """σ = 6M/t² (docs/verification.md T6: 9.72 kNm/m → 1.615 MPa, 8.54 → 1.419 MPa at t = 0.19 m); the
    principal stress of a pure-shear state is |τ|; uniaxial states return σ."""
    R = np.array([[0, 0, 0, 8.54e3, 9.72e3, 0.0]])
    s = surface_stresses(R, np.array([0.19]))
    assert s[0, 1, 1] == pytest.approx(1.615e6, rel=1e-3)  # bottom, σ_y (lateral)
    assert s[0, 1, 0] == pytest.approx(1.419e6, rel=1e-3)
    assert s[0, 0, 1] == pytest.approx(-1.615e6, rel=1e-3)  # top in compression
    assert principal_max(np.array(0.0), np.array(0.0), np.array(2.0)) == pytest.approx(2.0)
    assert principal_max(np.array(3.0), np.array(-1.0), np.array(0.0)) == pytest.approx(3.0)
    # membrane part: N/t on both faces
    s2 = surface_stresses(np.array([[1.9e5, 0, 0, 0, 0, 0]]), np.array([0.19]))
    assert s2[0, :, 0] == pytest.approx([1.0e6, 1.0e6])


@pytest.mark.parametrize("points", ["nodes", "gauss"])
def test_recovery_matrix_is_the_staged_product_and_composes_with_a_basis(points):
    """The one sparse recovery matrix equals the staged recovery written out here (gather q_e = (T q)[el],
    the element operators of shell8, the average over the elements at a node), and the streamed modal
    hook composed with a basis V (a parity class's V_χ) takes V's coordinates: apply(x) = resultants(V x)."""
    model, _, _ = _plate(6, 4, 2.0, 1.5, 0.05, k=2e7)
    rec = shell_recovery(model, points=points)
    rng = np.random.default_rng(5)
    q = rng.standard_normal((rec.T_rows.shape[1], 3))
    ue = (rec.T_rows @ q)[rec.el_local]  # (n_el, 40, 3)
    staged = np.einsum("erc,eck->erk", rec.operator, ue).reshape(-1, 6 * 3)
    staged = (rec.averaging @ staged).reshape(rec.n_points, 6, 3)
    got = rec.resultants(q)
    assert np.allclose(got, staged, rtol=0, atol=1e-12 * np.abs(staged).max())
    V = sp.random(rec.T_rows.shape[1], 9, density=0.3, random_state=2, format="csr")
    x = rng.standard_normal((9, 4))
    op = rec.modal_extras(np.float64).composed(V)
    out = op.apply(x)["stress_resultants"]
    want = rec.resultants(V @ x)
    assert out.shape == (rec.n_points, 6, 4)
    assert np.allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())
