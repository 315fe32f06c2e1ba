"""Consistent interface matrices of the resilient layers, and point springs with rigid offsets
(docs/fe_model.md, Shells, interfaces and joints; paper Section 3, Table 1, Fig. 3).

* Slab mat between panel (upper shell a) and roadbed (lower shell b) on coincident 8-node elements:
  K_if = ∫_A N_relᵀ diag(k_x, k_y, k_z) N_rel dA, where N_rel interpolates the relative displacement of
  the **bottom face of a** (z = +t_a/2 below its mid-surface) and the **top face of b** (z = −t_b/2),
  so the rotations enter through the offsets (z positive downward, shell8 kinematics):
      Δu = (u_a + t_a/2·θy_a) − (u_b − t_b/2·θy_b)
      Δv = (v_a − t_a/2·θx_a) − (v_b + t_b/2·θx_b)
      Δw = w_a − w_b
  Because both elements share the shape functions N, each direction is G ⊗ c cᵀ with the consistent
  gram G = ∫NᵀN dA (3 × 3 Gauss) and the offset coefficients c — positive semi-definite by
  construction; no lumping with the negative serendipity corner weights (docs/fe_model.md, Shells, interfaces and joints).
* Winkler foundation under the roadbed: k_f ∫ N_wᵀN_w dA on the w DOFs of each element.
* Damping matrices are built by the same functions with the damping per area.
* Point springs (rail pads, paper Fig. 3): each spring k joins two points; its relative displacement
  is a linear form aᵀq of the DOFs involved (a rail node through a rigid offset, a shell point
  through the shell shape functions), giving k a aᵀ.

Local DOF indices refer to the concatenated element vectors [element a (40) | element b (40)] in
shell8 node-major (u, v, w, θx, θy) order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.fe.elements.shell8 import N_NODE_DOFS, shell8_matrices, stacked_elements

_U, _V, _W, _TX, _TY = range(5)


def _local(comp: int, element: int) -> np.ndarray:
    """Local indices (8,) of one DOF component of element 0 (a) or 1 (b) in the 80-vector."""
    return element * 8 * N_NODE_DOFS + np.arange(8) * N_NODE_DOFS + comp


def shell_gram(xy: ArrayLike) -> np.ndarray:
    """Consistent gram ∫ NᵀN dA (n_el, 8, 8) of 8-node elements (3 × 3 Gauss)."""
    (xy,) = stacked_elements(xy)
    return shell8_matrices(xy, 1.0, 1.0, 0.0, 1.0).mass_gram


def _kron_blocks(gram: np.ndarray, coeffs: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """G ⊗ c cᵀ per element: coeffs (n_el, m) per-node coefficients → (n_el, 8m, 8m) in the order
    [component 0 nodes 0..7, component 1 nodes 0..7, …]."""
    cc = np.einsum("ea,eb->eab", coeffs, coeffs) * scale[:, None, None]
    n, m = coeffs.shape
    return np.einsum("eab,eij->eaibj", cc, gram).reshape(n, 8 * m, 8 * m)


def slab_mat_blocks(
    xy: ArrayLike, k_xyz: tuple[float, float, float], t_upper: ArrayLike, t_lower: ArrayLike,
    gram: np.ndarray | None = None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Consistent interface matrices between coincident upper/lower shell elements, per direction.

    ``k_xyz`` stiffness (or damping) per area in x, y, z (N/m³ or N·s/m³); ``t_upper``, ``t_lower``
    thicknesses of the upper (panel) and lower (roadbed) elements.  Returns a list of
    ``(local_dofs (n_loc,), matrices (n_el, n_loc, n_loc))`` — x: (u_a, θy_a, u_b, θy_b),
    y: (v_a, θx_a, v_b, θx_b), z: (w_a, w_b); directions with zero modulus are omitted."""
    (xy,) = stacked_elements(xy)
    n = xy.shape[0]
    G = shell_gram(xy) if gram is None else gram
    ta = np.broadcast_to(np.asarray(t_upper, dtype=float), (n,))
    tb = np.broadcast_to(np.asarray(t_lower, dtype=float), (n,))
    one = np.ones(n)
    kx, ky, kz = (float(k) for k in k_xyz)
    out = []
    if kx:
        dofs = np.concatenate([_local(_U, 0), _local(_TY, 0), _local(_U, 1), _local(_TY, 1)])
        c = np.stack([one, 0.5 * ta, -one, 0.5 * tb], axis=1)
        out.append((dofs, _kron_blocks(G, c, kx * one)))
    if ky:
        dofs = np.concatenate([_local(_V, 0), _local(_TX, 0), _local(_V, 1), _local(_TX, 1)])
        c = np.stack([one, -0.5 * ta, -one, -0.5 * tb], axis=1)
        out.append((dofs, _kron_blocks(G, c, ky * one)))
    if kz:
        dofs = np.concatenate([_local(_W, 0), _local(_W, 1)])
        c = np.stack([one, -one], axis=1)
        out.append((dofs, _kron_blocks(G, c, kz * one)))
    return out


def winkler_block(xy: ArrayLike, k: float, gram: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Consistent Winkler foundation k ∫ N_wᵀN_w dA on the w DOFs of each element:
    ``(local_dofs (8,), matrices (n_el, 8, 8))``; local DOFs index the element's 40-vector."""
    G = shell_gram(xy) if gram is None else gram
    return _local(_W, 0), float(k) * G


def winkler_block_varying(N: np.ndarray, weights: np.ndarray, k: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Winkler foundation with the modulus varying within the element: ∫ k N_wᵀN_w dA by the 3 × 3
    Gauss rule of ``shell8.gauss3_points`` (``N`` (9, 8), ``weights`` (n_el, 9) m²) with ``k`` (n_el, 9)
    per area at those points.  Returns ``(local_dofs (8,), matrices (n_el, 8, 8))``; a uniform k gives
    :func:`winkler_block` (the same rule) to round-off."""
    wk = np.asarray(weights, dtype=float) * np.asarray(k, dtype=float)
    return _local(_W, 0), np.einsum("ep,pi,pj->eij", wk, N, N)


def expand_blocks(blocks: list[tuple[np.ndarray, np.ndarray]], n_local: int) -> np.ndarray:
    """Sum block matrices into dense (n_el, n_local, n_local) element matrices (tests, small models)."""
    n = blocks[0][1].shape[0]
    out = np.zeros((n, n_local, n_local))
    for dofs, mats in blocks:
        out[:, dofs[:, None], dofs[None, :]] += mats
    return out


def point_springs(k: ArrayLike, coefficients: ArrayLike) -> np.ndarray:
    """Springs whose elongation is ``aᵀq``: ``k`` (n_s,), ``coefficients`` a (n_s, n) → k a aᵀ (n_s, n, n)."""
    a = np.asarray(coefficients, dtype=float)
    k = np.broadcast_to(np.asarray(k, dtype=float), a.shape[:1])
    return np.einsum("s,si,sj->sij", k, a, a)


def footprint_offsets(length_x: float, length_y: float, n_x: int, n_y: int) -> np.ndarray:
    """Spring positions (n_x·n_y, 2) relative to the rail seat: centres of n_x × n_y equal sub-areas
    of the pad footprint (paper Fig. 3; docs/fe_model.md, Track data: 0.15 × 0.15 m, 3 × 3 [assumption])."""
    dx = (np.arange(n_x) + 0.5) / n_x * length_x - 0.5 * length_x
    dy = (np.arange(n_y) + 0.5) / n_y * length_y - 0.5 * length_y
    X, Y = np.meshgrid(dx, dy, indexing="ij")
    return np.stack([X.ravel(), Y.ravel()], axis=-1)


def pad_coefficients_shell(dx: ArrayLike, shell_weights: ArrayLike) -> np.ndarray:
    """Elongation coefficients of pad springs rail → shell, (n_s, 10) for DOFs
    (w_rail, θ_rail, w of the 8 shell nodes).

    The rail point sits at the seat node plus a rigid offset ``dx`` along the rail, so its deflection
    is w + dx·θ (θ has the sign of dw/dx, fe.elements.beam); the panel point is interpolated with
    the shell shape functions ``shell_weights`` (n_s, 8).  Positive elongation = pad compression
    (w positive downward)."""
    dx = np.asarray(dx, dtype=float)
    Nw = np.asarray(shell_weights, dtype=float)
    return np.concatenate([np.ones((dx.size, 1)), dx[:, None], -Nw], axis=1)
