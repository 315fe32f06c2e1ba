"""3D track builder (docs/fe_model.md, Model; paper Section 3, Table 1; docs/verification.md F1–F3).

References: closed forms (Timoshenko cantilever and Saint-Venant torsion through the beam–shell MPC;
beam on elastic foundation for the static rail deflection), exact masses of the layers, the paper's
data (F1–F3), and the cross-check of the shell and beam representations of the same slab."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.cli import main
from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.assembly import assemble, transformation_matrix
from slabtrack.fe.elements import frame, shell8
from slabtrack.fe.mesh import structured_quad8
from slabtrack.fe.track3d import build_track3d, estimate_track3d, rigid_section_mpc

SMALL = {"track": {"layout": {"n_seats": 24, "shell_panels": 1}, "mesh": {"element_size": 0.26}}}


def _solve(K, f):
    lu = sla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return lu.solve(f)


@pytest.fixture(scope="module")
def small():
    cfg = load_config(None, SMALL)
    return cfg, build_track3d(cfg)


def test_paper_data_defaults():
    """Reference: paper Table 1 and Section 3 (docs/verification.md F1–F3)."""
    cfg = load_config()
    t = cfg.track
    assert (t.foundation.stiffness, t.foundation.damping) == (100e6, 82e3)
    assert (t.slab_mat.stiffness, t.slab_mat.damping) == (1.0e9, 250e3)
    assert (t.pad.stiffness, t.pad.damping) == (34e6, 5.8e3)
    assert (t.rail.EI, t.rail.kappa_GA, t.rail.mass_per_length, t.rail.rotary_inertia) == (6.4e6, 250e6, 60.0, 0.24)
    assert t.layout.n_seats * t.layout.seat_spacing == pytest.approx(78.0)
    assert t.layout.seats_per_panel * t.layout.seat_spacing == pytest.approx(5.2)
    assert t.mesh.element_size == 0.11 and t.rail.lateral_position == 0.75
    est = estimate_track3d(cfg)
    # size estimate (docs/fe_model.md, Sizes and memory): about 2.3·10⁵ shell DOFs (we keep 5 DOFs/node, no drilling DOF)
    assert 1.7e5 < est["n_shell_dofs"] < 2.6e5


def test_matrices_symmetric_and_total_mass(small):
    """Reference: exact layer masses — a unit vertical translation (through T, so the MPC slaves
    follow) carries the rails 2·m·L, the panels ρ t1 w1 L and the roadbed ρ t2 w2 L (free ends, so
    that no w is clamped)."""
    _, mc = small
    for A in (mc.K, mc.C, mc.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
    cfg = load_config(None, {**SMALL, "track": {**SMALL["track"], "layout": {"n_seats": 24, "shell_panels": 1,
                                                                            "end_condition": "free"}}})
    m = build_track3d(cfg)
    r = np.zeros(m.n_dofs)
    full_w = np.concatenate([m.parts.rails.node_dofs[..., 0].ravel(), m.parts.beams.node_dofs[:, 2],
                             m.parts.shell.node_dofs[:, 2]])
    red = -np.ones(m.parts.dofs.n_full_dofs, dtype=np.int64)
    red[m.parts.dofs.retained] = np.arange(m.n_dofs)
    r[red[full_w][red[full_w] >= 0]] = 1.0
    L = m.parts.layout.length
    d = cfg.design
    mass = 2 * 60.0 * L + 2400 * d.t1 * d.w1 * L + 2400 * d.t2 * d.w2 * L
    assert r @ (m.M @ r) == pytest.approx(mass, rel=1e-10)
    # the MPC slaves (roadbed shell edges) follow the translation exactly: w = w_b + y·φx = 1
    q = m.T @ r
    edge = m.parts.shell.node_dofs[np.isin(m.parts.shell.node_dofs[:, 2], m.parts.dofs.retained,
                                                 invert=True), 2]
    assert edge.size and np.allclose(q[edge], 1.0)


def test_rails_and_parts_layout(small):
    """Reference: paper layout — rails at y = ±0.75 m, seats at (j + ½)·0.65 m on rail nodes, clamped
    rail ends; the documented ``parts`` keys are consistent with each other."""
    cfg, m = small
    assert [r.y for r in m.rails] == [-0.75, 0.75]
    for r in m.rails:
        assert r.w_dofs[0] == -1 and r.w_dofs[-1] == -1 and np.all(r.w_dofs[1:-1] >= 0)
        assert np.all(np.isin(np.round(m.parts.pads.seat_x, 9), np.round(r.x, 9)))
    sh = m.parts.shell
    assert sh.element_dofs.shape == (sh.elements.shape[0], 40)
    assert np.array_equal(sh.element_dofs, sh.node_dofs[sh.elements].reshape(-1, 40))
    n_pe = sh.n_panel_elements
    assert sh.is_panel[:n_pe].all() and not sh.is_panel[n_pe:].any()
    assert np.all(sh.thickness[:n_pe] == cfg.design.t1) and np.all(sh.thickness[n_pe:] == cfg.design.t2)
    assert np.all(sh.panel_id[:n_pe] == 1) and np.all(sh.panel_id[n_pe:] == -1)
    assert np.allclose(sh.nodes[sh.elements[:n_pe]][..., 2], -cfg.design.t1 / 2)
    x0, x1 = m.parts.layout.shell_x
    assert (x0, x1) == pytest.approx((5.2, 10.4))
    assert sh.nodes[:, 0].min() == pytest.approx(x0) and sh.nodes[:, 0].max() == pytest.approx(x1)


def _rail_deflection(m, x_seat):
    r = m.rails[0]
    i = int(np.argmin(np.abs(r.x - x_seat)))
    f = np.zeros(m.n_dofs)
    P = 83.876e3
    f[r.w_dofs[i]] = P
    q = _solve(m.K, f)
    return q[r.w_dofs[i]], q


def test_static_wheel_load_vs_beam_on_elastic_foundation():
    """Reference: beam-on-elastic-foundation superposition (Hetényi) for P0 = 83.876 kN on one rail:
    rail on smeared pads on a rigid base, Pβ/2k = 0.959 mm (docs/verification.md F5), plus the slab (panel and
    roadbed bending stiffnesses added, non-composite) as a beam on the Winkler bed k_f·w2 under P,
    plus its twist under P·0.75 m on the torsional bed k_f w2³/12.  The estimate ignores the
    compliance of the slab mat and the discreteness of the pads, so agreement within 10 % is expected
    (measured difference is reported in docs/fe_model.md).  Also: the shell and the beam zone carry
    the same load with deflections within 5 % (two representations of the same slab)."""
    cfg = load_config(None, {"track": {"layout": {"n_seats": 40, "shell_panels": 1},
                                       "mesh": {"element_size": 0.22}}})
    m = build_track3d(cfg)
    P = 83.876e3
    d = cfg.design
    Ep, Er = 31e9, cfg.materials.roadbed.E
    k_rail = 34e6 / 0.65
    beta_r = (k_rail / (4 * 6.4e6)) ** 0.25
    w_rail = P * beta_r / (2 * k_rail)
    assert w_rail == pytest.approx(0.959e-3, rel=1e-3)  # docs/verification.md F5
    EI = Ep * d.w1 * d.t1**3 / 12 + Er * d.w2 * d.t2**3 / 12
    kf = 100e6 * d.w2
    beta_s = (kf / (4 * EI)) ** 0.25
    w_slab = P * beta_s / (2 * kf)
    sp = frame.rect_section(d.w1, d.t1, Ep, 0.15, 2400)
    sr = frame.rect_section(d.w2, d.t2, Er, 0.15, 2400)
    kt = 100e6 * d.w2**3 / 12
    lam = (kt / (sp.GJ + sr.GJ)) ** 0.5
    phi = P * 0.75 * lam / (2 * kt)
    w_ref = w_rail + w_slab + 0.75 * phi
    seats = m.parts.pads.seat_x
    x0, x1 = m.parts.layout.shell_x
    x_shell = seats[np.argmin(np.abs(seats - 0.5 * (x0 + x1)))]
    w_shell, _ = _rail_deflection(m, x_shell)
    assert w_shell == pytest.approx(w_ref, rel=0.10)
    x_beam = seats[np.argmin(np.abs(seats - 0.25 * m.parts.layout.length))]  # beam zone
    assert x_beam < x0 - 2.0
    w_beam, _ = _rail_deflection(m, x_beam)
    assert w_beam == pytest.approx(w_shell, rel=0.05)


def _strip_beam_shell_beam(b, t, Lb, Ls, h):
    """Clamped beam [0, Lb] – shell strip [Lb, Lb + Ls] – beam [Lb + Ls, 2Lb + Ls], tied by the rigid
    section MPC on both shell edges; ν = 0 so that the strip is exactly a Timoshenko beam in bending."""
    E, nu, rho = 30e9, 0.0, 2400.0
    sec = frame.rect_section(b, t, E, nu, rho)
    mesh = structured_quad8(Lb + np.linspace(0, Ls, int(round(Ls / h)) + 1), np.linspace(-b / 2, b / 2, 5))
    nb = int(round(Lb / 0.25))
    xb1 = np.linspace(0, Lb, nb + 1)
    n_b = 2 * (nb + 1)
    bdofs = np.arange(6 * n_b).reshape(n_b, 6)
    sdofs = 6 * n_b + np.arange(5 * mesh.nodes.shape[0]).reshape(-1, 5)
    n = 6 * n_b + sdofs.size
    Kb1, _ = frame.frame_matrices(np.diff(xb1), sec)
    K = assemble(Kb1, np.concatenate([bdofs[:nb], bdofs[1:nb + 1]], axis=1), n)
    K = K + assemble(Kb1, np.concatenate([bdofs[nb + 1:-1], bdofs[nb + 2:]], axis=1), n)
    Ks, _ = shell8.shell8_matrices(mesh.element_xy(), t, E, nu, rho).full()
    K = K + assemble(Ks, sdofs[mesh.elements].reshape(-1, 40), n)
    trip = []
    for side, master in (("x0", nb), ("x1", nb + 1)):
        en = mesh.edge_nodes(side)
        trip.append(rigid_section_mpc(sdofs[en], mesh.nodes[en, 1], 0.0, bdofs[master]))
    s, mm, c = (np.concatenate([tr[i] for tr in trip]) for i in range(3))
    T, _ = transformation_matrix(n, s, mm, c, bdofs[0])
    return sec, (T.T @ K @ T).tocsc(), T, bdofs[-1]


def test_mpc_beam_shell_cantilever_bending_and_torsion():
    """Reference: closed forms through the beam–shell–beam MPC model (rigid section, docs/fe_model.md, Constraints):
    tip deflection P(L³/3EI + L/κGA) (ν = 0: the Mindlin strip has D·b = EI and κGt·b = κGA) and
    tip twist T·L/GJ with Roark's J.  The Mindlin strip reproduces the elastic J (0.3122 vs 0.3123
    b t³ at b/t = 10), but each rigid-section edge restrains the strip's warping over ~0.2 b, which
    stiffens the model by ~0.4 m of shell length: 1.5 % of the twist over L = 26 m; tolerance 3 %."""
    b, t, Lb, Ls = 1.0, 0.1, 10.0, 6.0
    sec, K, T, tip = _strip_beam_shell_beam(b, t, Lb, Ls, 0.25)
    L = 2 * Lb + Ls
    n = K.shape[0]
    f_full = np.zeros(T.shape[0])
    f_full[tip[2]] = 1e3
    q = T @ sla.spsolve(K, T.T @ f_full)
    assert q[tip[2]] == pytest.approx(1e3 * (L**3 / (3 * sec.EI_y) + L / sec.kGA), rel=5e-3)
    f_full[:] = 0
    f_full[tip[3]] = 1e3
    q = T @ sla.spsolve(K, T.T @ f_full)
    assert q[tip[3]] == pytest.approx(1e3 * L / sec.GJ, rel=3e-2)
    assert n < T.shape[0]


def test_cracked_panel_override_and_inputs():
    """Reference: monotonicity of the static flexibility — a thinner (cracked-equivalent) panel gives a
    larger rail deflection; the override is recorded in ``inputs`` (cache key)."""
    cfg = load_config(None, SMALL)
    m0 = build_track3d(cfg)
    m1 = build_track3d(cfg, panel_t=0.12)
    x = m0.parts.pads.seat_x[12]
    w0, _ = _rail_deflection(m0, x)
    w1, _ = _rail_deflection(m1, x)
    assert w1 > w0
    assert m1.inputs["panel"]["t"] == 0.12 and m0.inputs["panel"]["t"] == cfg.design.t1
    assert m1.parts.shell.density[0] == pytest.approx(2400 * cfg.design.t1 / 0.12)  # gross mass


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"track": {"mesh": {"element_size": 6.0}}}, "track.mesh.element_size"),
        ({"track": {"mesh": {"element_size": 0.02}}}, "track.mesh.element_size"),
        ({"track": {"layout": {"n_seats": 30}}}, "track.layout.n_seats"),
        ({"track": {"layout": {"shell_panels": 50}}}, "track.layout.shell_panels"),
    ],
)
def test_bad_input_names_field(changes, field):
    """Reference: the input contract (docs/fe_model.md): oversize elements, meshes above
    ``track.mesh.max_memory_bytes`` (8 GiB default; 0.02 m is far above) and inconsistent layouts
    raise SlabtrackInputError naming the field — before anything is assembled."""
    cfg = load_config(None, changes)
    with pytest.raises(SlabtrackInputError) as err:
        build_track3d(cfg)
    assert err.value.field == field


def test_element_size_zero_rejected_by_config_and_cli(capsys):
    """Reference: the CLI contract — element size ≤ 0 or larger than the panel: one line naming the
    option as typed (docs/user_guide.md, "Errors and warnings"), with its unit, exit code 2."""
    with pytest.raises(SlabtrackInputError):
        load_config(None, {"track": {"mesh": {"element_size": 0.0}}})
    assert main(["export-vtk", "--out", "/tmp/never", "--element-size", "0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --element-size: must be > 0 m") and err.count("\n") == 1
    assert main(["export-vtk", "--out", "/tmp/never", "--element-size", "9"]) == 2
    assert "error: --element-size:" in capsys.readouterr().err
