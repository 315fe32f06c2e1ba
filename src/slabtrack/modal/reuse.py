"""Basis reuse between neighbouring designs (``modal.reuse = "auto"``), with a certificate.

Why: a design study re-analyses tracks that differ only a little (t1 ± 1 cm, t2 ± 2 cm, another
concrete class or bed modulus): the same mesh, the same DOF numbering, slightly different K and M.
The cached neighbour's real modes span a subspace that is already close to the new one, so the new
basis is built by Rayleigh–Ritz on it, enriched with one block of shift-invert residual vectors,
instead of a fresh component-mode synthesis.

Per parity class (the seeds are stored per class, float32, next to the cached basis):

1. V = [Φ_seed, (K − σM)⁻¹ R] with R the residuals K φ − θ M φ of the seed's Ritz vectors on the
   new pencil (the ``enrich`` worst below the frequency of interest), σ = λ_check = (2π fmax)²;
2. Rayleigh–Ritz of (K, M) on span(V): M-orthonormal Ritz vectors, upper bounds of the eigenvalues;
3. **certificate**: the factorisation of K − σM (the same one) gives the Sturm count ν(λ_check);
   at least ν Ritz values must lie below λ_check·(1 + ``check_tolerance``)² (none missed, as the
   CMS check), and the Jacobi-scaled residual of every Ritz vector below λ_check must be at most
   ``residual_tol`` (the fresh CMS bases of the reference track reach ≈ 10⁻²; see docs/modal.md).

If the certificate fails, the caller solves the class afresh.  The nearest seed is the cached basis
with the same mesh and options (a layout signature) whose diagonals of K and M are closest to the
new ones (relative 2-norm distance).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.modal.factor import ShiftFactor
from slabtrack.modal.real import RealModes, check_m_orthonormal

INDEX_NAME = "reuse-index.jsonl"


def layout_signature(n_dofs: int, dof_x: np.ndarray | None, extra: Any) -> str:
    """Hash of the DOF count, the x of every DOF and ``extra`` (options, kept DOFs, …): two bases with
    the same signature have the same mesh and DOF numbering and the same options.  (Not the sparsity
    pattern: entries that cancel to zero differ between designs.)"""
    h = hashlib.blake2b(digest_size=16)
    h.update(np.int64(n_dofs).tobytes())
    if dof_x is not None:
        h.update(np.round(np.asarray(dof_x, dtype=float), 9).tobytes())
    h.update(json.dumps(extra, sort_keys=True, default=str).encode())
    return h.hexdigest()


def diagonals(K: sp.spmatrix, M: sp.spmatrix) -> np.ndarray:
    return np.stack([np.asarray(K.diagonal(), dtype=float), np.asarray(M.diagonal(), dtype=float)])


def seed_file(cache_dir: Path, key: str, cls: str) -> Path:
    return Path(cache_dir) / f"modal-{key}.seed-{cls}.npy"


def record_seed(cache_dir: Path, key: str, signature: str, diag: np.ndarray, classes: list[str]) -> None:
    """Add a stored basis to the reuse index (its seed files are already in the cache)."""
    cache_dir = Path(cache_dir)
    np.save(cache_dir / f"modal-{key}.diag.npy", diag)
    line = json.dumps({"key": key, "layout": signature, "classes": classes, "time": time.time()})
    with open(cache_dir / INDEX_NAME, "a") as fh:
        fh.write(line + "\n")


def nearest_seed(cache_dir: Path, signature: str, diag: np.ndarray, exclude: str) -> dict[str, Any] | None:
    """The indexed basis with this layout whose K, M diagonals are nearest, with all its seed files
    present; None if there is none."""
    index = Path(cache_dir) / INDEX_NAME
    if not index.is_file():
        return None
    best = None
    for line in index.read_text().splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if rec.get("layout") != signature or rec.get("key") == exclude:
            continue
        if not all(seed_file(cache_dir, rec["key"], c).is_file() for c in rec["classes"]):
            continue
        try:
            d = np.load(Path(cache_dir) / f"modal-{rec['key']}.diag.npy")
        except (OSError, ValueError):
            continue
        if d.shape != diag.shape:
            continue
        dist = float(sum(np.linalg.norm(d[i] - diag[i]) / max(np.linalg.norm(diag[i]), 1e-300) for i in range(2)))
        if best is None or dist < best["distance"]:
            best = rec | {"distance": dist}
    return best


def jacobi_residuals(K: sp.spmatrix, M: sp.spmatrix, Phi: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """‖D(Kφ − λMφ)‖/‖DKφ‖ per column, D = diag(K)^(-1/2) (the scaling of the CMS residual check)."""
    D = 1.0 / np.sqrt(np.maximum(np.abs(K.diagonal()), 1e-300))[:, None]
    KP = D * (K @ Phi)
    R = KP - D * (M @ Phi) * lam
    return np.linalg.norm(R, axis=0) / np.maximum(np.linalg.norm(KP, axis=0), 1e-300)


def rayleigh_ritz(K: sp.spmatrix, M: sp.spmatrix, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(θ, Φ): Ritz pairs of (K, M) on span(V), Φ M-orthonormal (a rank-deficient V is trimmed)."""
    G = V.T @ (M @ V)
    G = 0.5 * (G + G.T)
    w, U = la.eigh(G)
    ok = w > w.max() * 1e-12
    W = V @ (U[:, ok] / np.sqrt(w[ok]))  # M-orthonormal basis of span(V)
    H = W.T @ (K @ W)
    theta, Q = la.eigh(0.5 * (H + H.T))
    return theta, W @ Q


def reuse_modes(
    K: sp.spmatrix, M: sp.spmatrix, seed: np.ndarray, f_max_hz: float, f_check_hz: float, *,
    enrich: int = 64, residual_tol: float = 0.1, check_tolerance: float = 0.01,
) -> tuple[RealModes | None, dict[str, Any]]:
    """Modes of (K, M) up to ``f_max_hz`` from a neighbour's ``seed`` modes (module doc), and the
    certificate record.  Returns (None, record) when the certificate fails."""
    t0 = time.perf_counter()
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    lam_max = (2 * np.pi * f_max_hz) ** 2
    lam_check = (2 * np.pi * f_check_hz) ** 2
    V = np.asarray(seed, dtype=np.float64)
    theta, Phi = rayleigh_ritz(K, M, V)
    del V
    fac = ShiftFactor(K, M, lam_check)
    nu = int(fac.nu)
    n_enrich = 0
    if enrich > 0:
        inside = np.flatnonzero(theta < lam_max)
        res = jacobi_residuals(K, M, Phi[:, inside], theta[inside])
        worst = inside[np.argsort(-res)[:enrich]]
        R = K @ Phi[:, worst] - (M @ Phi[:, worst]) * theta[worst]
        W = np.asarray(fac.solve(np.ascontiguousarray(R)))
        if W.ndim == 1:
            W = W[:, None]
        n_enrich = W.shape[1]
        theta, Phi = rayleigh_ritz(K, M, np.concatenate([Phi, W], axis=1))
        del W, R
    fac.free()
    keep = theta <= lam_max
    theta, Phi = theta[keep], np.ascontiguousarray(Phi[:, keep])
    below = theta < lam_check
    res = jacobi_residuals(K, M, Phi[:, below], theta[below]) if below.any() else np.zeros(0)
    n_check = int(np.count_nonzero(theta < lam_check * (1 + check_tolerance) ** 2))
    cert = {
        "sturm_count_check": nu, "ritz_count_below_check": int(below.sum()), "ritz_count_within_tolerance": n_check,
        "residual_max_below_check": float(res.max(initial=0.0)), "residual_tol": residual_tol,
        "n_enrich": n_enrich, "n_seed": int(seed.shape[1]), "time_s": time.perf_counter() - t0,
    }
    cert["passed"] = bool(n_check >= nu and cert["residual_max_below_check"] <= residual_tol)
    if not cert["passed"]:
        return None, cert
    meta = {"method": "reuse", "reuse_certificate": cert, "orthonormality_error": check_m_orthonormal(Phi, M, 1e-6),
            "residual_max_below_check": cert["residual_max_below_check"], "sturm_count_check": nu,
            "ritz_count_below_check": cert["ritz_count_below_check"]}
    return RealModes(theta, Phi, lam_check, nu, meta=meta), cert


def save_seed(path: Path, Phi: np.ndarray) -> None:
    """The seed of one class, float32 (a subspace: its round-off only perturbs the Ritz step)."""
    tmp = Path(f"{path}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        np.save(fh, np.asarray(Phi, dtype=np.float32))
    os.replace(tmp, path)
