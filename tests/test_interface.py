"""Interface matrices of the resilient layers and the pad point springs (docs/fe_model.md, Shells, interfaces and joints).

References: exact integrals (k·A for a uniform translation, k∫x² dA for a rotation), the rigid-body
property (a rigid motion of the whole stack does not strain the layer), positive semi-definiteness
of a consistent Gram matrix, and isoparametric interpolation."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.fe.elements import interface, shell8
from slabtrack.fe.mesh import structured_quad8


def _mesh():
    m = structured_quad8(np.array([0.0, 0.4, 1.1, 1.5]), np.array([-0.6, 0.1, 0.6]))
    return m, m.nodes[m.elements]


def _pair_vector(m, fields_a, fields_b):
    """Element 80-vectors [a | b] from nodal (n_nodes, 5) fields of the upper and lower layer."""
    ea = fields_a[m.elements].reshape(-1, 40)
    eb = fields_b[m.elements].reshape(-1, 40)
    return np.concatenate([ea, eb], axis=1)


def test_uniform_translation_gives_k_times_area():
    """Reference: a uniform relative translation d gives the layer energy ½ k A d² in each direction."""
    m, xy = _mesh()
    A = 1.5 * 1.2
    k = (2e8, 3e8, 1e9)
    K = interface.expand_blocks(interface.slab_mat_blocks(xy, k, 0.19, 0.26), 80)
    n = m.nodes.shape[0]
    for comp, kk in ((0, k[0]), (1, k[1]), (2, k[2])):
        a = np.zeros((n, 5))
        a[:, comp] = 1.0
        q = _pair_vector(m, a, np.zeros((n, 5)))
        assert np.einsum("ei,eij,ej->", q, K, q) == pytest.approx(kk * A, rel=1e-12)
    # foundation
    loc, Kw = interface.winkler_block(xy, 1e8)
    w = np.ones((xy.shape[0], 8))
    assert np.einsum("ei,eij,ej->", w, Kw, w) == pytest.approx(1e8 * A, rel=1e-12)


def test_relative_rotation_energy():
    """Reference: the upper layer rotating by θy about the y axis through the interface while the
    lower one stays put gives w = −xθ on the upper layer, energy k_z θ² ∫x² dA."""
    m, xy = _mesh()
    n = m.nodes.shape[0]
    kz = 1e9
    K = interface.expand_blocks(interface.slab_mat_blocks(xy, (0.0, 0.0, kz), 0.19, 0.26), 80)
    th = 1e-3
    a = np.zeros((n, 5))
    a[:, 2] = -m.nodes[:, 0] * th
    a[:, 4] = th
    q = _pair_vector(m, a, np.zeros((n, 5)))
    Ix = 1.2 * 1.5**3 / 3
    assert np.einsum("ei,eij,ej->", q, K, q) == pytest.approx(kz * th**2 * Ix, rel=1e-12)


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_rigid_motion_of_stack_is_strain_free(axis):
    """Reference: rigid-body kinematics with the mid-surface offsets — a rigid rotation of panel and
    roadbed together (panel mid-surface at z = −t_a/2, roadbed at +t_b/2, interface at z = 0) leaves
    no relative displacement at the interface, so K_if q = 0."""
    m, xy = _mesh()
    ta, tb = 0.19, 0.26
    n = m.nodes.shape[0]
    K = interface.expand_blocks(interface.slab_mat_blocks(xy, (1e9, 1e9, 1e9), ta, tb), 80)
    rot = {"x": np.array([1e-3, 0, 0]), "y": np.array([0, 1e-3, 0]), "z": np.array([0, 0, 1e-3])}[axis]

    def rigid(z):
        r = np.column_stack([m.nodes, np.full(n, z)])
        d = np.cross(rot, r) + np.array([1e-4, -2e-4, 3e-4])
        f = np.zeros((n, 5))
        f[:, 0:3] = d
        f[:, 3], f[:, 4] = rot[0], rot[1]
        return f

    q = _pair_vector(m, rigid(-ta / 2), rigid(tb / 2))
    assert np.abs(np.einsum("eij,ej->ei", K, q)).max() < 1e-9 * np.abs(K).max() * np.abs(q).max()


def test_consistent_matrices_are_psd_and_uniform_load_exact():
    """Reference: a consistent Gram matrix ∫NᵀN is positive semi-definite (no negative lumped
    weights enter the springs); the corner weights of ∫N dA are negative (−A/12 per corner of a
    rectangle), which is why the layer is never lumped with them."""
    m, xy = _mesh()
    K = interface.expand_blocks(interface.slab_mat_blocks(xy, (1e9, 1e9, 1e9), 0.19, 0.26), 80)
    ev = np.linalg.eigvalsh(K)
    assert ev.min() > -1e-10 * ev.max()
    assert np.all(np.diagonal(K, axis1=1, axis2=2)[:, np.r_[0:40]].reshape(-1, 8, 5)[:, :, 0:3] > 0)
    wts = shell8.shell8_load_gram(xy)
    area = np.abs((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 3, 1] - xy[:, 0, 1]))
    assert np.allclose(wts[:, :4], -area[:, None] / 12)
    assert np.allclose(wts[:, 4:], area[:, None] / 3)


def test_pad_springs_rigid_offset_and_shape_functions():
    """Reference: a pad spring's elongation is w_rail + dx·θ − w_shell(point); a rail and shell
    moving together rigidly (w = w0 + xθ on both, any dx) give zero elongation, and a uniform
    relative settlement gives the pad stiffness k·d² in total over the n springs."""
    m, xy = _mesh()
    offs = interface.footprint_offsets(0.15, 0.15, 3, 3)
    assert np.allclose(offs.mean(axis=0), 0.0) and offs.shape == (9, 2)
    seat = np.array([0.7, 0.3])
    pts = seat + offs
    el = np.array([np.flatnonzero((xy[:, 0, 0] <= p[0]) & (xy[:, 1, 0] > p[0]) & (xy[:, 0, 1] <= p[1])
                                  & (xy[:, 3, 1] > p[1]))[0] for p in pts])
    Nw = shell8.point_weights(xy[el], pts)
    a = interface.pad_coefficients_shell(offs[:, 0], Nw)
    w0, th = 1e-3, 2e-4
    w_shell = w0 + th * (xy[el][..., 0] - seat[0])  # w = w0 + (x − x_seat)θ, quadratic-exact
    q = np.concatenate([np.full((9, 1), w0), np.full((9, 1), th), w_shell], axis=1)
    assert np.allclose(np.einsum("si,si->s", a, q), 0.0, atol=1e-15)
    Kp = interface.point_springs(34e6 / 9, a)
    d = 1e-3
    q2 = np.concatenate([np.full((9, 1), d), np.zeros((9, 1)), np.zeros((9, 8))], axis=1)
    assert np.einsum("si,sij,sj->", q2, Kp, q2) == pytest.approx(34e6 * d**2, rel=1e-12)
