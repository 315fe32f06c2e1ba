"""Complex modes of the non-proportionally damped track (spec dynamic_model.md §3; paper Eq. 6).

The damping matrix is projected on the M-orthonormal real basis Φ (``RealModes``):
``q = Φ x``, ``ẍ + C_r ẋ + Ω² x = Φᵀ f`` with ``C_r = Φᵀ C Φ``.  The reduced first-order problem
with ``A_t = [[C_r, I], [I, 0]]`` and ``B_t = [[Ω², 0], [0, −I]]`` (the symmetric form of spec §3)
is solved through its state matrix ``[[0, I], [−Ω², −C_r]]``; each eigenvector ``ψ = [x; λx]`` is
normalised with the plain transpose, ``ψᵀ A_t ψ = xᵀC_r x + 2λ xᵀx = 1`` (a_r = 1, complex square
root).  Then ``η̇_r = λ_r η_r + φ_rᵀ f`` with ``φ_r = Φ x_r`` (= Φ Z[:, r]).

Kept: |λ|/2π < f_max.  One eigenvalue of each conjugate pair (Im λ > 0) is stored with weight 2,
real (over-damped) eigenvalues with weight 1 (``slabtrack.modal.basis``).  When the real basis is
complete (the dense path), the result is the exact complex modal decomposition of the full model.

Static correction [assumption, default off]: residual flexibility of the dropped modes at chosen
DOFs, ``R = K⁻¹ − (−Σ_kept φφᵀ/λ)`` (both members of each pair), spec §3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.errors import NumericalCheckError
from slabtrack.modal.real import RealModes


@dataclass(frozen=True)
class ComplexModes:
    lam: np.ndarray  # (n_modes,) Im ≥ 0, sorted by |λ|
    weight: np.ndarray  # (n_modes,) 2 pair, 1 real
    Z: np.ndarray  # (n_real, n_modes) complex, φ_r = Φ Z[:, r]
    n_all: int  # eigenvalues of the reduced problem (2 n_real)
    n_below: int  # eigenvalues (both members of pairs) with |λ|/2π < f_max


def project_damping(Phi: np.ndarray, C: sp.spmatrix) -> np.ndarray:
    """``ΦᵀCΦ`` using only the DOFs where C has entries (C acts on the resilient layers only)."""
    C = sp.csr_matrix(C)
    rows = np.flatnonzero(np.diff(C.indptr))
    if rows.size == 0:
        return np.zeros((Phi.shape[1], Phi.shape[1]))
    Cs = C[rows][:, rows]
    P = Phi[rows]
    Cr = P.T @ (Cs @ P)
    return 0.5 * (Cr + Cr.T)


def complex_modes(real: RealModes, C: sp.spmatrix, f_max_hz: float, *, imag_tol: float = 1e-9) -> ComplexModes:
    """Complex eigen-solution of the damped track projected on ``real`` (spec §3)."""
    m = real.n_modes
    if m == 0:
        return ComplexModes(np.zeros(0, complex), np.zeros(0), np.zeros((0, 0), complex), 0, 0)
    Cr = project_damping(real.Phi, C)
    S = np.zeros((2 * m, 2 * m))
    S[:m, m:] = np.eye(m)
    S[m:, :m] = -np.diag(real.omega2)
    S[m:, m:] = -Cr
    lam, V = la.eig(S, overwrite_a=True, check_finite=False)
    w_cut = 2 * np.pi * float(f_max_hz)
    below = np.abs(lam) < w_cut
    n_below = int(np.count_nonzero(below))
    is_real = np.abs(lam.imag) <= imag_tol * np.maximum(np.abs(lam), 1.0)
    keep = below & ((lam.imag > 0) & ~is_real | is_real)
    lam = lam[keep]
    X = V[:m, keep]
    lam = np.where(is_real[keep], lam.real + 0j, lam)
    # Over-damped: make the vector real before normalising (a real mode has a real shape).
    if np.any(is_real[keep]):
        rk = np.flatnonzero(is_real[keep])
        for_real = X[:, rk]
        idx = np.argmax(np.abs(for_real), axis=0)
        phase = for_real[idx, np.arange(rk.size)] / np.abs(for_real[idx, np.arange(rk.size)])
        X[:, rk] = (for_real / phase).real
    a = np.einsum("ir,ij,jr->r", X, Cr, X) + 2 * lam * np.einsum("ir,ir->r", X, X)
    if np.any(np.abs(a) < 1e-300):
        raise NumericalCheckError("complex-mode normalisation", "ψᵀA_tψ vanishes (defective eigenvalue)")
    Z = X / np.sqrt(a)
    weight = np.where(is_real[keep], 1.0, 2.0)
    order = np.lexsort((lam.imag, np.abs(lam)))
    return ComplexModes(lam[order], weight[order], np.ascontiguousarray(Z[:, order]), 2 * m, n_below)


def static_modal_flexibility(phi: np.ndarray, lam: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Static limit of the modal receptance, −Σ φφᵀ/λ over both members of each pair (real)."""
    pair = weight == 2
    # The conjugate member adds the complex conjugate, so a pair contributes 2 Re(...).
    Fp = -np.einsum("ir,jr,r->ij", phi[:, pair], phi[:, pair], 1.0 / lam[pair])
    Fr = -np.einsum("ir,jr,r->ij", phi[:, ~pair], phi[:, ~pair], 1.0 / lam[~pair])
    return 2.0 * Fp.real + Fr.real


def static_flexibility(K: sp.spmatrix, dofs: np.ndarray, block: int = 256) -> np.ndarray:
    """Columns of K⁻¹ at ``dofs``, restricted to ``dofs`` (one factorisation, block solves)."""
    dofs = np.asarray(dofs, dtype=np.int64)
    n = K.shape[0]
    lu = sla.splu(sp.csc_matrix(K), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    out = np.empty((dofs.size, dofs.size))
    for s in range(0, dofs.size, block):
        cols = dofs[s : s + block]
        B = np.zeros((n, cols.size))
        B[cols, np.arange(cols.size)] = 1.0
        out[:, s : s + block] = lu.solve(B)[dofs]
    return 0.5 * (out + out.T)


def residual_flexibility(
    K: sp.spmatrix, dofs: np.ndarray, phi_at_dofs: np.ndarray, lam: np.ndarray, weight: np.ndarray
) -> np.ndarray:
    """Static correction for the truncated modes at ``dofs`` (spec §3): K⁻¹ − (−Σ_kept φφᵀ/λ)."""
    return static_flexibility(K, dofs) - static_modal_flexibility(phi_at_dofs, lam, weight)
