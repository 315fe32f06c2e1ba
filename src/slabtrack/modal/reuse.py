"""Basis reuse between neighbouring designs (``modal.reuse = "auto"``), with a certificate.

Why: a design study re-analyses tracks that differ only a little (t1 ± 1 cm, t2 ± 2 cm, another
concrete class or bed modulus): the same mesh, the same DOF numbering, slightly different K and M.
The cached neighbour's real modes span a subspace that is already close to the new one, so the new
basis is built by Rayleigh–Ritz on it, enriched with one block of shift-invert residual vectors,
instead of a fresh component-mode synthesis.

Per parity class (the seeds are stored per class, float32, next to the cached basis):

1. Rayleigh–Ritz of (K, M) on span(Φ_seed): M-orthonormal Ritz pairs (θ, φ), θ upper bounds;
2. enrichment rounds: the residuals r = Kφ − θMφ of the worst Ritz pairs are corrected by
   (K − σM)⁻¹ r, σ the nearest of a few shifts spread over [0, λ_check] (λ_check = (2π fmax)²), and
   Rayleigh–Ritz is repeated on [Ritz vectors, corrections] until the certificate holds;
3. **certificate**: the factorisation of K − λ_check M gives the Sturm count ν(λ_check); at least ν
   Ritz values must lie below λ_check·(1 + ``check_tolerance``)² (none missed, as the CMS check), and
   every Ritz pair below λ_check must have a relative energy-norm residual
   η = ‖r‖_{K⁻¹} / ‖φ‖_K = √(rᵀK⁻¹r / θ) of at most ``residual_tol``.  η is the relative residual of
   the K-self-adjoint operator K⁻¹M, so an eigenvalue λ of the pencil lies within |θ/λ − 1| ≤ η of θ
   (Krylov–Weinstein bound; Parlett, *The Symmetric Eigenvalue Problem*, Thm 4.5.1): the frequency
   error is at most η/2.  (A residual scaled by ‖Kφ‖ instead is ill-conditioned for the near-rigid
   modes of the track on its soil — ≈ 1 Hz, accurate to 10⁻⁶ and yet at 0.9 on that measure.)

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

from slabtrack.config.modal import ModalConfig
from slabtrack.fe.model import TrackModel
from slabtrack.modal.cache import cache_folder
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


def energy_residuals(K: sp.spmatrix, M: sp.spmatrix, Phi: np.ndarray, lam: np.ndarray, k_factor,
                     block: int = 256) -> np.ndarray:
    """η = √(rᵀK⁻¹r / θ) per M-normalised column, r = Kφ − θMφ (module doc): the relative residual of
    K⁻¹M in the K-norm, a bound on the relative eigenvalue error.  ``k_factor`` solves with K."""
    out = np.empty(Phi.shape[1])
    for s in range(0, Phi.shape[1], block):
        P, t = Phi[:, s : s + block], lam[s : s + block]
        R = K @ P - (M @ P) * t
        Z = np.asarray(k_factor.solve(np.ascontiguousarray(R))).reshape(R.shape)
        out[s : s + block] = np.sqrt(np.abs(np.einsum("ij,ij->j", R, Z)) / np.maximum(t, 1e-300))
    return out


def rayleigh_ritz(K: sp.spmatrix, M: sp.spmatrix, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(θ, Φ): Ritz pairs of (K, M) on span(V), Φ M-orthonormal.

    One generalised eigenproblem VᵀKV y = θ VᵀMV y (three n·m² products: the two projections and Φ = VY)
    when VᵀMV is well conditioned (a neighbour's M-orthonormal modes: its eigenvalues lie near 1);
    otherwise V is first M-orthonormalised with the near-dependent directions trimmed."""
    MV = M @ V
    G = V.T @ MV
    G = 0.5 * (G + G.T)
    del MV
    g = np.sqrt(np.abs(np.diag(G)))
    try:
        Gs = G / np.outer(g, g)
        c = la.cholesky(Gs, lower=True)
        well = np.diag(c).min() ** 2 > 1e-6  # the smallest pivot bounds λ_min of the scaled Gram matrix
    except la.LinAlgError:
        well = False
    if well:
        KV = K @ V
        H = V.T @ KV
        del KV
        theta, Y = la.eigh(0.5 * (H + H.T), G)
        return theta, V @ Y
    w, U = la.eigh(G)
    ok = w > w.max() * 1e-12
    W = V @ (U[:, ok] / np.sqrt(w[ok]))  # M-orthonormal basis of span(V)
    H = W.T @ (K @ W)
    theta, Q = la.eigh(0.5 * (H + H.T))
    return theta, W @ Q


def extend_ritz(K: sp.spmatrix, M: sp.spmatrix, theta: np.ndarray, Phi: np.ndarray, W: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Ritz pairs on span([Φ, W]) for Ritz pairs (θ, Φ) of (K, M) (Φ M-orthonormal, ΦᵀKΦ = diag θ):
    W is M-orthogonalised against Φ twice (classical Gram–Schmidt, twice is enough), M-orthonormalised
    with its near-dependent directions trimmed, and only the new blocks ΦᵀKW, WᵀKW are projected —
    the n·m² products of a full Rayleigh–Ritz on [Φ, W] are left out but the last, [Φ, W]·Q."""
    W = W / np.sqrt(np.maximum(np.einsum("ij,ij->j", W, M @ W), 1e-300))
    for _ in range(2):
        W = W - Phi @ (Phi.T @ (M @ W))
    G = W.T @ (M @ W)
    w, U = la.eigh(0.5 * (G + G.T))
    ok = w > max(w.max(), 1e-300) * 1e-10
    W = W @ (U[:, ok] / np.sqrt(w[ok]))
    KW = K @ W
    C = Phi.T @ KW
    D = W.T @ KW
    del KW
    m = theta.size
    H = np.empty((m + W.shape[1], m + W.shape[1]))
    H[:m, :m] = np.diag(theta)
    H[:m, m:] = C
    H[m:, :m] = C.T
    H[m:, m:] = 0.5 * (D + D.T)
    th, Q = la.eigh(H)
    return th, Phi @ Q[:m] + W @ Q[m:]


def _enrichment_shifts(lam_check: float, n_shifts: int) -> np.ndarray:
    """Shifts of the enrichment solves, evenly spaced in frequency from 0 (K itself: the near-rigid modes
    of the track on its soil, a few Hz, converge only with a shift near them) to the check frequency
    (λ_check, whose factorisation also gives the Sturm count)."""
    n = max(int(n_shifts), 2)  # 0 is always one: the certificate's energy norm solves with K itself
    return lam_check * (np.arange(n) / (n - 1)) ** 2


def reuse_modes(
    K: sp.spmatrix, M: sp.spmatrix, seed: np.ndarray, f_max_hz: float, f_check_hz: float, *,
    enrich: int = 64, max_enrich: int = 256, rounds: int = 4, n_shifts: int = 4,
    residual_tol: float = 0.005, check_tolerance: float = 0.01,
) -> tuple[RealModes | None, dict[str, Any]]:
    """Modes of (K, M) up to ``f_max_hz`` from a neighbour's ``seed`` modes (module doc), and the
    certificate record.  Returns (None, record) when the certificate fails.

    Enrichment rounds: while a Ritz pair below ``f_check_hz`` has an energy-norm residual η above
    ``residual_tol`` (:func:`energy_residuals`), the residuals r of the pairs above ``residual_tol``/2
    (the worst first, at least ``enrich`` and at most ``max_enrich`` of them) are corrected by
    ``(K − σM)⁻¹ r`` with σ the nearest of ``n_shifts`` shifts spaced evenly in frequency from 0 to
    the check frequency (a preconditioned
    residual step, as in Davidson's method: a shift near θ amplifies the missing part of the mode), and
    Rayleigh–Ritz is repeated on [Ritz vectors, corrections] — at least once, at most ``rounds`` times."""
    t0 = time.perf_counter()
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    lam_max = (2 * np.pi * f_max_hz) ** 2
    lam_check = (2 * np.pi * f_check_hz) ** 2
    theta, Phi = rayleigh_ritz(K, M, np.asarray(seed, dtype=np.float64))
    shifts = _enrichment_shifts(lam_check, n_shifts)
    factors: dict[int, ShiftFactor] = {len(shifts) - 1: ShiftFactor(K, M, lam_check), 0: ShiftFactor(K, M, 0.0)}
    nu = int(factors[len(shifts) - 1].nu)
    n_enrich, history = 0, []
    try:
        for rnd in range(int(rounds) + 1):
            below = np.flatnonzero(theta < lam_check)
            res = energy_residuals(K, M, Phi[:, below], theta[below], factors[0]) if below.size else np.zeros(0)
            history.append(float(res.max(initial=0.0)))
            if rnd == rounds or enrich <= 0 or (rnd > 0 and history[-1] <= residual_tol):
                break
            order = np.argsort(-res)
            n_pick = int(np.clip(np.count_nonzero(res > 0.5 * residual_tol), enrich, max_enrich))
            pick = below[order[:n_pick]]
            R = K @ Phi[:, pick] - (M @ Phi[:, pick]) * theta[pick]
            nearest = np.argmin(np.abs(np.sqrt(theta[pick])[:, None] - np.sqrt(shifts)[None, :]), axis=1)
            W = np.empty_like(R)
            for j in np.unique(nearest):
                if j not in factors:
                    factors[j] = ShiftFactor(K, M, shifts[j])
                cols = np.flatnonzero(nearest == j)
                W[:, cols] = np.asarray(factors[j].solve(np.ascontiguousarray(R[:, cols]))).reshape(R.shape[0], -1)
            n_enrich += W.shape[1]
            theta, Phi = extend_ritz(K, M, theta, Phi, W)
            del W, R
    finally:
        for fac in factors.values():
            fac.free()
    keep = theta <= lam_max
    theta, Phi = theta[keep], np.ascontiguousarray(Phi[:, keep])
    below = theta < lam_check
    res_max = history[-1]
    n_check = int(np.count_nonzero(theta < lam_check * (1 + check_tolerance) ** 2))
    cert = {
        "sturm_count_check": nu, "ritz_count_below_check": int(below.sum()), "ritz_count_within_tolerance": n_check,
        "residual_max_below_check": res_max, "residual_tol": residual_tol, "residual_history": history,
        "n_enrich": n_enrich, "n_rounds": len(history) - 1, "n_factorisations": len(factors),
        "n_seed": int(seed.shape[1]), "time_s": time.perf_counter() - t0,
    }
    cert["passed"] = bool(n_check >= nu and res_max <= residual_tol)
    if not cert["passed"]:
        return None, cert
    meta = {"method": "reuse", "reuse_certificate": cert, "orthonormality_error": check_m_orthonormal(Phi, M, 1e-6),
            "residual_max_below_check": res_max, "sturm_count_check": nu,
            "ritz_count_below_check": cert["ritz_count_below_check"]}
    return RealModes(theta, Phi, lam_check, nu, meta=meta), cert


def save_seed(path: Path, Phi: np.ndarray) -> None:
    """The seed of one class, float32 (a subspace: its round-off only perturbs the Ritz step)."""
    tmp = Path(f"{path}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        np.save(fh, np.asarray(Phi, dtype=np.float32))
    os.replace(tmp, path)


class BasisSeeding:
    """Basis reuse for one ``modal_basis`` call (module doc), a :class:`slabtrack.modal.request.ClassSeeds`:
    the nearest cached seed, the per-class reuse solve, and the storing of this basis's own class bases as
    seeds (written to ``sink``, moved into the cache by :meth:`settle`, indexed by :meth:`record`).

    Parameters
    ----------
    model : TrackModel
        The track (its K, M diagonals find the nearest seed).
    cfg : ModalConfig
        ``config.modal`` (cache folder, ``fmax``, ``reuse_residual_tol``).
    key : str
        The cache key of the basis being computed.
    options : dict
        The options of its cache key (``reuse`` left out of the layout signature).
    keep : ndarray of int
        The kept DOFs (part of the layout signature).
    sink : Path
        The private folder the seeds are written to first.
    f_real : float
        The real-mode cut, Hz."""

    def __init__(self, model: TrackModel, cfg: ModalConfig, key: str, options: dict[str, Any], keep: np.ndarray,
                 sink: Path, f_real: float) -> None:
        self.cfg, self.key, self.sink, self.f_real = cfg, key, sink, f_real
        self.dir = cache_folder(cfg.cache_dir)
        kept = hashlib.blake2b(np.ascontiguousarray(keep, dtype=np.int64).tobytes(), digest_size=16).hexdigest()
        extra = {k: v for k, v in options.items() if k != "reuse"} | {"keep": kept}
        self.signature = layout_signature(model.n_dofs, model.dof_x, extra)
        self.diag = diagonals(model.K, model.M)
        self.seed = nearest_seed(self.dir, self.signature, self.diag, exclude=key)
        self.classes: list[str] = []

    def reuse(self, K: sp.csr_matrix, M: sp.csr_matrix, name: str) -> tuple[RealModes | None, dict | None]:
        """The class ``name``'s modes from the seed and the certificate (:func:`reuse_modes`); (None, None)
        without a seed."""
        if self.seed is None:
            return None, None
        seed = np.load(seed_file(self.dir, self.seed["key"], name))
        return reuse_modes(K, M, seed, self.f_real, self.cfg.fmax, residual_tol=self.cfg.reuse_residual_tol)

    def save(self, name: str, Phi: np.ndarray) -> None:
        """Write the class basis as this basis's seed (in the private folder until :meth:`settle`)."""
        save_seed(self.sink / f"seed-{name}.npy", Phi)

    def settle(self) -> None:
        """Move the written seeds into the cache under this basis's key."""
        for f in self.sink.glob("seed-*.npy"):
            name = f.name[len("seed-") : -len(".npy")]
            os.replace(f, seed_file(self.dir, self.key, name))
            self.classes.append(name)

    def record(self) -> None:
        """Index this basis's seeds (after the basis itself is stored)."""
        if self.classes:
            record_seed(self.dir, self.key, self.signature, self.diag, sorted(self.classes))

    def provenance(self, real_meta: dict[str, Any]) -> dict[str, Any]:
        """The seed used and each class's certificate (``real_meta``: the class stage's ``meta``)."""
        per = {rec["name"]: rec.get("reuse") for rec in real_meta.get("classes", [])}
        return {"seed_key": None if self.seed is None else self.seed["key"],
                "seed_distance": None if self.seed is None else self.seed["distance"],
                "classes": per,
                "reused_classes": [k for k, v in per.items() if v and v.get("passed")],
                "fallback_classes": [k for k, v in per.items() if v and not v.get("passed")]}
