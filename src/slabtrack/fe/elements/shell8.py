"""8-node serendipity flat shell (S8R-equivalent, docs/fe_model.md, Shells, interfaces and joints; paper Section 3).

A flat shell in the x–y plane is the superposition of
* a plane-stress membrane (u, v):  N = D_m ε,  D_m = E t/(1−ν²) [[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]],
* a Reissner–Mindlin plate (w, θx, θy):  M = D_b κ with D_b = D_m t²/12, and transverse shear
  Q = D_s γ with D_s = κ_s G t, κ_s = 5/6,
both integrated with 2 × 2 Gauss points (reduced integration, the behaviour of Abaqus S8R for a flat
slab).  The mass is consistent (3 × 3 Gauss, exact on parallelograms) with ρt on the translations and
the rotary inertia ρt³/12 on the rotations.

Kinematics and signs (global frame x along the track, y lateral, z **downward**, right-handed;
rotations are right-handed about the axes):
    u(z) = u + z θy,   v(z) = v − z θx,   w(z) = w,   z measured downward from the mid-surface;
    ε_m = [u,x;  v,y;  u,y + v,x],   κ = [θy,x;  −θx,y;  θy,y − θx,x],   γ = [w,x + θy;  w,y − θx].
Hence M_xx > 0 (sagging) puts the bottom face (z = +t/2) in tension; face stresses are
σ = N/t + z·12M/t³, i.e. N/t + 6M/t² at the bottom and N/t − 6M/t² at the top.

Five DOFs per node, node-major element vectors: (u, v, w, θx, θy) × 8 nodes = 40.  There is no
drilling DOF (the in-plane rotation of a flat shell is carried by u, v), so no drilling stabilisation
is needed.  Node order (VTK_QUADRATIC_QUAD): corners (−1,−1), (1,−1), (1,1), (−1,1), then the mid-side
nodes of edges 0–1, 1–2, 2–3, 3–0.

All functions are vectorised over elements (einsum); none loops over elements or nodes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

#: Bumped whenever the element formulation changes; part of the modal-cache key.
SHELL8_ELEMENT_VERSION = 1

#: DOF names per node, in element-vector order.
NODE_DOFS = ("u", "v", "w", "theta_x", "theta_y")
N_NODE_DOFS = 5
#: Stress-resultant components returned by the recovery, per unit width (N/m, N·m/m, N/m).
RESULTANTS = ("Nxx", "Nyy", "Nxy", "Mxx", "Myy", "Mxy", "Qx", "Qy")

NODE_XI = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [0, -1], [1, 0], [0, 1], [-1, 0]], dtype=float)

#: Local indices (into the 40-vector) of the membrane (u, v) and plate (w, θx, θy) DOFs.
MEMBRANE_DOFS = (np.arange(8)[:, None] * 5 + np.array([0, 1])[None, :]).ravel()
PLATE_DOFS = (np.arange(8)[:, None] * 5 + np.array([2, 3, 4])[None, :]).ravel()

_A = 1.0 / np.sqrt(3.0)
#: 2 × 2 Gauss points ordered like the corners, so that extrapolation maps point g to corner g.
GAUSS2_XI = np.array([[-_A, -_A], [_A, -_A], [_A, _A], [-_A, _A]])
GAUSS2_W = np.ones(4)
_g3, _w3 = np.polynomial.legendre.leggauss(3)
GAUSS3_XI = np.stack(np.meshgrid(_g3, _g3, indexing="ij"), axis=-1).reshape(-1, 2)
GAUSS3_W = np.outer(_w3, _w3).ravel()


def shape_functions(xi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Serendipity N (…, 8) and dN/dξ (…, 8, 2) at natural points ``xi`` (…, 2)."""
    xi = np.asarray(xi, dtype=float)
    s = xi[..., 0][..., None]
    t = xi[..., 1][..., None]
    si, ti = NODE_XI[:, 0], NODE_XI[:, 1]
    N = np.empty(xi.shape[:-1] + (8,))
    dN = np.empty(xi.shape[:-1] + (8, 2))
    c = slice(0, 4)
    sc, tc = si[c], ti[c]
    N[..., c] = 0.25 * (1 + s * sc) * (1 + t * tc) * (s * sc + t * tc - 1)
    dN[..., c, 0] = 0.25 * sc * (1 + t * tc) * (2 * s * sc + t * tc)
    dN[..., c, 1] = 0.25 * tc * (1 + s * sc) * (s * sc + 2 * t * tc)
    e = np.array([4, 6])  # mid-sides with ξ_i = 0
    N[..., e] = 0.5 * (1 - s**2) * (1 + t * ti[e])
    dN[..., e, 0] = -s * (1 + t * ti[e])
    dN[..., e, 1] = 0.5 * (1 - s**2) * ti[e]
    f = np.array([5, 7])  # mid-sides with η_i = 0
    N[..., f] = 0.5 * (1 + s * si[f]) * (1 - t**2)
    dN[..., f, 0] = 0.5 * si[f] * (1 - t**2)
    dN[..., f, 1] = -t * (1 + s * si[f])
    return N, dN


def _geometry(xy: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N (p, 8), physical gradients dN/dx (e, p, 8, 2) and det J (e, p) at natural points ``pts``."""
    N, dN = shape_functions(pts)
    J = np.einsum("pna,enb->epab", dN, xy)  # J[a, b] = ∂x_b/∂ξ_a
    detJ = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    if np.any(detJ <= 0):
        raise ValueError("shell element with non-positive Jacobian (node order or distortion)")
    Jinv = np.linalg.inv(J)
    dNdx = np.einsum("epab,pnb->epna", Jinv, dN)
    return N, dNdx, detJ


def _membrane_B(dNdx: np.ndarray) -> np.ndarray:
    """(e, p, 3, 16) for node-major (u, v)."""
    e, p = dNdx.shape[:2]
    B = np.zeros((e, p, 3, 8, 2))
    B[:, :, 0, :, 0] = dNdx[..., 0]
    B[:, :, 1, :, 1] = dNdx[..., 1]
    B[:, :, 2, :, 0] = dNdx[..., 1]
    B[:, :, 2, :, 1] = dNdx[..., 0]
    return B.reshape(e, p, 3, 16)


def _bending_B(dNdx: np.ndarray) -> np.ndarray:
    """Curvatures (e, p, 3, 24) for node-major (w, θx, θy): κ = [θy,x; −θx,y; θy,y − θx,x]."""
    e, p = dNdx.shape[:2]
    B = np.zeros((e, p, 3, 8, 3))
    B[:, :, 0, :, 2] = dNdx[..., 0]
    B[:, :, 1, :, 1] = -dNdx[..., 1]
    B[:, :, 2, :, 2] = dNdx[..., 1]
    B[:, :, 2, :, 1] = -dNdx[..., 0]
    return B.reshape(e, p, 3, 24)


def _shear_B(N: np.ndarray, dNdx: np.ndarray) -> np.ndarray:
    """Shear strains (e, p, 2, 24) for node-major (w, θx, θy): γ = [w,x + θy; w,y − θx]."""
    e, p = dNdx.shape[:2]
    B = np.zeros((e, p, 2, 8, 3))
    B[:, :, 0, :, 0] = dNdx[..., 0]
    B[:, :, 0, :, 2] = N[None]
    B[:, :, 1, :, 0] = dNdx[..., 1]
    B[:, :, 1, :, 1] = -N[None]
    return B.reshape(e, p, 2, 24)


def _elastic(t: np.ndarray, E: np.ndarray, nu: np.ndarray, shear_factor: float):
    c = E * t / (1 - nu**2)
    Dm = np.zeros(t.shape + (3, 3))
    Dm[:, 0, 0] = Dm[:, 1, 1] = c
    Dm[:, 0, 1] = Dm[:, 1, 0] = c * nu
    Dm[:, 2, 2] = c * (1 - nu) / 2
    Db = Dm * (t**2 / 12.0)[:, None, None]
    G = E / (2 * (1 + nu))
    Ds = np.zeros(t.shape + (2, 2))
    Ds[:, 0, 0] = Ds[:, 1, 1] = shear_factor * G * t
    return Dm, Db, Ds


def orthotropic_bending(D11: ArrayLike, D22: ArrayLike, nu: ArrayLike) -> np.ndarray:
    """Orthotropic plate bending matrix (n, 3, 3) relating (M_xx, M_yy, M_xy) to the curvatures of
    ``_bending_B`` (κ_xy the engineering twist), from the two principal rigidities (N·m) by Huber's
    rule for the coupling and twisting terms (Huber 1923; Timoshenko & Woinowsky-Krieger, *Theory of
    Plates and Shells*, §86, for reinforced-concrete slabs): D12 = ν√(D11 D22),
    D66 = (1 − ν)/2 · √(D11 D22).  D11 = D22 = D gives the isotropic plate, D·[[1, ν, 0], [ν, 1, 0],
    [0, 0, (1 − ν)/2]], exactly; a panel cracked in one direction keeps the geometric mean for twist."""
    D11, D22, nu = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in (D11, D22, nu)))
    g = np.sqrt(D11 * D22)
    Db = np.zeros(D11.shape + (3, 3))
    Db[..., 0, 0] = D11
    Db[..., 1, 1] = D22
    Db[..., 0, 1] = Db[..., 1, 0] = nu * g
    Db[..., 2, 2] = 0.5 * (1 - nu) * g
    return Db


def _bending_override(Db: np.ndarray, bending: ArrayLike | None) -> np.ndarray:
    if bending is None:
        return Db
    B = np.asarray(bending, dtype=float)
    if B.shape[-2:] != (3, 3):
        raise ValueError(f"bending matrices must be (n_el, 3, 3), got {B.shape}")
    return np.broadcast_to(B, Db.shape).copy()


def stacked_elements(xy: ArrayLike, *props: ArrayLike) -> tuple[np.ndarray, ...]:
    """Node coordinates as (n_el, 8, 2) (one element may be given as (8, 2)) and each per-element
    property broadcast to (n_el,) — the input check shared by the shell and interface elements."""
    xy = np.asarray(xy, dtype=float)
    if xy.ndim == 2:
        xy = xy[None]
    if xy.shape[1:] != (8, 2):
        raise ValueError(f"shell node coordinates must be (n_el, 8, 2), got {xy.shape}")
    n = xy.shape[0]
    out = [np.broadcast_to(np.asarray(p, dtype=float), (n,)).copy() for p in props]
    return (xy, *out)


@dataclass(frozen=True)
class Shell8Matrices:
    """Block form of the element matrices (flat shell: membrane and plate are uncoupled).

    ``K_membrane`` (n_el, 16, 16) on ``MEMBRANE_DOFS``; ``K_plate`` (n_el, 24, 24) on ``PLATE_DOFS``;
    ``mass_gram`` (n_el, 8, 8) = ∫ NᵀN dA, so that the mass of u, v, w is ρt·gram and of θx, θy
    ρt³/12·gram (``rho_t`` and ``rho_t3`` hold those factors per element)."""

    K_membrane: np.ndarray
    K_plate: np.ndarray
    mass_gram: np.ndarray
    rho_t: np.ndarray
    rho_t3: np.ndarray

    def full(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense (n_el, 40, 40) stiffness and mass in node-major (u, v, w, θx, θy) order."""
        n = self.K_plate.shape[0]
        K = np.zeros((n, 40, 40))
        K[:, MEMBRANE_DOFS[:, None], MEMBRANE_DOFS[None, :]] = self.K_membrane
        K[:, PLATE_DOFS[:, None], PLATE_DOFS[None, :]] = self.K_plate
        M = np.zeros((n, 40, 40))
        for comp, fac in ((0, self.rho_t), (1, self.rho_t), (2, self.rho_t), (3, self.rho_t3), (4, self.rho_t3)):
            idx = np.arange(8) * 5 + comp
            M[:, idx[:, None], idx[None, :]] = self.mass_gram * fac[:, None, None]
        return K, M


def shell8_matrices(
    xy: ArrayLike, t: ArrayLike, E: ArrayLike, nu: ArrayLike, rho: ArrayLike, *, shear_factor: float = 5.0 / 6.0,
    bending: ArrayLike | None = None,
) -> Shell8Matrices:
    """Stiffness (2 × 2 reduced integration) and consistent mass (3 × 3) of all elements at once.

    ``xy`` (n_el, 8, 2) node coordinates in the node order of the module docstring; ``t``, ``E``,
    ``nu``, ``rho`` scalars or (n_el,).  ``bending`` (n_el, 3, 3) or (3, 3), N·m: a plate bending
    matrix replacing the isotropic E t³/(12(1 − ν²))·[…] (an orthotropic plate, :func:`orthotropic_bending`);
    membrane and transverse shear stay isotropic.  docs/fe_model.md, Shells, interfaces and joints."""
    xy, t, E, nu, rho = stacked_elements(xy, t, E, nu, rho)
    Dm, Db, Ds = _elastic(t, E, nu, shear_factor)
    Db = _bending_override(Db, bending)
    N2, dNdx2, det2 = _geometry(xy, GAUSS2_XI)
    wdet = det2 * GAUSS2_W[None]
    Bm = _membrane_B(dNdx2)
    Bb = _bending_B(dNdx2)
    Bs = _shear_B(N2, dNdx2)
    Km = np.einsum("ep,epki,ekl,eplj->eij", wdet, Bm, Dm, Bm, optimize=True)
    Kp = np.einsum("ep,epki,ekl,eplj->eij", wdet, Bb, Db, Bb, optimize=True)
    Kp += np.einsum("ep,epki,ekl,eplj->eij", wdet, Bs, Ds, Bs, optimize=True)
    N3, _, det3 = _geometry(xy, GAUSS3_XI)
    gram = np.einsum("ep,pi,pj->eij", det3 * GAUSS3_W[None], N3, N3)
    return Shell8Matrices(Km, Kp, gram, rho * t, rho * t**3 / 12.0)


def gauss3_points(xy: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 3 × 3 Gauss points of the consistent (mass, layer) integration: positions (n_el, 9, 2) in
    m, shape functions N (9, 8) and integration weights w·det J (n_el, 9) in m², so that
    ∫ f NᵀN dA = Σ_p weight f(p) N_pᵀN_p (the interface matrices of a varying modulus)."""
    (xy,) = stacked_elements(xy)
    N3, _, det3 = _geometry(xy, GAUSS3_XI)
    return np.einsum("pi,eia->epa", N3, xy), N3, det3 * GAUSS3_W[None]


def initial_curvature_load(
    xy: ArrayLike, t: ArrayLike, E: ArrayLike, nu: ArrayLike, kappa0: ArrayLike, *, bending: ArrayLike | None = None,
) -> np.ndarray:
    """Nodal loads (n_el, 24) on ``PLATE_DOFS`` of an imposed (stress-free) curvature κ₀ = (κ_xx, κ_yy,
    κ_xy) in the convention of the curvatures (κ_xx = θy,x; M = D (κ − κ₀), sagging positive): the
    initial-strain load ∫ B_bᵀ D_b κ₀ dA with the 2 × 2 rule of the stiffness, so that a free plate
    takes κ = κ₀ exactly with zero moments.  A linear temperature drop ΔT = T_top − T_bottom over the
    depth gives κ₀ = −α ΔT/t in x and y (z downward)."""
    xy, t, E, nu = stacked_elements(xy, t, E, nu)
    _, Db, _ = _elastic(t, E, nu, 5.0 / 6.0)
    Db = _bending_override(Db, bending)
    k0 = np.broadcast_to(np.asarray(kappa0, dtype=float), (xy.shape[0], 3))
    _, dNdx2, det2 = _geometry(xy, GAUSS2_XI)
    Bb = _bending_B(dNdx2)
    return np.einsum("ep,epki,ekl,el->ei", det2 * GAUSS2_W[None], Bb, Db, k0, optimize=True)


def initial_curvature_moments(t: ArrayLike, E: ArrayLike, nu: ArrayLike, kappa0: ArrayLike,
                              *, bending: ArrayLike | None = None) -> np.ndarray:
    """D_b κ₀ (n, 3), N·m/m: what the resultant operator's D_b κ must be reduced by, M = D_b (κ − κ₀)."""
    t, E, nu = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in (t, E, nu)))
    _, Db, _ = _elastic(t, E, nu, 5.0 / 6.0)
    Db = _bending_override(Db, bending)
    return np.einsum("ekl,el->ek", Db, np.broadcast_to(np.asarray(kappa0, dtype=float), (t.size, 3)))


@dataclass(frozen=True)
class Shell8Terms:
    """The stiffness of :func:`shell8_matrices` split by its dependence on E and t (n_el stacked):
    K_membrane = E t ``membrane``, K_plate = E t³ ``bending`` + E t ``shear``; the mass is ρt·``gram`` on
    u, v, w and ρt³/12·``gram`` on θx, θy (``membrane`` on ``MEMBRANE_DOFS``, the others on ``PLATE_DOFS``)."""

    membrane: np.ndarray
    bending: np.ndarray
    shear: np.ndarray
    gram: np.ndarray


def shell8_terms(xy: ArrayLike, nu: ArrayLike, *, shear_factor: float = 5.0 / 6.0) -> Shell8Terms:
    """The E- and t-free factors of the element matrices (the affine terms of a thickness or modulus
    change, docs/modal.md "Parameter dependence of the operators").

    D_m = E t D̂, D_b = E t³ D̂/12 and D_s = E t κ_s/(2(1+ν)) I are exactly linear in E t and E t³,
    so the element integrals with D̂ (the moduli of E = t = 1, formed here exactly) are the terms.
    ``xy`` (n_el, 8, 2), ``nu`` scalar or (n_el,)."""
    xy, nu = stacked_elements(xy, nu)
    one = np.ones_like(nu)
    Dm, Db, Ds = _elastic(one, one, nu, shear_factor)
    N2, dNdx2, det2 = _geometry(xy, GAUSS2_XI)
    wdet = det2 * GAUSS2_W[None]
    Bm, Bb, Bs = _membrane_B(dNdx2), _bending_B(dNdx2), _shear_B(N2, dNdx2)
    form = "ep,epki,ekl,eplj->eij"
    N3, _, det3 = _geometry(xy, GAUSS3_XI)
    return Shell8Terms(
        membrane=np.einsum(form, wdet, Bm, Dm, Bm, optimize=True),
        bending=np.einsum(form, wdet, Bb, Db, Bb, optimize=True),
        shear=np.einsum(form, wdet, Bs, Ds, Bs, optimize=True),
        gram=np.einsum("ep,pi,pj->eij", det3 * GAUSS3_W[None], N3, N3),
    )


def shell8_load_gram(xy: ArrayLike) -> np.ndarray:
    """∫ N dA per node (n_el, 8): the consistent nodal weights of a uniform pressure (corner weights
    are negative for the serendipity element — which is why springs must never be lumped with them)."""
    (xy,) = stacked_elements(xy)
    N3, _, det3 = _geometry(xy, GAUSS3_XI)
    return np.einsum("ep,pi->ei", det3 * GAUSS3_W[None], N3)


# ----------------------------------------------------------------------------------------------------
# stress-resultant recovery
# ----------------------------------------------------------------------------------------------------

def _extrapolation_matrix() -> np.ndarray:
    """(8 nodes, 4 Gauss points): bilinear extrapolation of 2 × 2 Gauss values to the nodes."""
    r = NODE_XI * np.sqrt(3.0)  # node coordinates in the Gauss-point frame
    gp = np.sign(GAUSS2_XI)
    return 0.25 * (1 + r[:, None, 0] * gp[None, :, 0]) * (1 + r[:, None, 1] * gp[None, :, 1])


EXTRAPOLATION = _extrapolation_matrix()


def resultant_operator(
    xy: ArrayLike, t: ArrayLike, E: ArrayLike, nu: ArrayLike, *, at: str = "nodes",
    shear_factor: float = 5.0 / 6.0, bending: ArrayLike | None = None,
) -> np.ndarray:
    """Linear map from element displacement vectors to stress resultants, (n_el, n_pts, 8, 40).

    Rows are ``RESULTANTS`` = (Nxx, Nyy, Nxy, Mxx, Myy, Mxy, Qx, Qy) per unit width; columns the
    element DOFs in node-major (u, v, w, θx, θy) order.  ``at="gauss"``: the 4 reduced-integration
    points (the superconvergent sampling points of S8R, ordered like the corners); ``at="nodes"``:
    bilinear extrapolation of the Gauss values to the 8 nodes (mid-side = mean of its corners).
    ``bending``: the plate bending matrix of :func:`shell8_matrices` (None: isotropic)."""
    xy, t, E, nu = stacked_elements(xy, t, E, nu)
    Dm, Db, Ds = _elastic(t, E, nu, shear_factor)
    Db = _bending_override(Db, bending)
    N2, dNdx2, _ = _geometry(xy, GAUSS2_XI)
    n = xy.shape[0]
    S = np.zeros((n, 4, 8, 40))
    S[:, :, 0:3, MEMBRANE_DOFS] = np.einsum("ekl,eplj->epkj", Dm, _membrane_B(dNdx2))
    S[:, :, 3:6, PLATE_DOFS] = np.einsum("ekl,eplj->epkj", Db, _bending_B(dNdx2))
    S[:, :, 6:8, PLATE_DOFS] = np.einsum("ekl,eplj->epkj", Ds, _shear_B(N2, dNdx2))
    if at == "gauss":
        return S
    if at == "nodes":
        return np.einsum("ng,egkj->enkj", EXTRAPOLATION, S)
    raise ValueError(f"at must be 'gauss' or 'nodes', got {at!r}")


def element_vectors(q_full: ArrayLike, element_dofs: ArrayLike) -> np.ndarray:
    """Gather element displacement vectors from full-DOF vectors.

    ``q_full`` (n_full,) or (n_full, n_modes); ``element_dofs`` (n_el, 40) → (n_el, 40[, n_modes]).
    A negative DOF number (none in the 3D track) reads as zero."""
    q = np.asarray(q_full)
    dofs = np.asarray(element_dofs, dtype=np.int64)
    out = q[np.maximum(dofs, 0)]
    if np.any(dofs < 0):
        out = np.where((dofs < 0).reshape(dofs.shape + (1,) * (q.ndim - 1)), 0.0, out)
    return out


def recover_resultants(operator: np.ndarray, ue: ArrayLike) -> np.ndarray:
    """Stress resultants for one or many displacement states at once.

    ``operator`` from :func:`resultant_operator` (n_el, n_pts, 8, 40); ``ue`` (n_el, 40) → (n_el, n_pts, 8)
    or (n_el, 40, n_modes) → (n_el, n_pts, 8, n_modes) (e.g. all mode shapes, for modal superposition
    of the resultants).  Complex ``ue`` (complex modes) is supported."""
    ue = np.asarray(ue)
    if ue.ndim == 2:
        return np.einsum("epkj,ej->epk", operator, ue, optimize=True)
    return np.einsum("epkj,ejm->epkm", operator, ue, optimize=True)


def average_to_nodes(values: ArrayLike, connectivity: ArrayLike, n_nodes: int) -> np.ndarray:
    """Average element-node values (n_el, 8, …) over the elements sharing each node → (n_nodes, …).

    Use it per part (panel or roadbed): averaging across a panel joint or a change of thickness
    would smear a real jump."""
    v = np.asarray(values)
    conn = np.asarray(connectivity, dtype=np.int64).ravel()
    flat = v.reshape((conn.size,) + v.shape[2:])
    out = np.zeros((n_nodes,) + v.shape[2:], dtype=v.dtype)
    np.add.at(out, conn, flat)
    count = np.bincount(conn, minlength=n_nodes).astype(float)
    count[count == 0] = 1.0
    return out / count.reshape((-1,) + (1,) * (v.ndim - 2))


# ----------------------------------------------------------------------------------------------------
# points on elements
# ----------------------------------------------------------------------------------------------------

def natural_coordinates(xy: ArrayLike, points: ArrayLike, *, iterations: int = 8) -> np.ndarray:
    """Natural coordinates (…, 2) of physical ``points`` (…, 2) in elements ``xy`` (…, 8, 2).

    Vectorised Newton iteration on x(ξ) = N(ξ)·x_e (exact in one step on parallelograms)."""
    xy = np.asarray(xy, dtype=float)
    p = np.asarray(points, dtype=float)
    xi = np.zeros(p.shape)
    for _ in range(iterations):
        N, dN = shape_functions(xi)
        x = np.einsum("...n,...nb->...b", N, xy)
        J = np.einsum("...na,...nb->...ba", dN, xy)  # J[b, a] = ∂x_b/∂ξ_a
        xi = xi + np.linalg.solve(J, (p - x)[..., None])[..., 0]
    return xi


def point_weights(xy: ArrayLike, points: ArrayLike) -> np.ndarray:
    """Shape-function weights (…, 8) of physical ``points`` inside elements ``xy`` (…, 8, 2):
    the field at the point is Σ N_i q_i, and a point force P gives nodal forces P N_i."""
    return shape_functions(natural_coordinates(xy, points))[0]
