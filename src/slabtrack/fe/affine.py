"""The 3D track's operators as explicit functions of the design parameters
μ = (t1, t2, E_panel, k_f, E_roadbed) (docs/modal.md "Parameter dependence of the operators").

    K(μ) = Σ_q θ_q(μ) K_q + K_R(μ),   C(μ) = Σ_q θ_q(μ) C_q + C_R(μ),   M(μ) = Σ_q θ_q(μ) M_q + M_R(μ)

* θ_q are monomials of μ (:attr:`AffineTerm.powers`) and K_q, C_q, M_q parameter-free sparse
  matrices, exact where the element is polynomial in μ (``fe.affine_parts``): the shells (E t,
  E t³; mass t, t³), the slab mat between the shells (1, t1, t2, t1², t2², t1 t2), the Winkler
  foundation under the roadbed shell (k_f), rails and pads (constant).  Damping is stiffness
  proportional per part (concrete β K, the layers' c/k K), so each C_q has the θ_q of its K_q.
* The remainder K_R, C_R, M_R is what is not polynomial: the outer-zone beams, whose vertical
  Timoshenko factor 1/(1 + Φ), Φ ∝ t²/L², is rational in t (and with it the beams' slab mat and
  foundation).  It is re-assembled exactly at μ on its few DOFs (:class:`fe.affine_parts.BeamRemainder`).

Nothing is interpolated, so the stated bound of :meth:`AffineOperators.assemble` against a direct
``build_track3d`` of the changed design is round-off: ‖A(μ) − A_direct(μ)‖_F ≤ 10⁻¹² ‖A_direct(μ)‖_F
for A = K, C, M.  The operators hold for the uncracked panel (no ``panel_E``/``panel_t`` overrides)
with everything else of the configuration fixed (geometry, mesh, layers' moduli, densities).

:meth:`AffineOperators.project` forms the reduced terms Vᵀ K_q V once (the building block of a
reduced basis); :meth:`ReducedOperators.assemble` is then the online sum, with the remainder
projected through the rows of V on its DOFs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError, require_positive
from slabtrack.fe.affine_parts import (
    BeamRemainder,
    Powers,
    add_constant_terms,
    add_shell_terms,
    beam_remainder,
    model_sink,
)
from slabtrack.fe.model import Track3DParts, TrackModel
from slabtrack.fe.track3d_inputs import track_properties

#: The parameters in the order of :attr:`AffineTerm.powers`.
PARAMETERS = ("t1", "t2", "E_panel", "k_f", "E_roadbed")
#: The stated bound of :meth:`AffineOperators.assemble` (relative, Frobenius norm; round-off only).
ASSEMBLY_BOUND = 1e-12


@dataclass(frozen=True)
class TrackParameters:
    """μ: panel and roadbed thickness ``t1``, ``t2`` (m), panel modulus ``E_panel`` (Pa), bed modulus
    ``k_f`` (N/m³), roadbed modulus ``E_roadbed`` (Pa)."""

    t1: float
    t2: float
    E_panel: float
    k_f: float
    E_roadbed: float

    def __post_init__(self) -> None:
        for name in PARAMETERS:
            require_positive(name, getattr(self, name))

    @classmethod
    def of_config(cls, config: SlabtrackConfig) -> TrackParameters:
        """μ of a configuration (the panel class's E_cm, ``track.roadbed_E`` or the material's E)."""
        p = track_properties(config, None, None)
        return cls(p.t_p, p.t_r, p.E_p, float(config.track.foundation.stiffness), p.E_r)

    def values(self) -> tuple[float, ...]:
        return tuple(float(getattr(self, n)) for n in PARAMETERS)


@dataclass(frozen=True)
class AffineTerm:
    """θ_q(μ) = Π μ_i^powers_i times parameter-free K, C, M (reduced numbering; sparse or dense)."""

    powers: Powers
    K: sp.csr_matrix | np.ndarray
    C: sp.csr_matrix | np.ndarray
    M: sp.csr_matrix | np.ndarray

    @property
    def name(self) -> str:
        """The monomial, e.g. ``t1^3·E_panel`` (``1`` for the constant term)."""
        f = [n if k == 1 else f"{n}^{k}" for n, k in zip(PARAMETERS, self.powers, strict=True) if k]
        return "·".join(f) or "1"

    def theta(self, mu: TrackParameters) -> float:
        return float(np.prod([v**k for v, k in zip(mu.values(), self.powers, strict=True)]))


def _project(A: sp.spmatrix | np.ndarray, V: np.ndarray | sp.spmatrix) -> np.ndarray | sp.csr_matrix:
    """Vᵀ A V; an empty term (no entries) stays empty without the products."""
    if sp.issparse(A) and A.nnz == 0:
        r = V.shape[1]
        return sp.csr_matrix((r, r)) if sp.issparse(V) else np.zeros((r, r))
    P = V.T @ (A @ V)
    return sp.csr_matrix(P) if sp.issparse(P) else np.asarray(P)


class SparseSum:
    """Σ_q θ_q A_q of sparse A_q on their union pattern, formed once: the sum is then one pass over
    each term's entries into a preallocated CSR (no CSR additions, no re-sorting)."""

    def __init__(self, mats: list[sp.spmatrix]):
        mats = [sp.csr_matrix(a) for a in mats]
        for a in mats:
            a.sum_duplicates()
        shape = mats[0].shape
        ones = [sp.csr_matrix((np.ones(a.nnz), a.indices, a.indptr), shape=shape) for a in mats]
        union = sum(ones[1:], ones[0]).tocsr()
        union.sort_indices()
        self.indptr, self.indices, self.shape = union.indptr, union.indices, shape
        key_u = self._keys(union)
        idx = np.int32 if union.nnz < 2**31 else np.int64
        self.positions = [np.searchsorted(key_u, self._keys(a)).astype(idx) for a in mats]
        self.values = [a.data for a in mats]

    @staticmethod
    def _keys(a: sp.csr_matrix) -> np.ndarray:
        rows = np.repeat(np.arange(a.shape[0], dtype=np.int64), np.diff(a.indptr))
        return rows * a.shape[1] + a.indices

    def __call__(self, theta: list[float]) -> sp.csr_matrix:
        data = np.zeros(self.indices.size)
        for th, pos, val in zip(theta, self.positions, self.values, strict=True):
            data[pos] += th * val  # positions are unique within a term (duplicates summed)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)


def _sum_terms(terms: tuple[AffineTerm, ...], sums: dict[str, SparseSum] | None, mu: TrackParameters) -> list:
    theta = [t.theta(mu) for t in terms]
    if sums is not None:
        return [sums[a](theta) for a in "KCM"]
    return [sum(th * getattr(t, a) for th, t in zip(theta, terms, strict=True)) for a in "KCM"]


def _sparse_sums(terms: tuple[AffineTerm, ...]) -> dict[str, SparseSum] | None:
    if not terms or not sp.issparse(terms[0].K):
        return None
    return {a: SparseSum([getattr(t, a) for t in terms]) for a in "KCM"}


@dataclass(frozen=True)
class ReducedOperators:
    """Vᵀ A_q V of every term (r × r, dense or sparse as V) and the remainder through
    ``V_remainder`` = V[remainder.dofs]."""

    terms: tuple[AffineTerm, ...]
    remainder: BeamRemainder
    V_remainder: np.ndarray | sp.csr_matrix

    @cached_property
    def _sums(self) -> dict[str, SparseSum] | None:
        return _sparse_sums(self.terms)

    def project(self, W: np.ndarray) -> ReducedOperators:
        """The terms projected further on W (r × s): Wᵀ A_q W — equal to projecting the model's terms
        on V W, at the cost of the r-dimensional terms (e.g. a parity class's sparse terms on a class
        space)."""
        W = np.asarray(W, dtype=float)
        red = tuple(AffineTerm(t.powers, *(_project(getattr(t, a), W) for a in "KCM")) for t in self.terms)
        return ReducedOperators(red, self.remainder, np.asarray(self.V_remainder @ W))

    def assemble(self, mu: TrackParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reduced (K, C, M) (r × r) at μ (sparse CSR where the projection was sparse)."""
        out = _sum_terms(self.terms, self._sums, mu)
        if self.remainder.dofs.size:
            W = self.V_remainder
            for i, R in enumerate(self.remainder.assemble(*mu.values())):
                out[i] = out[i] + W.T @ (R @ W)
        return tuple(sp.csr_matrix(a) if sp.issparse(a) else np.asarray(a) for a in out)


@dataclass(frozen=True)
class AffineOperators:
    """The affine decomposition of one 3D track model (module docstring); ``reference`` is the μ of
    the configuration it was built from, ``n_dofs`` the reduced size."""

    terms: tuple[AffineTerm, ...]
    remainder: BeamRemainder
    reference: TrackParameters
    n_dofs: int

    @cached_property
    def _sums(self) -> dict[str, SparseSum] | None:
        return _sparse_sums(self.terms)

    def assemble(self, mu: TrackParameters) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """(K, C, M) at μ in the model's reduced numbering, within :data:`ASSEMBLY_BOUND` of a direct build."""
        out = _sum_terms(self.terms, self._sums, mu)
        if self.remainder.dofs.size:
            P = self._remainder_map()
            for i, R in enumerate(self.remainder.assemble(*mu.values())):
                out[i] = out[i] + P @ R @ P.T
        return tuple(sp.csr_matrix(a) for a in out)

    def _remainder_map(self) -> sp.csr_matrix:
        d = self.remainder.dofs
        return sp.csr_matrix((np.ones(d.size), (d, np.arange(d.size))), shape=(self.n_dofs, d.size))

    def project(self, V: np.ndarray | sp.spmatrix) -> ReducedOperators:
        """The reduced terms Vᵀ K_q V, Vᵀ C_q V, Vᵀ M_q V for a basis V (n_dofs × r): dense for a dense
        V, sparse for a sparse one (a parity-class subspace: the class model's own terms)."""
        V = sp.csr_matrix(V) if sp.issparse(V) else np.asarray(V, dtype=float)
        if V.ndim != 2 or V.shape[0] != self.n_dofs:
            raise ValueError(f"V must be ({self.n_dofs}, r), got {V.shape}")
        red = tuple(AffineTerm(t.powers, *(_project(getattr(t, a), V) for a in "KCM")) for t in self.terms)
        return ReducedOperators(red, self.remainder, V[self.remainder.dofs])


def affine_operators(model: TrackModel, config: SlabtrackConfig) -> AffineOperators:
    """The affine decomposition of ``model``, the ``build_track3d(config)`` of the 3D track
    (docs/modal.md "Parameter dependence of the operators").

    Parameters
    ----------
    model : TrackModel
        The 3D model built from ``config`` without panel overrides (its numbering and wiring are used).
    config : SlabtrackConfig
        Its configuration (the fixed data: geometry, mesh, layers, densities, damping).

    Returns
    -------
    AffineOperators
        Terms per monomial of μ (SI) and the exact beam-zone remainder."""
    if not isinstance(model.parts, Track3DParts):
        raise SlabtrackInputError("model", "the affine operators need the 3D track model")
    if model.inputs.get("panel", {}).get("overrides", {}) not in ({}, {"E": None, "t": None}):
        raise SlabtrackInputError("model", "the affine operators hold for the uncracked panel (no panel_E/panel_t)")
    if not config.track.foundation.uniform_bed:  # one k_f term holds for a uniform bed only
        raise SlabtrackInputError("track.foundation", "the affine operators hold for a uniform bed (no zones, "
                                  "map, field or voids)")
    p = track_properties(config, None, None)
    sink = model_sink(model)
    add_constant_terms(sink, model, p, config)
    add_shell_terms(sink, model, p, config)
    terms = tuple(AffineTerm(pw, *mats) for pw, mats in sorted(sink.matrices().items()))
    return AffineOperators(terms, beam_remainder(model, p, config), TrackParameters.of_config(config), model.n_dofs)
