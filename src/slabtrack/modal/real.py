"""Undamped real modes K φ = ω² M φ by sparse shift-invert Lanczos with spectrum slicing
(docs/modal.md, Real modes), with a Sturm (inertia) completeness check and an
M-orthonormality check.

Method
------
* **Inertia count.** For a shift σ, ``K − σM`` is factorised once (:mod:`slabtrack.modal.factor`,
  SuperLU with diagonal pivots or PARDISO); by Sylvester's law of inertia its negative pivots count
  the eigenvalues below σ (the Sturm count ν(σ)).  The same factorisation is the shift-invert
  operator of the Lanczos run (:mod:`slabtrack.modal.lanczos`): one factorisation per shift.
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

from slabtrack.errors import NumericalCheckError
from slabtrack.modal.factor import ShiftFactor
from slabtrack.modal.lanczos import arpack_slice, block_lanczos, m_orthonormalise


@dataclass(frozen=True)
class RealModes:
    """M-orthonormal undamped modes: ``K Φ = M Φ diag(omega2)``, ``Φᵀ M Φ = I``, ascending."""

    omega2: np.ndarray  # (m,)
    Phi: np.ndarray | None  # (n, m); None after a class stage that returns only kept rows (modal.symmetric)
    lambda_max: float  # the modes are complete up to this eigenvalue (ω²)
    sturm_count: int  # ν(λ_max) from the inertia of K − λ_max M
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.omega2, 0.0)) / (2 * np.pi)

    @property
    def n_modes(self) -> int:
        return int(self.omega2.size)


@dataclass(frozen=True)
class SolvedModes:
    """What a class solver returns (:class:`slabtrack.modal.request.ClassSolver`): the real modes and, when
    the solver provides it and was asked for it, the static flexibility K⁻¹ at the requested DOFs
    (m/N or rad/(N·m) per entry, rows and columns in the order of those DOFs)."""

    modes: RealModes
    static_flexibility: np.ndarray | None = None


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
    default :class:`~slabtrack.modal.factor.ShiftFactor` of the sparse K, M.  With a ``factor`` the
    block Lanczos only needs ``M @ X`` and ``M.shape`` (e.g. a structured operator,
    :mod:`slabtrack.modal.reduced`) and K may be None; the ARPACK variant needs the matrices.

    Per slice: place the shift (:func:`_next_shift`), factorise, size the run (:func:`_slice_size`),
    run the Lanczos kernel (:mod:`slabtrack.modal.lanczos`), check the Sturm count below the shift,
    store the new modes (:func:`_store_slice`) and update the density estimate."""
    n = M.shape[0]
    if factor is not None and lanczos != "block":
        raise ValueError("a factor factory needs lanczos='block'")
    if factor is None and K is None:
        raise ValueError("K is needed without a factor factory")
    make = factor if factor is not None else lambda s: ShiftFactor(K, M, s, backend)
    top = make(lam_max)
    nu_total, top_nnz, top_backend = top.nu, top.nnz, top.backend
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
        sigma, density = _next_shift(j, upper, lam_max, remaining, per_slice, density)
        t_fac = time.perf_counter()
        fac = make(sigma)
        t_fac = time.perf_counter() - t_fac
        t_lan = time.perf_counter()
        need_below = fac.nu - found_below  # eigenvalues in (upper, σ) still to find
        k = _slice_size(j, need_below, sigma, upper, lam_max, remaining, per_slice, n)
        if lanczos == "block":
            w, V, r = block_lanczos(K, M, fac, sigma, need_below, sigma - upper if j > 0 else None, k, tol)
            hi = sigma + r
        else:
            w, V, _lo, hi = arpack_slice(K, M, fac, sigma, upper, k, tol, first=j == 0)
        hi = min(hi, lam_max)
        new = w <= hi if j == 0 else (w > upper) & (w <= hi)
        n_new_below = int(np.count_nonzero(new & (w < sigma)))
        if drop_slice is not None and j == drop_slice:
            new[:] = False
            n_new_below = 0
        _check_count_below(found_below + n_new_below, fac.nu, sigma)
        n_new = int(new.sum())
        slices.append({
            "sigma": sigma, "f_hz": math.sqrt(max(sigma, 0.0)) / (2 * math.pi), "k": k, "nu": fac.nu,
            "n_new": n_new, "factor_nnz": fac.nnz, "backend": fac.backend,
            "time_factor_s": t_fac, "time_lanczos_s": time.perf_counter() - t_lan,
        })
        fac.free()
        del fac
        if found_below + n_new > nu_total:
            raise NumericalCheckError("Sturm count", f"more modes found ({found_below + n_new}) than counted ({nu_total})")
        if n_new:
            _store_slice(Phi, vals, M, w[new], V[:, new], found_below, prev_start, seed=j)
            prev_start = found_below
            density = _slice_density(w[new], upper, density)
        del V
        found_below += n_new
        upper = hi if np.isfinite(hi) else lam_max
        if progress is not None:
            progress(n_new)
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


def _next_shift(
    j: int, upper: float, lam_max: float, remaining: int, per_slice: int, density: float | None
) -> tuple[float, float | None]:
    """Shift σ of slice ``j`` and the mode density (per unit λ) it was placed with: about half a slice
    above the trusted upper bound of the slices so far (module doc, Slicing)."""
    if j == 0:
        # Just below zero: the nearest modes of the shift are the lowest ones.
        return -1e-3 * lam_max, density
    if density is None or density <= 0:
        density = remaining / max(lam_max - upper, 1.0)
    half = 0.5 * per_slice / density
    sigma = upper + half
    if remaining <= 1.3 * per_slice or sigma >= lam_max:
        # Last slice: shift mid-way in the gap to λ_max; the k nearest are exactly the gap.
        sigma = 0.5 * (upper + lam_max)
    return sigma, density


def _slice_size(
    j: int, need_below: int, sigma: float, upper: float, lam_max: float, remaining: int, per_slice: int, n: int
) -> int:
    """Number k of eigenvalues nearest σ that slice ``j`` asks its Lanczos run for."""
    if j == 0:
        k = min(remaining, per_slice)
    else:
        # below σ: need_below; above σ within the same distance: about as many (density ratio).
        k = need_below + max(need_below, 10) + 10
        if sigma > upper + 0.5 * (lam_max - upper) - 1e-12 * lam_max:
            k = max(k, remaining + 5)
    return int(min(max(k, 1), n - 2))


def _check_count_below(n_found: int, nu: int, sigma: float) -> None:
    """The modes accepted below σ must be exactly the ν(σ) of the inertia of K − σM."""
    if n_found != nu:
        raise NumericalCheckError(
            "Sturm count",
            f"{n_found} modes found below σ = {sigma:.6g} (f = "
            f"{math.sqrt(max(sigma, 0)) / 2 / math.pi:.1f} Hz) but the inertia of K − σM counts {nu}",
        )


def _store_slice(
    Phi: np.ndarray, vals: np.ndarray, M: Any, w_new: np.ndarray, V_new: np.ndarray, start: int,
    prev_start: int, seed: int,
) -> None:
    """Write a slice's new modes into ``vals``/``Phi`` from column ``start`` on."""
    n_new = w_new.size
    vals[start : start + n_new] = w_new
    Vn = V_new
    if prev_start < start:
        # Modes of adjacent slices come from different factorisations: their cross products
        # are ≈ solve error / relative gap (≈ 10⁻⁹), largest next to the shared boundary.
        # One M-orthogonalisation against the previous slice removes them (non-adjacent
        # slices are far apart in λ; ΦᵀMΦ = I is checked at the end).
        P = Phi[:, prev_start:start]
        Vn = Vn - P @ (P.T @ (M @ Vn))
        Vn, _ = m_orthonormalise(Vn, M, np.random.default_rng(seed))
    Phi[:, start : start + n_new] = Vn


def _slice_density(wn: np.ndarray, upper: float, density: float | None) -> float | None:
    """Mode density (per unit λ) from the new modes of a slice; the previous estimate if they give none."""
    span = float(wn.max() - max(wn.min(), upper if np.isfinite(upper) else wn.min()))
    if wn.size > 1 and span > 0:
        return (wn.size - 1) / span
    return density
