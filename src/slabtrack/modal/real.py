"""Undamped real modes K φ = ω² M φ by sparse shift-invert Lanczos with spectrum slicing
(docs/modal.md, Real modes), with a Sturm (inertia) completeness check and an
M-orthonormality check.

Method
------
* **Inertia count.** For a shift σ, ``K − σM`` is factorised once by SuperLU with a symmetric
  ordering (``MMD_AT_PLUS_A``), ``diag_pivot_thresh = 0`` and ``SymmetricMode``.  When SuperLU keeps
  the diagonal pivots (``perm_r == perm_c``, checked every time) the factorisation is
  ``P (K − σM) Pᵀ = L U`` with ``U = D Lᵀ``, so by Sylvester's law of inertia the number of negative
  diagonal entries of U equals the number of eigenvalues below σ (the Sturm count ν(σ)).  The same
  factorisation is the shift-invert operator of the Lanczos run: one factorisation per shift.
* **Slicing.**  The first shift lies just below zero, so its Lanczos run returns the lowest modes.
  Each run returns the k eigenvalues nearest its shift; all eigenvalues within the distance r of the
  farthest one are therefore found, so the run covers the trusted interval (σ − r, σ + r).  The next
  shift is placed so that about half a slice lies between the previous trusted upper bound and it
  (density estimated from the modes found so far).  A slice is accepted only if its trusted interval
  reaches the previous one (else k grows, same factorisation) **and** the number of modes found
  below its shift equals ν(σ).  The run stops when the modes are complete up to λ_max, where a final
  count ν(λ_max) is checked.
* **Orthonormality.**  ``ΦᵀMΦ = I`` is checked exactly for small bases and with random probes
  (``‖(ΦᵀMΦ − I) z‖``) for large ones; failure raises :class:`NumericalCheckError`.

Small models (``n ≤ dense_max_dofs``) use a dense ``scipy.linalg.eigh``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.errors import NumericalCheckError


@dataclass(frozen=True)
class RealModes:
    """M-orthonormal undamped modes: ``K Φ = M Φ diag(omega2)``, ``Φᵀ M Φ = I``, ascending."""

    omega2: np.ndarray  # (m,)
    Phi: np.ndarray  # (n, m)
    lambda_max: float  # the modes are complete up to this eigenvalue (ω²)
    sturm_count: int  # ν(λ_max) from the inertia of K − λ_max M
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.omega2, 0.0)) / (2 * np.pi)

    @property
    def n_modes(self) -> int:
        return int(self.omega2.size)


#: "auto" uses PARDISO (if installed) from this many DOFs on.  Measured, one thread, modes to 3000 Hz
#: of a shell-panel CMS substructure: 4 800 DOFs PARDISO 4.5 s / SuperLU 5.7 s; 19 199 DOFs 19.1 s /
#: 30.2 s (2026-12-15).  Below ≈ 4000 DOFs the substructures are solved dense anyway.
PARDISO_MIN_DOFS = 4000

#: Block size of the shift-invert block Lanczos (multi-RHS solves per step).
LANCZOS_BLOCK = 32


def _pardiso_available() -> bool:
    try:
        import pypardiso  # noqa: F401
    except Exception:  # noqa: BLE001 - optional accelerator (MKL wheels are x86-64 only)
        return False
    return True


class _SuperLUFactor:
    """SuperLU with symmetric ordering and diagonal pivots: U = D Lᵀ, so sign(diag U) is the inertia."""

    backend = "superlu"

    def __init__(self, A: sp.csc_matrix, sigma: float):
        self.lu = sla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        if not np.array_equal(self.lu.perm_r, self.lu.perm_c):
            # An off-diagonal pivot breaks U = D Lᵀ; the sign count would not be an inertia.
            raise NumericalCheckError("sturm count", f"SuperLU left the symmetric pivot order at σ = {sigma:.6g}")
        d = self.lu.U.diagonal()
        if np.any(d == 0):
            raise NumericalCheckError("sturm count", f"singular K − σM at σ = {sigma:.6g}")
        self.nu = int(np.count_nonzero(d < 0))
        self.nnz = int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(b)

    def free(self) -> None:
        self.lu = None


class _PardisoFactor:
    """MKL PARDISO, real symmetric indefinite (mtype −2, METIS ordering, Bunch–Kaufman pivots).

    The inertia is reported by PARDISO itself (iparm(22)/(23)); perturbed pivots (iparm(14) > 0) make
    the count unreliable, so the caller falls back to SuperLU for that shift."""

    backend = "pardiso"

    _template = None  # one PyPardisoSolver: its constructor searches the file system for mkl_rt

    def __init__(self, A: sp.spmatrix, sigma: float):
        import copy

        from pypardiso.pardiso_wrapper import PyPardisoSolver

        if _PardisoFactor._template is None:
            _PardisoFactor._template = PyPardisoSolver(mtype=-2)
        U = sp.triu(A, format="csr")
        U.sort_indices()
        self._U = U
        self._ia = (U.indptr + 1).astype(np.int32)
        self._ja = (U.indices + 1).astype(np.int32)
        self._s = copy.copy(_PardisoFactor._template)
        self._s.pt = np.zeros_like(self._s.pt)  # a fresh PARDISO handle and parameters
        self._s.iparm = np.zeros_like(self._s.iparm)
        self._s.perm = np.zeros(0, dtype=np.int32)
        self._call(12, np.zeros((U.shape[0], 1)))
        if int(self._s.get_iparm(14)) > 0:
            n_pert = int(self._s.get_iparm(14))
            self.free()
            raise NumericalCheckError("sturm count", f"PARDISO perturbed {n_pert} pivots at σ = {sigma:.6g}")
        self.nu = int(self._s.get_iparm(23))
        self.nnz = int(self._s.get_iparm(18))
        # Solve phase: keep the defaults PARDISO filled in, but no iterative refinement (the default
        # two steps per solve cost ≈ 3 solves, for a residual of 10⁻¹² instead of ≈ 10⁻¹⁰ — far
        # below the Lanczos tolerance) and the parallel forward/backward substitution.
        self._s.iparm[0] = 1
        self._s.iparm[7] = 0
        self._s.iparm[24] = 1

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        import ctypes

        s = self._s
        b = np.asfortranarray(b, dtype=float)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        s._mkl_pardiso(
            s.pt.ctypes.data_as(ctypes.POINTER(s._pt_type[0])), ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(-2)), ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(self._U.shape[0])), self._U.data.ctypes.data_as(f64),
            self._ia.ctypes.data_as(i32), self._ja.ctypes.data_as(i32), s.perm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])), s.iparm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(0)), b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err),
        )
        if err.value != 0:
            raise NumericalCheckError("PARDISO", f"error code {err.value} in phase {phase}")
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = self._call(33, b)
        return np.ascontiguousarray(x)

    def free(self) -> None:
        if getattr(self, "_s", None) is not None:
            try:
                self._call(-1, np.zeros((self._U.shape[0], 1)))
            finally:
                self._s = None

    def __del__(self) -> None:  # release the MKL memory with the object
        try:
            self.free()
        except Exception:  # noqa: BLE001
            pass


class ShiftFactor:
    """``K − σM`` factorised once: Sturm count ``nu`` and the solve ``(K − σM)⁻¹ x``.

    Backend: MKL PARDISO when ``pypardiso`` is installed (faster, METIS ordering, multi-threaded),
    else SuperLU; ``backend`` forces one.  A PARDISO factorisation with perturbed pivots (unreliable
    inertia) is redone with SuperLU."""

    def __init__(self, K: sp.spmatrix, M: sp.spmatrix, sigma: float, backend: str = "auto"):
        self.sigma = float(sigma)
        A = (K - self.sigma * M).tocsc()
        fac = None
        # PARDISO pays off on large models only; its thread start-up dominates tiny solves.
        use_pardiso = backend == "pardiso" or backend == "auto" and A.shape[0] >= PARDISO_MIN_DOFS
        if use_pardiso and _pardiso_available():
            try:
                fac = _PardisoFactor(A, self.sigma)
            except NumericalCheckError:
                if backend == "pardiso":
                    raise
                fac = None
        if fac is None:
            fac = _SuperLUFactor(A, self.sigma)
        self._fac = fac
        self.backend = fac.backend
        self.nu = fac.nu
        self.nnz = fac.nnz

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._fac.solve(b)

    def operator(self) -> sla.LinearOperator:
        n = self._fac_shape()
        return sla.LinearOperator((n, n), matvec=self.solve, matmat=self.solve, dtype=float)

    def _fac_shape(self) -> int:
        f = self._fac
        return f._U.shape[0] if f.backend == "pardiso" else f.lu.shape[0]

    def free(self) -> None:
        self._fac.free()


def sturm_count(K: sp.spmatrix, M: sp.spmatrix, sigma: float, backend: str = "auto") -> int:
    """Number of eigenvalues of K φ = λ M φ below ``sigma`` (inertia of K − σM, Sylvester)."""
    fac = ShiftFactor(sp.csc_matrix(K), sp.csc_matrix(M), sigma, backend)
    nu = fac.nu
    fac.free()
    return nu


def check_m_orthonormal(
    Phi: np.ndarray, M: Any, tol: float = 1e-6, exact_limit: float = 2e10, seed: int = 0
) -> float:
    """Check ``ΦᵀMΦ = I``; returns the (estimated) Frobenius norm of ``ΦᵀMΦ − I``.  ``M``: a matrix or
    any operator with ``M @ X``.

    Exact when n·m² ≤ ``exact_limit`` flops, else estimated from 8 Gaussian probes z:
    E‖(G − I)z‖² = ‖G − I‖_F².  Raises :class:`NumericalCheckError` above ``tol``."""
    n, m = Phi.shape
    if m == 0:
        return 0.0
    if n * m * m <= exact_limit:
        G = Phi.T @ (M @ Phi)
        err = float(np.linalg.norm(G - np.eye(m)))
    else:
        Z = np.random.default_rng(seed).standard_normal((m, 8))
        R = Phi.T @ (M @ (Phi @ Z)) - Z
        err = float(np.linalg.norm(R) / math.sqrt(8))
    if not err <= tol:
        raise NumericalCheckError("M-orthonormality", f"‖ΦᵀMΦ − I‖_F ≈ {err:.3g} > {tol:.1g}")
    return err


def real_modes(
    K: sp.spmatrix,
    M: sp.spmatrix,
    f_max_hz: float,
    *,
    method: str = "auto",
    dense_max_dofs: int = 2000,
    modes_per_slice: int = 300,
    tol: float = 1e-10,
    orth_tol: float = 1e-6,
    progress: Callable[[int], None] | None = None,
    progress_total: Callable[[int], None] | None = None,
    backend: str = "auto",
    lanczos: str = "block",
    _drop_slice: int | None = None,
) -> RealModes:
    """All undamped modes with frequency ≤ ``f_max_hz`` (docs/modal.md, Real modes: real basis up to 1.5–2 × f_cut).

    ``method``: "dense" (LAPACK, all of them), "sparse" (spectrum slicing), "auto" (dense for
    n ≤ ``dense_max_dofs``).  ``lanczos``: "block" (shift-invert block Lanczos with multi-RHS solves,
    default) or "arpack" (scipy eigsh).  ``backend``: factorisation, "auto" | "pardiso" | "superlu".  ``progress(n)`` is called with the number of new modes accepted;
    ``progress_total(N)`` once with ν(λ_max).  ``_drop_slice`` discards one slice (tests of the
    completeness check only).  Raises :class:`NumericalCheckError` if a check fails."""
    K = sp.csc_matrix(K)
    M = sp.csc_matrix(M)
    n = K.shape[0]
    lam_max = (2 * np.pi * float(f_max_hz)) ** 2
    t0 = time.perf_counter()
    if method == "dense" or (method == "auto" and n <= dense_max_dofs):
        modes = _dense_modes(K, M, lam_max)
    elif method in ("sparse", "auto"):
        modes = sliced_modes(
            K, M, lam_max, modes_per_slice, tol, progress, progress_total, _drop_slice, backend, lanczos
        )
    else:
        raise ValueError(f"unknown method {method!r}")
    err = check_m_orthonormal(modes.Phi, M, orth_tol)
    modes.meta.update(orthonormality_error=err, wall_time_s=time.perf_counter() - t0, n_dofs=n)
    return modes


def _dense_modes(K: sp.csc_matrix, M: sp.csc_matrix, lam_max: float) -> RealModes:
    w, V = la.eigh(K.toarray(), M.toarray())
    nu = int(np.count_nonzero(w < lam_max))
    if math.isinf(lam_max):
        nu = w.size
    keep = w <= lam_max
    return RealModes(w[keep], np.ascontiguousarray(V[:, keep]), lam_max, nu, meta={"method": "dense"})


def sliced_modes(
    K: sp.csc_matrix | None,
    M: Any,
    lam_max: float,
    per_slice: int,
    tol: float,
    progress: Callable[[int], None] | None,
    progress_total: Callable[[int], None] | None,
    drop_slice: int | None,
    backend: str = "auto",
    lanczos: str = "block",
    factor: Callable[[float], Any] | None = None,
) -> RealModes:
    """Spectrum slicing of K φ = λ M φ up to ``lam_max`` (module doc).

    ``factor(σ)``: the factorisation of K − σM used for the Sturm count and the shift-invert
    solves, an object with ``solve(b)`` (multi-RHS), ``nu``, ``nnz``, ``backend`` and ``free()``;
    default :class:`ShiftFactor` of the sparse K, M.  With a ``factor`` the block Lanczos only needs
    ``M @ X`` and ``M.shape`` (e.g. a structured operator, :mod:`slabtrack.modal.cms`) and K may be
    None; the ARPACK variant needs the matrices."""
    n = M.shape[0]
    if factor is not None and lanczos != "block":
        raise ValueError("a factor factory needs lanczos='block'")
    if factor is None and K is None:
        raise ValueError("K is needed without a factor factory")
    make = factor if factor is not None else lambda s: ShiftFactor(K, M, s, backend)
    top = make(lam_max)
    nu_total = top.nu
    top_nnz = top.nnz
    top_backend = top.backend
    top.free()  # free the factors before the Lanczos runs
    del top
    if progress_total is not None:
        progress_total(nu_total)
    vals = np.empty(nu_total)
    Phi = np.empty((n, nu_total))  # filled slice by slice (no concatenation copy at the end)
    found_below = 0  # modes accepted, all ≤ upper
    prev_start = 0  # first column of the previous slice's modes in Phi
    upper = -np.inf  # modes are complete (and accepted) up to here
    slices: list[dict[str, float]] = []
    density = None
    j = 0
    while found_below < nu_total:
        remaining = nu_total - found_below
        if j == 0:
            # Just below zero: the nearest modes of the shift are the lowest ones.
            sigma = -1e-3 * lam_max
            k = min(remaining, per_slice)
            need_below = 0
        else:
            if density is None or density <= 0:
                density = remaining / max(lam_max - upper, 1.0)
            half = 0.5 * per_slice / density
            sigma = upper + half
            if remaining <= 1.3 * per_slice or sigma >= lam_max:
                # Last slice: shift mid-way in the gap to λ_max; the k nearest are exactly the gap.
                sigma = 0.5 * (upper + lam_max)
        t_fac = time.perf_counter()
        fac = make(sigma)
        t_fac = time.perf_counter() - t_fac
        t_lan = time.perf_counter()
        need_below = fac.nu - found_below  # eigenvalues in (upper, σ) still to find
        if j > 0:
            # below σ: need_below; above σ within the same distance: about as many (density ratio).
            k = need_below + max(need_below, 10) + 10
            if sigma > upper + 0.5 * (lam_max - upper) - 1e-12 * lam_max:
                k = max(k, remaining + 5)
        k = int(min(max(k, 1), n - 2))
        if lanczos == "block":
            w, V, r = _block_lanczos(K, M, fac, sigma, need_below, sigma - upper if j > 0 else None, k, tol)
            lo, hi = sigma - r, sigma + r
        else:
            w, V, lo, hi = _arpack_slice(K, M, fac, sigma, upper, k, tol, first=j == 0)
        op = None
        hi = min(hi, lam_max)
        new = (w > upper) & (w <= hi)
        if j == 0:
            new = w <= hi
        n_new_below = int(np.count_nonzero(new & (w < sigma)))
        if drop_slice is not None and j == drop_slice:
            new[:] = False
            n_new_below = 0
        if found_below + n_new_below != fac.nu:
            raise NumericalCheckError(
                "Sturm count",
                f"{found_below + n_new_below} modes found below σ = {sigma:.6g} (f = "
                f"{math.sqrt(max(sigma, 0)) / 2 / math.pi:.1f} Hz) but the inertia of K − σM counts {fac.nu}",
            )
        slices.append({
            "sigma": sigma, "f_hz": math.sqrt(max(sigma, 0.0)) / (2 * math.pi), "k": k, "nu": fac.nu,
            "n_new": int(new.sum()), "factor_nnz": fac.nnz, "backend": fac.backend,
            "time_factor_s": t_fac, "time_lanczos_s": time.perf_counter() - t_lan,
        })
        fac.free()
        del fac, op
        n_new = int(new.sum())
        if found_below + n_new > nu_total:
            raise NumericalCheckError("Sturm count", f"more modes found ({found_below + n_new}) than counted ({nu_total})")
        if n_new:
            vals[found_below : found_below + n_new] = w[new]
            Vn = V[:, new]
            if prev_start < found_below:
                # Modes of adjacent slices come from different factorisations: their cross products
                # are ≈ solve error / relative gap (≈ 10⁻⁹), largest next to the shared boundary.
                # One M-orthogonalisation against the previous slice removes them (non-adjacent
                # slices are far apart in λ; ΦᵀMΦ = I is checked at the end).
                P = Phi[:, prev_start:found_below]
                Vn = Vn - P @ (P.T @ (M @ Vn))
                Vn, _ = _m_orthonormalise(Vn, M, np.random.default_rng(j))
            Phi[:, found_below : found_below + n_new] = Vn
            del Vn
            prev_start = found_below
            wn = w[new]
            span = float(wn.max() - max(wn.min(), upper if np.isfinite(upper) else wn.min()))
            if wn.size > 1 and span > 0:
                density = (wn.size - 1) / span
        del V
        found_below += n_new
        upper = hi if np.isfinite(hi) else lam_max
        if progress is not None:
            progress(int(new.sum()))
        j += 1
        if j > 10 * (nu_total // max(per_slice // 4, 1) + 4):
            raise NumericalCheckError("spectrum slicing", "too many slices (no progress)")
        if upper >= lam_max:
            break
    if found_below != nu_total:
        raise NumericalCheckError(
            "Sturm count", f"{found_below} modes found below λ_max but the inertia of K − λ_max M counts {nu_total}"
        )
    # Slices are accepted in ascending order of their intervals, so the modes are already sorted.
    meta = {"method": "sliced", "lanczos": lanczos, "slices": slices, "factor_nnz_top": top_nnz, "backend": top_backend}
    return RealModes(vals, Phi, lam_max, nu_total, meta=meta)


def _arpack_slice(K, M, fac: ShiftFactor, sigma: float, upper: float, k: int, tol: float, first: bool):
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


def _m_orthonormalise(W: np.ndarray, M: Any, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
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


def _block_lanczos(
    K: sp.spmatrix | None, M: Any, fac: Any, sigma: float, need_below: int, reach: float | None,
    k_hint: int, tol: float, block: int | None = None, seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Shift-invert block Lanczos for the eigenvalues of K φ = λ M φ nearest σ, with full
    reorthogonalisation in the M inner product and multi-RHS solves (BLAS-3 in the factorisation).

    Operator (K − σM)⁻¹M (M-self-adjoint); Ritz values θ give λ = σ + 1/θ, residual ‖B s_last‖.
    Runs until (i) ``need_below`` converged eigenvalues lie in (σ − reach, σ) — the exact number from
    the inertia count —, and (ii) the trusted radius r (distance of the nearest unconverged Ritz
    value, every converged one inside it) is ≥ ``reach`` (first slice: ≥ ``k_hint`` converged).
    Returns (λ, Φ, r): the converged eigenpairs within r of σ, ascending.  Only ``M @ X``,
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
    Q, _ = _m_orthonormalise(rng.standard_normal((n, b)), M, rng)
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
        Qn, B = _m_orthonormalise(W, M, rng)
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
            r = float(np.min(dist[~conv])) if np.any(~conv) else np.inf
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
