"""3D frame element for the beam zones (docs/fe_model.md, Shells, interfaces and joints).

References: Timoshenko cantilever tip deflection PL³/(3EI) + PL/(κGA) in both planes, Saint-Venant
torsion TL/(GJ), axial PL/(EA), Roark's torsion constant of a square (0.1406 a⁴), six rigid-body
modes of a free beam, and the Winkler beam of Hetényi, w = Pβ/(2k)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements import frame

E, NU, RHO = 30e9, 0.2, 2400.0


def _beam(n_el, length, sec):
    x = np.linspace(0, length, n_el + 1)
    K, M = frame.frame_matrices(np.diff(x), sec)
    dofs = np.stack([np.arange(n_el) * 6 + i for i in range(12)], axis=1)
    n = (n_el + 1) * 6
    return x, assemble(K, dofs, n).toarray(), assemble(M, dofs, n).toarray(), dofs


def test_section_properties():
    """Reference: Roark — torsion constant of a square a × a is 0.1406 a⁴ (formula gives 0.1408)."""
    s = frame.rect_section(1.0, 1.0, E, NU, RHO)
    G = E / (2 * (1 + NU))
    assert s.GJ / G == pytest.approx(0.1406, rel=3e-3)
    s = frame.rect_section(2.6, 0.19, E, NU, RHO)
    assert s.EI_y == pytest.approx(E * 2.6 * 0.19**3 / 12)
    assert s.EI_z == pytest.approx(E * 0.19 * 2.6**3 / 12)


def test_cantilever_closed_forms():
    """Reference: Timoshenko cantilever tip deflection PL³/(3EI) + PL/(κGA) (vertical and lateral),
    torsion TL/GJ and axial PL/EA — exact for the interdependent element with any mesh."""
    sec = frame.rect_section(0.6, 0.3, E, NU, RHO)
    L = 4.0
    x, K, M, dofs = _beam(5, L, sec)
    free = np.arange(6, K.shape[0])
    tip = K.shape[0] - 6
    for dof, flex in (
        (2, L**3 / (3 * sec.EI_y) + L / sec.kGA),
        (1, L**3 / (3 * sec.EI_z) + L / sec.kGA),
        (3, L / sec.GJ),
        (0, L / sec.EA),
    ):
        f = np.zeros(K.shape[0])
        f[tip + dof] = 1e3
        q = np.zeros(K.shape[0])
        q[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
        assert q[tip + dof] == pytest.approx(1e3 * flex, rel=1e-10)
    # sign convention: a downward tip load (w > 0 down) rotates the tip by θy = −dw/dx < 0
    f = np.zeros(K.shape[0])
    f[tip + 2] = 1e3
    q = np.zeros(K.shape[0])
    q[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    assert q[tip + 4] == pytest.approx(-1e3 * L**2 / (2 * sec.EI_y), rel=1e-10)


def test_free_beam_rigid_modes_and_mass():
    """Reference: a free 3D beam has exactly 6 rigid-body modes; the total translational mass is ρAL."""
    sec = frame.rect_section(0.6, 0.3, E, NU, RHO)
    x, K, M, _ = _beam(4, 3.0, sec)
    ev = np.linalg.eigvalsh(K)
    assert np.sum(np.abs(ev) < 1e-9 * ev.max()) == 6
    one = np.zeros(K.shape[0])
    one[2::6] = 1.0
    assert one @ M @ one == pytest.approx(sec.rhoA * 3.0, rel=1e-12)


def test_beam_on_winkler_hetenyi():
    """Reference: Hetényi — infinite Euler–Bernoulli beam on a Winkler bed k (per length), point load
    P: w = Pβ/(2k), β = (k/4EI)^¼.  Long slender beam (20/β), shear negligible (κGA huge)."""
    b, t = 1.0, 0.3
    sec = frame.rect_section(b, t, E, NU, RHO, shear_factor=1e6)
    kf = 50e6  # N/m³ over width b
    beta = (kf * b / (4 * sec.EI_y)) ** 0.25
    L = 20 / beta
    n_el = 160
    x, K, M, dofs = _beam(n_el, L, sec)
    Kf = frame.beam_layer_matrices(np.diff(x), b, (0.0, 0.0, kf), (sec, t))
    K = K + assemble(Kf, dofs, K.shape[0]).toarray()
    keep = np.flatnonzero(np.isin(np.arange(K.shape[0]) % 6, [2, 4]))  # vertical plane, free ends
    f = np.zeros(K.shape[0])
    mid = n_el // 2 * 6 + 2
    f[mid] = 1e4
    q = np.zeros(K.shape[0])
    q[keep] = np.linalg.solve(K[np.ix_(keep, keep)], f[keep])
    assert q[mid] == pytest.approx(1e4 * beta / (2 * kf * b), rel=1e-3)


def test_layer_between_beams_rigid_motion_and_translation():
    """Reference: rigid-body kinematics — two stacked beams moving as one rigid body do not strain the
    layer between them; a uniform vertical settlement of the upper one gives k·b·L."""
    sa = frame.rect_section(2.6, 0.19, E, NU, RHO)
    sb = frame.rect_section(3.2, 0.26, E, NU, RHO)
    L = np.array([0.5, 0.7])
    K = frame.beam_layer_matrices(L, 2.6, (1e9, 1e9, 1e9), (sa, 0.19), (sb, 0.26))
    rot = np.array([1e-3, -2e-3, 0.5e-3])
    trans = np.array([1e-4, 2e-4, -3e-4])

    def node(x, z):
        d = trans + np.cross(rot, [x, 0.0, z])
        return np.concatenate([d, rot])

    q = np.zeros((2, 24))
    xs = np.array([[0.0, 0.5], [0.5, 1.2]])
    for e in range(2):
        q[e] = np.concatenate([node(xs[e, 0], -0.095), node(xs[e, 1], -0.095), node(xs[e, 0], 0.13),
                               node(xs[e, 1], 0.13)])
    assert np.abs(np.einsum("eij,ej->ei", K, q)).max() < 1e-9 * np.abs(K).max() * np.abs(q).max()
    q = np.zeros((2, 24))
    q[:, [2, 8]] = 1.0
    assert np.einsum("ei,eij,ej->", q, K, q) == pytest.approx(1e9 * 2.6 * L.sum(), rel=1e-12)
