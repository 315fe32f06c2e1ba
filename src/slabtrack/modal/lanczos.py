"""Shift-invert Lanczos kernels of the spectrum slicing in :func:`slabtrack.modal.real.sliced_modes`:
the block Lanczos with full M-reorthogonalisation and multi-RHS solves (default), the ARPACK variant,
and the Cholesky QR in the M inner product that both the block Lanczos and the slice-to-slice
M-orthogonalisation use (docs/modal.md, Real modes)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.errors import NumericalCheckError
from slabtrack.modal.factor import ShiftFactor

#: Block size of the shift-invert block Lanczos (multi-RHS solves per step).
LANCZOS_BLOCK = 32


def arpack_slice(K, M, fac: ShiftFactor, sigma: float, upper: float, k: int, tol: float, first: bool):
    """ARPACK (implicitly restarted Lanczos) k nearest eigenvalues of σ; k grows until the trusted
    interval (σ − r, σ + r) reaches ``upper``."""
    n = K.shape[0]
    ε = 1e-9
    op = fac.operator()
    for _attempt in range(6):
        ncv = int(min(n - 1, max(2 * k + 1, k + 64)))
        w, V = sla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=op, tol=tol, ncv=ncv)
        order = np.argsort(w)
        w, V = w[order], V[:, order]
        r = float(np.max(np.abs(w - sigma)))
        lo, hi = sigma - r * (1 - ε), sigma + r * (1 - ε)
        if k >= n - 2:
            lo, hi = -np.inf, np.inf
        if lo <= upper or first:
            return w, V, lo, hi
        k = int(min(n - 2, math.ceil(1.5 * k) + 10))
    raise NumericalCheckError("spectrum slicing", f"slice at σ = {sigma:.6g} did not reach the previous one")


def m_orthonormalise(W: np.ndarray, M: Any, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Cholesky QR in the M inner product (twice); returns (Q, R) with W = Q R, QᵀMQ = I."""
    R_total = np.eye(W.shape[1])
    for _ in range(2):
        G = W.T @ (M @ W)
        G = 0.5 * (G + G.T)
        try:
            R = la.cholesky(G, lower=False)
        except la.LinAlgError:
            # (Near) rank deficiency: keep the well-conditioned directions, refill with random ones.
            e, U = la.eigh(G)
            bad = e <= 1e-12 * max(e.max(), 1e-300)
            e[bad] = 1.0
            W = (W @ U) / np.sqrt(e)
            W[:, bad] = rng.standard_normal((W.shape[0], int(bad.sum())))
            R = np.eye(W.shape[1])
            continue
        W = la.solve_triangular(R, W.T, trans="T", lower=False).T
        R_total = R @ R_total
    return W, R_total


def block_lanczos(
    K: sp.spmatrix | None, M: Any, fac: Any, sigma: float, need_below: int, reach: float | None,
    k_hint: int, tol: float, block: int | None = None, seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Shift-invert block Lanczos for the eigenvalues of K φ = λ M φ nearest σ, with full
    reorthogonalisation in the M inner product and multi-RHS solves (BLAS-3 in the factorisation).

    Operator (K − σM)⁻¹M (M-self-adjoint); Ritz values θ give λ = σ + 1/θ, residual ‖B s_last‖.
    Runs until (i) ``need_below`` converged eigenvalues lie in (σ − reach, σ) — the exact number from
    the inertia count —, and (ii) the trusted radius r (the nearest distance from σ at which an
    unconverged Ritz value's eigenvalue can lie, every converged one inside it) is ≥ ``reach`` (first
    slice: ≥ ``k_hint`` converged).
    Returns (λ, Φ, r): the converged eigenpairs within r of σ, ascending; r is bounded by the residual
    intervals of the unconverged Ritz values, so no eigenvalue they stand for lies within r (an eigenvalue
    that no Ritz value approximates is caught by the caller's Sturm count).  Only ``M @ X``,
    ``M.shape`` and ``fac.solve`` are used (K is not needed: the operator is (K − σM)⁻¹M)."""
    n = M.shape[0]
    rng = np.random.default_rng(seed)
    target = max(k_hint, need_below + 10)
    if block is None:
        # Small slices converge in fewer solves with a narrower block (higher Krylov degree per solve).
        block = int(np.clip(target // 10, 8, LANCZOS_BLOCK))
    b = int(min(block, max(1, n // 4)))
    max_dim = int(min(n - b, max(3 * target + 4 * b, 8 * b)))
    first_check = int(min(max_dim, target))
    V = np.empty((n, max_dim + b))
    Q, _ = m_orthonormalise(rng.standard_normal((n, b)), M, rng)
    V[:, :b] = Q
    T = np.zeros((max_dim + b, max_dim + b))
    dim = b  # columns of V
    last_check = 0
    grown = 0
    while True:
        Qj = V[:, dim - b : dim]
        W = fac.solve(M @ Qj)
        Vd = V[:, :dim]
        H = Vd.T @ (M @ W)
        W -= Vd @ H
        H2 = Vd.T @ (M @ W)  # second Gram–Schmidt pass (full reorthogonalisation)
        W -= Vd @ H2
        H += H2
        T[:dim, dim - b : dim] = H
        T[dim - b : dim, :dim] = H.T
        Qn, B = m_orthonormalise(W, M, rng)
        k_dim = dim  # Ritz space: V[:, :k_dim] whose images are known
        check = k_dim >= first_check and (k_dim - last_check >= 4 * b or k_dim + b > max_dim)
        if check or k_dim + b > max_dim:
            last_check = k_dim
            Tk = 0.5 * (T[:k_dim, :k_dim] + T[:k_dim, :k_dim].T)
            theta, S = la.eigh(Tk)
            res = np.linalg.norm(B @ S[k_dim - b : k_dim], axis=0)
            with np.errstate(divide="ignore"):
                lam = sigma + 1.0 / theta
            conv = res <= tol * np.abs(theta) * 10 + 1e-14 * np.abs(theta).max()
            dist = np.abs(lam - sigma)
            # trusted radius: no eigenvalue not yet converged lies closer to σ.  An unconverged Ritz value θ
            # has an eigenvalue of the operator within its residual (|θ* − θ| ≤ ‖B s‖, the operator being
            # M-self-adjoint), possibly *nearer* σ than its own 1/|θ|: that eigenvalue lies at least
            # 1/(|θ| + ‖B s‖) from σ.  (Bounding by 1/|θ| alone lost a mode at a slice boundary: the next
            # slice found it just below the trusted bound, 3·10⁻⁹ relative, and left it out.)
            unconv_reach = 1.0 / (np.abs(theta[~conv]) + res[~conv])
            r = float(np.min(unconv_reach)) if np.any(~conv) else np.inf
            inside = conv & (dist < r)
            lower = sigma - reach if reach is not None else -np.inf
            n_below = int(np.count_nonzero(inside & (lam < sigma) & (lam > lower)))
            # The exact count below σ and the reach to the previous slice must hold (first slice:
            # k_hint converged modes).
            ok = n_below >= need_below and (reach is None and inside.sum() >= min(k_hint, n) or
                                            reach is not None and r >= reach)
            full = k_dim + b > max_dim
            if ok or full and (grown >= 3 or max_dim >= n - b):
                sel = np.flatnonzero(inside)
                order = sel[np.argsort(lam[sel])]
                Phi = V[:, :k_dim] @ S[:, order]
                # not ok: the caller's Sturm check reports the shortfall
                return lam[order], Phi, r * (1 - 1e-9) if np.isfinite(r) else float(np.max(dist[inside], initial=0.0))
            if full:
                # Krylov space full (rare: slices are sized from the density): grow it and go on,
                # keeping the basis built so far.
                grown += 1
                max_dim = int(min(n - b, 1.6 * max_dim))
                V2 = np.empty((n, max_dim + b))
                V2[:, :dim] = V[:, :dim]
                T2 = np.zeros((max_dim + b, max_dim + b))
                T2[:dim, :dim] = T[:dim, :dim]
                V, T = V2, T2
                del V2, T2
        V[:, dim : dim + b] = Qn
        T[dim : dim + b, dim - b : dim] = B
        T[dim - b : dim, dim : dim + b] = B.T
        dim += b
