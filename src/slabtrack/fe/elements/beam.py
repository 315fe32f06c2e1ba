"""Two-node Rayleigh–Timoshenko beam element (docs/modal.md, Rayleigh–Timoshenko rail element; paper Section 3).

DOFs per element: (w1, θ1, w2, θ2), w positive downward, θ the cross-section rotation with the sign of
dw/dx (θ = ψ).  Interdependent (exact static) interpolation with the shear parameter
Φ = 12 EI / (κGA L²): the cubic ``N_w`` and quadratic ``N_ψ`` solve the homogeneous Timoshenko
equations exactly, so the stiffness matrix is the exact static one and the element is free of shear
locking.  The mass matrix is consistent, translational ``m N_wᵀN_w`` plus rotary ``m r² N_ψᵀN_ψ``,
integrated with 6-point Gauss–Legendre (exact for these degree-6 integrands).

Everything is vectorised over elements: ``L``, ``EI`` … broadcast to ``(n_el,)`` and the matrices come
back stacked ``(n_el, 4, 4)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Bumped whenever an element formulation changes; it is part of the modal-cache key.
BEAM_ELEMENT_VERSION = 1

_GAUSS6_X, _GAUSS6_W = np.polynomial.legendre.leggauss(6)
#: 6-point Gauss abscissae and weights mapped to ξ ∈ [0, 1].
GAUSS6_XI = 0.5 * (_GAUSS6_X + 1.0)
GAUSS6_W = 0.5 * _GAUSS6_W


def shear_parameter(L: ArrayLike, EI: ArrayLike, kappa_GA: ArrayLike) -> np.ndarray:
    """Φ = 12 EI / (κGA L²) (docs/modal.md, Rayleigh–Timoshenko rail element); Φ → 0 recovers the Euler–Bernoulli element."""
    L = np.asarray(L, dtype=float)
    return 12.0 * np.asarray(EI, dtype=float) / (np.asarray(kappa_GA, dtype=float) * L**2)


def rt_shape_w(xi: ArrayLike, L: ArrayLike, Phi: ArrayLike) -> np.ndarray:
    """Deflection shape functions N_w(ξ), docs/modal.md, Rayleigh–Timoshenko rail element, shape ``broadcast(xi, L, Phi) + (4,)``.

    ``w(ξ) = N_w · (w1, θ1, w2, θ2)``.  The same functions interpolate the moving wheel–rail contact
    point and, transposed, distribute a point force P at ξ to the nodal forces and moments
    ``P N_wᵀ`` (consistent load vector)."""
    xi, L, Phi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (xi, L, Phi)))
    f = 1.0 / (1.0 + Phi)
    x2 = xi * xi
    x3 = x2 * xi
    out = np.empty(xi.shape + (4,))
    out[..., 0] = f * (2 * x3 - 3 * x2 - Phi * xi + 1 + Phi)
    out[..., 1] = f * L * (x3 - (2 + Phi / 2) * x2 + (1 + Phi / 2) * xi)
    out[..., 2] = f * (-2 * x3 + 3 * x2 + Phi * xi)
    out[..., 3] = f * L * (x3 - (1 - Phi / 2) * x2 - (Phi / 2) * xi)
    return out


def rt_shape_psi(xi: ArrayLike, L: ArrayLike, Phi: ArrayLike) -> np.ndarray:
    """Rotation shape functions N_ψ(ξ), docs/modal.md, Rayleigh–Timoshenko rail element, shape ``broadcast(xi, L, Phi) + (4,)``."""
    xi, L, Phi = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (xi, L, Phi)))
    f = 1.0 / (1.0 + Phi)
    x2 = xi * xi
    out = np.empty(xi.shape + (4,))
    out[..., 0] = f * 6 * (x2 - xi) / L
    out[..., 1] = f * (3 * x2 - (4 + Phi) * xi + 1 + Phi)
    out[..., 2] = -f * 6 * (x2 - xi) / L
    out[..., 3] = f * (3 * x2 - (2 - Phi) * xi)
    return out


def timoshenko_stiffness(L: ArrayLike, EI: ArrayLike, kappa_GA: ArrayLike) -> np.ndarray:
    """Closed-form exact Timoshenko stiffness K_e (docs/modal.md, Rayleigh–Timoshenko rail element), ``(n_el, 4, 4)``."""
    L, EI, kGA = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in (L, EI, kappa_GA)))
    Phi = shear_parameter(L, EI, kGA)
    c = EI / (L**3 * (1 + Phi))
    K = np.empty(L.shape + (4, 4))
    L2 = L * L
    K[..., 0, :] = np.stack([12 + 0 * L, 6 * L, -12 + 0 * L, 6 * L], axis=-1)
    K[..., 1, :] = np.stack([6 * L, (4 + Phi) * L2, -6 * L, (2 - Phi) * L2], axis=-1)
    K[..., 2, :] = np.stack([-12 + 0 * L, -6 * L, 12 + 0 * L, -6 * L], axis=-1)
    K[..., 3, :] = np.stack([6 * L, (2 - Phi) * L2, -6 * L, (4 + Phi) * L2], axis=-1)
    return K * c[..., None, None]


def weighted_shape_gram(L: ArrayLike, Phi: ArrayLike, weight: ArrayLike, rotary: ArrayLike = 0.0) -> np.ndarray:
    """∫₀^L (weight N_wᵀN_w + rotary N_ψᵀN_ψ) dx by 6-point Gauss, ``(n_el, 4, 4)``.

    With (m, m r²) this is the consistent mass; with a Winkler modulus per length it is the
    consistent foundation matrix (the 2D regression case of docs/verification.md: a consistent Winkler foundation with N_w)."""
    L, Phi, weight, rotary = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (L, Phi, weight, rotary))
    )
    Nw = rt_shape_w(GAUSS6_XI[:, None], L[None, :], Phi[None, :])  # (6, n_el, 4)
    Np = rt_shape_psi(GAUSS6_XI[:, None], L[None, :], Phi[None, :])
    out = np.einsum("g,gei,gej->eij", GAUSS6_W, Nw, Nw) * weight[:, None, None]
    out += np.einsum("g,gei,gej->eij", GAUSS6_W, Np, Np) * rotary[:, None, None]
    return out * L[:, None, None]


def gauss_weighted_gram(L: ArrayLike, Phi: ArrayLike, weight: ArrayLike) -> np.ndarray:
    """∫₀^L k(x) N_wᵀN_w dx by 6-point Gauss with ``weight`` (n_el, 6) the modulus per length at the
    points ``GAUSS6_XI`` of each element (a foundation varying along the beam), ``(n_el, 4, 4)``; a
    constant weight gives :func:`weighted_shape_gram` to round-off."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    Phi = np.broadcast_to(np.asarray(Phi, dtype=float), L.shape)
    Nw = rt_shape_w(GAUSS6_XI[:, None], L[None, :], Phi[None, :])  # (6, n_el, 4)
    kw = np.asarray(weight, dtype=float).T  # (6, n_el)
    return np.einsum("g,ge,gei,gej->eij", GAUSS6_W, kw, Nw, Nw) * L[:, None, None]


def rayleigh_timoshenko_matrices(
    L: ArrayLike, EI: ArrayLike, kappa_GA: ArrayLike, m: ArrayLike, m_r2: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of Rayleigh–Timoshenko elements (docs/modal.md, Rayleigh–Timoshenko rail element).

    ``L`` (n_el,) element lengths; ``EI`` bending stiffness, ``kappa_GA`` shear stiffness κGA,
    ``m`` mass per length, ``m_r2`` rotary inertia per length (m r²), each scalar or (n_el,).
    Returns ``(K, M)``, each ``(n_el, 4, 4)`` for DOFs (w1, θ1, w2, θ2)."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    if np.any(~(L > 0)):
        raise ValueError("element lengths must be > 0")
    EI, kGA, m, m_r2 = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) * np.ones_like(L) for a in (EI, kappa_GA, m, m_r2))
    )
    K = timoshenko_stiffness(L, EI, kGA)
    M = weighted_shape_gram(L, shear_parameter(L, EI, kGA), m, m_r2)
    return K, M


def coupling_gram(
    L: ArrayLike, Phi_a: ArrayLike, Phi_b: ArrayLike, weight: ArrayLike
) -> np.ndarray:
    """Consistent matrix of a distributed spring (per length ``weight``) between two coincident beam
    elements a and b: ∫ weight (N_w,a q_a − N_w,b q_b)² dx → ``(n_el, 8, 8)`` for [q_a; q_b].

    Each beam keeps its own interpolation (its own Φ), so the relative displacement is interpolated
    consistently with both elements (docs/fe_model.md, Shells, interfaces and joints, consistent interface matrices)."""
    L, Phi_a, Phi_b, weight = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (L, Phi_a, Phi_b, weight))
    )
    Na = rt_shape_w(GAUSS6_XI[:, None], L[None, :], Phi_a[None, :])
    Nb = rt_shape_w(GAUSS6_XI[:, None], L[None, :], Phi_b[None, :])
    B = np.concatenate([Na, -Nb], axis=-1)  # (6, n_el, 8)
    return np.einsum("g,gei,gej->eij", GAUSS6_W, B, B) * (weight * L)[:, None, None]


def locate_on_beam(x_nodes: np.ndarray, x: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For points ``x`` on a line of beam nodes: element index, local ξ ∈ [0, 1] and element length."""
    x_nodes = np.asarray(x_nodes, dtype=float)
    x = np.asarray(x, dtype=float)
    e = np.clip(np.searchsorted(x_nodes, x, side="right") - 1, 0, x_nodes.size - 2)
    L = x_nodes[e + 1] - x_nodes[e]
    xi = np.clip((x - x_nodes[e]) / L, 0.0, 1.0)
    return e, xi, L


def rail_point_weights(
    x_nodes: np.ndarray, x: ArrayLike, EI: float, kappa_GA: float
) -> tuple[np.ndarray, np.ndarray]:
    """Interpolation of the rail deflection at points ``x`` (docs/modal.md, Rayleigh–Timoshenko rail element; docs/dynamics.md, Model: G = N_w φ).

    Returns ``(nodes, N)``: ``nodes`` (…, 2) the two node indices of the element containing each
    point and ``N`` (…, 4) the weights on (w_i, θ_i, w_j, θ_j).  The same weights distribute a
    point force to nodal forces and moments."""
    e, xi, L = locate_on_beam(x_nodes, x)
    N = rt_shape_w(xi, L, shear_parameter(L, EI, kappa_GA))
    return np.stack([e, e + 1], axis=-1), N
