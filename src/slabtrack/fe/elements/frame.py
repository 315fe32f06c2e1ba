"""3D beams along x for panel and roadbed in the outer thirds, and their distributed springs
(docs/fe_model.md, Shells, interfaces and joints: "panel and roadbed as beams on the track centre line, with a torsion DOF").

Two-node element, 12 DOFs node-major (u, v, w, φx, θy, θz) in the global frame (x along the beam,
z downward, right-handed rotations — the same as the shells, so that the rigid-section MPC (docs/fe_model.md,
Constraints) reads w_k = w_b + y_k φx, u_k = u_b + z_k θy − y_k θz, v_k = v_b − z_k φx).

* Axial (u) and torsion (φx, Saint-Venant GJ): linear interpolation, consistent mass ρA, ρI_p.
* Vertical bending (w, θy) and lateral bending (v, θz): the Rayleigh–Timoshenko element of
  ``fe.elements.beam`` (interdependent interpolation, exact static stiffness, consistent mass with
  rotary inertia).  Its rotation has the sign of the slope: dw/dx ≈ −θy and dv/dx ≈ θz.
* Distributed springs (slab mat between two coincident beams, Winkler foundation under one) over a
  width b on a rigid cross-section: the relative displacement at lateral position y is
  d(y) = d0 + y·d1, so ∫ d(y)ᵀ diag(k) d(y) dy = b·d0ᵀkd0 + (b³/12)·d1ᵀkd1, integrated along x with
  6-point Gauss on the beams' own shape functions (consistent).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from slabtrack.fe.elements.beam import (
    GAUSS6_W,
    GAUSS6_XI,
    rayleigh_timoshenko_matrices,
    rt_shape_psi,
    rt_shape_w,
    shear_parameter,
)

FRAME_ELEMENT_VERSION = 1
NODE_DOFS = ("u", "v", "w", "phi_x", "theta_y", "theta_z")
_U, _V, _W, _PX, _TY, _TZ = range(6)


@dataclass(frozen=True)
class RectSection:
    """Rigidities and inertias of a solid rectangular section b (lateral) × t (vertical)."""

    EA: float
    EI_y: float  # vertical bending (about y)
    EI_z: float  # lateral bending (about z)
    GJ: float
    kGA: float
    rhoA: float
    rhoI_y: float
    rhoI_z: float
    rhoI_p: float


def rect_section(b: float, t: float, E: float, nu: float, rho: float, shear_factor: float = 5.0 / 6.0) -> RectSection:
    """Section of a b × t slab strip.  Torsion constant J = a c³ [1/3 − 0.21 (c/a)(1 − (c/a)⁴/12)],
    a = max(b, t), c = min(b, t) (Roark, solid rectangle)."""
    a, c = max(b, t), min(b, t)
    J = a * c**3 * (1.0 / 3.0 - 0.21 * (c / a) * (1.0 - (c / a) ** 4 / 12.0))
    A = b * t
    Iy = b * t**3 / 12.0
    Iz = t * b**3 / 12.0
    G = E / (2.0 * (1.0 + nu))
    return RectSection(E * A, E * Iy, E * Iz, G * J, shear_factor * G * A, rho * A, rho * Iy, rho * Iz, rho * (Iy + Iz))


# element-local index maps into the 12-vector
_W_PLANE = np.array([_W, _TY, 6 + _W, 6 + _TY])
_W_SIGN = np.array([1.0, -1.0, 1.0, -1.0])  # θ_RT = dw/dx = −θy
_V_PLANE = np.array([_V, _TZ, 6 + _V, 6 + _TZ])
_AX = np.array([_U, 6 + _U])
_TOR = np.array([_PX, 6 + _PX])


def frame_matrices(L: ArrayLike, sec: RectSection) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass (n_el, 12, 12) of 3D beams of lengths ``L`` (n_el,)."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    n = L.size
    K = np.zeros((n, 12, 12))
    M = np.zeros((n, 12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    lin_mass = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    K[:, _AX[:, None], _AX[None, :]] = (sec.EA / L)[:, None, None] * bar
    M[:, _AX[:, None], _AX[None, :]] = (sec.rhoA * L)[:, None, None] * lin_mass
    K[:, _TOR[:, None], _TOR[None, :]] = (sec.GJ / L)[:, None, None] * bar
    M[:, _TOR[:, None], _TOR[None, :]] = (sec.rhoI_p * L)[:, None, None] * lin_mass
    Kw, Mw = rayleigh_timoshenko_matrices(L, sec.EI_y, sec.kGA, sec.rhoA, sec.rhoI_y)
    S = np.outer(_W_SIGN, _W_SIGN)
    K[:, _W_PLANE[:, None], _W_PLANE[None, :]] = Kw * S
    M[:, _W_PLANE[:, None], _W_PLANE[None, :]] = Mw * S
    Kv, Mv = rayleigh_timoshenko_matrices(L, sec.EI_z, sec.kGA, sec.rhoA, sec.rhoI_z)
    K[:, _V_PLANE[:, None], _V_PLANE[None, :]] = Kv
    M[:, _V_PLANE[:, None], _V_PLANE[None, :]] = Mv
    return K, M


def frame_interpolation(xi: ArrayLike, L: ArrayLike, sec: RectSection) -> np.ndarray:
    """Displacement components (u, v, w, φx, θy, θz) on the axis at ξ ∈ [0, 1]: (…, 6, 12)."""
    xi, L = np.broadcast_arrays(np.asarray(xi, dtype=float), np.asarray(L, dtype=float))
    out = np.zeros(xi.shape + (6, 12))
    lin = np.stack([1.0 - xi, xi], axis=-1)
    out[..., _U, _AX] = lin
    out[..., _PX, _TOR] = lin
    Phi_w = shear_parameter(L, sec.EI_y, sec.kGA)
    out[..., _W, _W_PLANE] = rt_shape_w(xi, L, Phi_w) * _W_SIGN
    out[..., _TY, _W_PLANE] = -rt_shape_psi(xi, L, Phi_w) * _W_SIGN
    Phi_v = shear_parameter(L, sec.EI_z, sec.kGA)
    out[..., _V, _V_PLANE] = rt_shape_w(xi, L, Phi_v)
    out[..., _TZ, _V_PLANE] = rt_shape_psi(xi, L, Phi_v)
    return out


def _face_rows(N: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-section rows at height z (downward) below the axis: d0 (…, 3, 12) and d1 (…, 3, 12)
    with the point displacement (u, v, w) at lateral y equal to d0 + y·d1."""
    d0 = np.stack([N[..., _U, :] + z * N[..., _TY, :], N[..., _V, :] - z * N[..., _PX, :], N[..., _W, :]], axis=-2)
    zero = np.zeros_like(N[..., _U, :])
    d1 = np.stack([-N[..., _TZ, :], zero, N[..., _PX, :]], axis=-2)
    return d0, d1


def beam_layer_matrices(
    L: ArrayLike, width: float, k_xyz: tuple[float, float, float], upper: tuple[RectSection, float],
    lower: tuple[RectSection, float] | None = None,
) -> np.ndarray:
    """Distributed springs of modulus ``k_xyz`` (per area) over a strip of ``width``.

    ``upper = (section, t)``: the beam above the layer (its bottom face at z = +t/2);
    ``lower = (section, t)``: the beam below (its top face at z = −t/2), or None for a foundation on
    rigid ground.  Returns (n_el, 24, 24) on [upper 12 | lower 12], or (n_el, 12, 12) without lower."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    xi = GAUSS6_XI[:, None]
    sec_a, t_a = upper
    Na = frame_interpolation(xi, L[None, :], sec_a)  # (6 gp, n_el, 6, 12)
    a0, a1 = _face_rows(Na, 0.5 * t_a)
    if lower is not None:
        sec_b, t_b = lower
        Nb = frame_interpolation(xi, L[None, :], sec_b)
        b0, b1 = _face_rows(Nb, -0.5 * t_b)
        d0 = np.concatenate([a0, -b0], axis=-1)
        d1 = np.concatenate([a1, -b1], axis=-1)
    else:
        d0, d1 = a0, a1
    k = np.asarray(k_xyz, dtype=float)
    out = width * np.einsum("g,geci,c,gecj->eij", GAUSS6_W, d0, k, d0, optimize=True)
    out += width**3 / 12.0 * np.einsum("g,geci,c,gecj->eij", GAUSS6_W, d1, k, d1, optimize=True)
    return out * L[:, None, None]


def beam_foundation_matrices(L: ArrayLike, sec: RectSection, moments: tuple[ArrayLike, ArrayLike, ArrayLike]) -> np.ndarray:
    """Vertical foundation of a varying modulus under a beam on a rigid section (``beam_layer_matrices``
    without a lower beam, k_x = k_y = 0): ∫∫ k(x, y) (N_w + y N_φ)ᵀ(N_w + y N_φ) dy dx, the point
    deflection at lateral y being w + y φx.  ``moments`` = (∫k dy, ∫k y dy, ∫k y² dy), each (n_el, 6)
    at the 6 Gauss points ``GAUSS6_XI`` of each element (N/m², N/m, N).  Uniform k over a width b
    (b·k, 0, b³k/12) gives ``beam_layer_matrices`` to round-off.  Returns (n_el, 12, 12)."""
    L = np.atleast_1d(np.asarray(L, dtype=float))
    N = frame_interpolation(GAUSS6_XI[:, None], L[None, :], sec)  # (6 gp, n_el, 6, 12)
    nw, nf = N[..., _W, :], N[..., _PX, :]
    k0, k1, k2 = (np.asarray(m, dtype=float).T for m in moments)  # (6, n_el)
    out = np.einsum("g,ge,gei,gej->eij", GAUSS6_W, k0, nw, nw, optimize=True)
    cross = np.einsum("g,ge,gei,gej->eij", GAUSS6_W, k1, nw, nf, optimize=True)
    out += cross + cross.transpose(0, 2, 1)
    out += np.einsum("g,ge,gei,gej->eij", GAUSS6_W, k2, nf, nf, optimize=True)
    return out * L[:, None, None]


def rigid_point_rows(dx: ArrayLike, dy: ArrayLike, dz: float = 0.0) -> np.ndarray:
    """Rows (n, 3, 6) giving the displacement (u, v, w) of points rigidly attached to a beam node at
    offsets (dx, dy, dz) from it, in terms of the node's (u, v, w, φx, θy, θz): small rotations,
    d = u_node + θ × r."""
    dx = np.atleast_1d(np.asarray(dx, dtype=float))
    dy = np.broadcast_to(np.asarray(dy, dtype=float), dx.shape)
    dz = np.broadcast_to(np.asarray(dz, dtype=float), dx.shape)
    R = np.zeros(dx.shape + (3, 6))
    R[..., 0, _U] = 1.0
    R[..., 1, _V] = 1.0
    R[..., 2, _W] = 1.0
    # θ × r with θ = (φx, θy, θz), r = (dx, dy, dz)
    R[..., 0, _TY] = dz
    R[..., 0, _TZ] = -dy
    R[..., 1, _TZ] = dx
    R[..., 1, _PX] = -dz
    R[..., 2, _PX] = dy
    R[..., 2, _TY] = -dx
    return R
