"""Mirror symmetries of the 3D track model and its parity subspaces.

Why: the track is symmetric about its centre line (y → −y) and, with the shell zone centred, about
its mid-length (x → L − x).  A reflection acts on the DOFs as a signed permutation P (P eᵢ = sᵢ e_πᵢ),
and PᵀKP = K, PᵀMP = M, PᵀCP = C.  The commuting reflections g₁, g₂ generate a group of 2ᵏ
elements with 2ᵏ characters (parities) χ; the projectors Π_χ = 2⁻ᵏ Σ_g χ(g) P_g split ℝⁿ into
orthogonal subspaces that K, M and C leave invariant (Schur's lemma; e.g. Zienkiewicz & Taylor,
*The Finite Element Method*, Vol. 1, "symmetry and repeatability").  In the orthonormal basis V_χ of
each subspace, ``K_χ = V_χᵀ K V_χ`` is a sparse model of about n/2ᵏ DOFs with about m/2ᵏ of the
modes, and the modes of different parities are exactly M-, K- and C-orthogonal.

Reflections act on vectors and pseudovectors differently: under a reflection R a displacement maps
to R u and a rotation vector to det(R) R θ.  So with y → −y: (u, v, w) → (u, −v, w) and
(θx, θy, θz) → (−θx, θy, −θz); with x → −x: (−u, v, w) and (θx, −θy, −θz).  The rail's θ has the
sign of dw/dx (even under y → −y, odd under x → −x).

The candidate maps come from node coordinates (:func:`track3d_reflections`) and are used only after
:func:`is_symmetry_of` has checked K, M and C (``slabtrack.modal.symmetric``): a mesh or a layout
that is not symmetric (an odd number of beam panels on one side, say) just loses that reflection.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from slabtrack.fe.model import Track3DParts

#: Sign of each DOF type under the two reflections (module doc).
SHELL_SIGNS = {"y": (1, -1, 1, -1, 1), "x": (-1, 1, 1, 1, -1)}  # (u, v, w, θx, θy)
BEAM_SIGNS = {"y": (1, -1, 1, -1, 1, -1), "x": (-1, 1, 1, 1, -1, -1)}  # (u, v, w, φx, θy, θz)
RAIL_SIGNS = {"y": (1, 1), "x": (1, -1)}  # (w, θ = dw/dx)


@dataclass(frozen=True)
class SignedPermutation:
    """P eᵢ = ``sign[i]`` e_{``perm[i]``} on the reduced DOFs (an involution for a reflection)."""

    name: str
    perm: np.ndarray
    sign: np.ndarray

    def matrix(self) -> sp.csr_matrix:
        n = self.perm.size
        return sp.csr_matrix((self.sign.astype(float), (self.perm, np.arange(n))), shape=(n, n))

    def compose(self, other: SignedPermutation) -> SignedPermutation:
        """self ∘ other: eᵢ → other.sign[i] · self.sign[other.perm[i]] e_{self.perm[other.perm[i]]}."""
        return SignedPermutation(f"{self.name}{other.name}", self.perm[other.perm],
                                 other.sign * self.sign[other.perm])


def is_symmetry_of(P: SignedPermutation, A: sp.spmatrix, rtol: float = 1e-9) -> bool:
    """``max |PᵀAP − A| ≤ rtol · max |A|`` (round-off of mirrored element geometry is ≈ 1e-15)."""
    A = sp.coo_matrix(A)
    if A.nnz == 0:
        return True
    # (PᵀAP)_{ij} = s_i s_j A_{π_i π_j}: move every entry instead of two sparse products (≈ 6× faster
    # at the reference mesh, where this runs on every modal_basis call, cache hits included)
    inv = np.empty_like(P.perm)
    inv[P.perm] = np.arange(P.perm.size)
    sign = P.sign.astype(float)
    moved = sp.csr_matrix((A.data * sign[inv[A.row]] * sign[inv[A.col]], (inv[A.row], inv[A.col])), shape=A.shape)
    d = moved - A.tocsr()
    d.eliminate_zeros()
    return bool(d.nnz == 0 or abs(d.data).max() <= rtol * np.abs(A.data).max())


def _match(keys: np.ndarray, mirrored: np.ndarray, scale: float) -> np.ndarray | None:
    """Index j of the row of ``keys`` equal to each row of ``mirrored`` (to 1e-7 · scale), or None
    if a row has no match or two rows of ``keys`` coincide (the key would not identify them)."""
    tol = 1e-7 * scale
    tree = cKDTree(keys)
    if keys.shape[0] > 1 and np.any(tree.query(keys, k=2)[0][:, 1] <= tol):
        return None
    dist, j = tree.query(mirrored, k=1)
    if np.any(dist > tol):
        return None
    return np.asarray(j, dtype=np.int64)


def _node_panel(n_nodes: int, elements: np.ndarray, panel_id: np.ndarray) -> np.ndarray:
    """Panel index of each node (−1: roadbed), from the elements that use it."""
    out = np.full(n_nodes, -2, dtype=np.int64)
    out[elements.ravel()] = np.repeat(panel_id, elements.shape[1])
    return out


def track3d_reflections(parts: Track3DParts | None, n_dofs: int) -> list[SignedPermutation]:
    """Candidate reflections (y → −y, then x → L − x) of a ``fe.track3d`` model as signed
    permutations of its reduced DOFs; a reflection whose nodes or retained DOFs do not map onto
    each other is left out.  Not yet checked against the matrices (:func:`is_symmetry_of`)."""
    if not isinstance(parts, Track3DParts):
        return []
    lay = parts.layout
    L = float(lay.length)
    n_panels = int(lay.n_panels)
    retained = np.asarray(parts.dofs.retained)
    n_full = int(parts.dofs.n_full_dofs)
    red = parts.dofs.reduced_index()
    scale = max(L, 1.0)
    rails = parts.rails
    out = []
    for axis in ("y", "x"):
        full_perm = -np.ones(n_full, dtype=np.int64)
        full_sign = np.zeros(n_full)
        ok = True
        # rails: nodes (rail, x)
        rd = np.asarray(rails.node_dofs)  # (2, n_rn, 2)
        xr = np.asarray(rails.x)
        ry = np.asarray(rails.y)
        if axis == "y":
            ok &= bool(np.isclose(ry[0], -ry[1], atol=1e-9 * scale))
            partner = rd[::-1]
        else:
            j = _match(xr[:, None], L - xr[:, None], scale)
            ok &= j is not None
            partner = rd[:, j] if j is not None else rd
        full_perm[rd] = partner
        full_sign[rd] = np.broadcast_to(RAIL_SIGNS[axis], rd.shape)
        groups = [(parts.beams, BEAM_SIGNS[axis])]
        if parts.shell is not None:
            groups.append((parts.shell, SHELL_SIGNS[axis]))
        for part, signs in groups:
            nodes = np.asarray(part.nodes, dtype=float)
            if nodes.shape[0] == 0:
                continue
            nd = np.asarray(part.node_dofs)
            pid = _node_panel(nodes.shape[0], np.asarray(part.elements), np.asarray(part.panel_id))
            mirrored = nodes.copy()
            mpid = pid.copy()
            if axis == "y":
                mirrored[:, 1] *= -1
            else:
                mirrored[:, 0] = L - mirrored[:, 0]
                mpid = np.where(pid >= 0, n_panels - 1 - pid, pid)
            j = _match(np.column_stack([nodes, pid]), np.column_stack([mirrored, mpid]), scale)
            if j is None:
                ok = False
                break
            full_perm[nd] = nd[j]
            full_sign[nd] = np.broadcast_to(signs, nd.shape)
        if not ok or np.any(full_perm < 0):
            continue
        perm = red[full_perm[retained]]
        if np.any(perm < 0):
            continue  # a retained DOF mirrors onto a constrained one
        out.append(SignedPermutation(axis, perm, full_sign[retained].astype(np.int8)))
    return out


@dataclass(frozen=True)
class ParityClass:
    """One parity subspace: ``basis`` (n × n_χ, orthonormal columns, sparse), ``parity`` (the sign of
    each generator), ``dof_x`` (n_χ,) the smallest x of each basis vector's DOFs (substructuring)."""

    name: str
    parity: tuple[int, ...]
    basis: sp.csc_matrix
    dof_x: np.ndarray

    @property
    def n_dofs(self) -> int:
        return int(self.basis.shape[1])


def parity_classes(generators: list[SignedPermutation], dof_x: np.ndarray) -> list[ParityClass]:
    """The 2ᵏ parity subspaces of the group generated by k commuting reflections (module doc).

    Basis vector of the orbit of DOF i (its smallest DOF number is the representative):
    Π_χ eᵢ / ‖Π_χ eᵢ‖, left out where it vanishes (a DOF on a mirror plane that is odd under it
    has no even part).  The columns of all classes together form an orthogonal matrix."""
    n = dof_x.size
    ident = SignedPermutation("", np.arange(n), np.ones(n, dtype=np.int8))
    elements: list[tuple[tuple[int, ...], SignedPermutation]] = [((), ident)]
    for g in generators:
        elements = [(e + (0,), p) for e, p in elements] + [(e + (1,), g.compose(p)) for e, p in elements]
    orbit_min = np.min(np.stack([p.perm for _e, p in elements]), axis=0)
    rep = orbit_min == np.arange(n)
    orbit_x = np.min(np.stack([dof_x[p.perm] for _e, p in elements]), axis=0)
    cols = np.arange(n)
    out = []
    for parity in product((1, -1), repeat=len(generators)):
        rows, data = [], []
        for e, p in elements:
            chi = np.prod([s if k else 1 for s, k in zip(parity, e, strict=True)])
            rows.append(p.perm)
            data.append(chi * p.sign.astype(float))
        W = sp.csc_matrix((np.concatenate(data), (np.concatenate(rows), np.tile(cols, len(elements)))),
                          shape=(n, n))
        W.sum_duplicates()
        norm = np.sqrt(np.asarray(W.multiply(W).sum(axis=0)).ravel())
        keep = np.flatnonzero(rep & (norm > 0.5))  # entries are integers: a norm is 0 or ≥ 1
        V = (W[:, keep] @ sp.diags(1.0 / norm[keep])).tocsc()
        V.eliminate_zeros()
        name = "".join(f"{g.name}{'+' if s > 0 else '-'}" for g, s in zip(generators, parity, strict=True))
        out.append(ParityClass(name, tuple(parity), V, orbit_x[keep]))
    return out
