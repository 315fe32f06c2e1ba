"""Real modes of long track models by Craig–Bampton component mode synthesis (CMS).

Why: the 3D reference track (≈2·10⁵ DOFs) has ≈3.5·10³ modes below 1.5 × 1000 Hz.  Global
shift-invert Lanczos needs ≈2.5 solves with the full factor per mode (≈0.09 s each on the project
machine), i.e. ≥ 15 min.  The track is a long strip whose panels are joined only by the roadbed and
the rails, so cutting it across at the panel joints leaves small interfaces, and the substructures
between joints are translated copies of each other: their modes are computed once.

Method (Craig & Bampton 1968; one level of the AMLS idea, Bennighof & Lehoucq 2004):

1. **Partition.**  DOFs are grouped by the x of their node (``cuts``: ascending positions).  The
   interface Γ is a vertex separator of the sparsity graph of K + M: for every pair of adjacent groups
   the smaller of the two sets of endpoints of the crossing couplings is moved to Γ, so interior DOFs
   of different groups never couple.
2. **Substructures.**  For each group s with interior DOFs I_s: fixed-interface modes
   ``K_ss Φ_s = M_ss Φ_s diag(μ_s)`` for μ ≤ (2π ``sub_f_max_hz``)² (spectrum slicing with its
   own Sturm check, :func:`slabtrack.modal.real.real_modes`) and the static constraint modes
   ``Ψ_s = −K_ss⁻¹ K_sΓ``.  Groups whose K_ss, M_ss, K_sΓ, M_sΓ are equal (up to round-off) to an
   earlier group's reuse its Φ_s, μ_s and Ψ_s.
3. **Reduced model.**  ``q = T [η; q_Γ]`` with ``q_I_s = Φ_s η_s + Ψ_s q_Γ``.  Then
   ``TᵀKT = diag(μ) ⊕ K̂_ΓΓ`` (no η–Γ coupling: CB property) and ``TᵀMT`` = I on η with the coupling
   blocks ``Φ_sᵀ(M_ss Ψ_s + M_sΓ)``.  Its modes up to f_max are Ritz pairs of the full problem
   (eigenvalues are upper bounds), expanded, Φ = T X.  Small reduced models are solved dense
   (structured standard form, LAPACK ``syevr``); larger ones by spectrum slicing in the reduced
   space (the block Lanczos driver of :mod:`slabtrack.modal.real`), with K_r − σM_r factorised
   through its Schur complement on Γ (η eliminated: D = diag(μ − σ) is diagonal) and the Sturm
   count from Haynsworth's inertia additivity, ν = #(μ < σ) + ν(S(σ)) (:class:`slabtrack.modal.reduced.SchurShiftFactor`).
4. **Checks.**  ΦᵀMΦ = I holds by construction (each substructure basis gets a Rayleigh–Ritz step
   that makes it exactly M_ss-orthonormal with diagonal K_ss projection; checked at the end).  Completeness: the number of
   Ritz values below (2π f_check)² must equal the Sturm count ν of the *full* K − λM there (one
   factorisation) — up to a tolerance: Ritz values are upper bounds, so a mode just below f_check may
   be represented just above it; the check requires ν(f_check) Ritz values below f_check·(1 + tol).
   Accuracy: relative residuals ‖Kφ − λMφ‖/‖Kφ‖ of a sample of modes are reported in ``meta``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.errors import NumericalCheckError
from slabtrack.fe.model import Track3DParts
from slabtrack.modal.factor import ShiftFactor
from slabtrack.modal.real import RealModes, SolvedModes, check_m_orthonormal, real_modes
from slabtrack.modal.reduced import Component, ReducedModel, reduced_modes_dense, reduced_modes_sliced
from slabtrack.modal.store import SubstructureStore

#: Reduced models up to this many DOFs are solved dense (LAPACK ``syevr`` of the standard form, O(N³));
#: larger ones by spectrum slicing with Schur-complement factorisations (:func:`slabtrack.modal.reduced.reduced_modes_sliced`,
#: ≈ O(N·m)).  Measured crossover (one BLAS thread, modes to 1500 Hz): N = 3133 dense 6.5 s / sliced
#: 9 s, N = 4314 20 s / 16 s, N = 6191 62 s / 34 s, N = 9171 (0.22 m track) 307 s / 63 s.
DENSE_REDUCED_MAX = 4000
REDUCED_LANCZOS_TOL = 1e-11
#: Automatic cuts (:func:`cuts_per_panel`): shell panels are cut into equal parts of at most about this many DOFs
#: of the solved model.  Why: a substructure's spectrum slicing costs ≈ n·m² (m ∝ n modes below the cutoff), the
#: reduced model only grows with the interface.  Measured at the reference mesh (one parity class, one core): a
#: 19 300-DOF panel substructure (589 modes to 3 kHz) takes 17–18 s, each of its two 9 700-DOF halves 4.7–5.8 s;
#: three parts per panel gain little more (class 34 → 32 s, the reduced solve 5 → 10 s).
SUBSTRUCTURE_DOFS = 12_000
#: Lanczos tolerance of the substructure modes (at least; the reduced solve keeps its own, tighter one).  Why:
#: they only span the Ritz space, whose error (≈ 10⁻³ at fmax) is set by the substructure cutoff, and the
#: Rayleigh–Ritz step makes each basis exactly M_ss-orthonormal anyway.  Measured at the reference mesh (class
#: y+x+, two cuts per panel): 10⁻¹⁰ → 10⁻⁶ takes the substructures from 28.0 to 20.5 s and moves the class's
#: frequencies by ≤ 1.5·10⁻¹⁰ (a panel substructure alone: eigenvalues 1.6·10⁻¹⁰, residuals ≤ 2.7·10⁻⁴).
SUBSTRUCTURE_LANCZOS_TOL = 1e-6
#: Substructures up to this many DOFs are solved dense (LAPACK), larger ones by spectrum slicing.  Measured (one
#: core, modes to 3 kHz, 0.22 m class y+x+): 1 276 DOFs 0.50 s dense / 0.55 s sliced, 2 522 DOFs 3.45 / 1.31 s,
#: 4 965 DOFs 31.4 / 4.5 s (dense ∝ n³).
SUBSTRUCTURE_DENSE_MAX = 1500


def interface_mask(pattern: sp.spmatrix, group: np.ndarray) -> np.ndarray:
    """Vertex separator of the symmetric sparsity ``pattern`` between the DOF groups ``group``.

    For couplings between adjacent groups (g, g+1) the smaller endpoint set is marked; couplings that
    skip a group mark both endpoints.  No unmarked DOF then couples to an unmarked DOF of another
    group."""
    coo = sp.coo_matrix(pattern)
    i, j = coo.row, coo.col
    gi, gj = group[i], group[j]
    mask = np.zeros(group.size, dtype=bool)
    far = np.abs(gi - gj) > 1
    mask[i[far]] = True
    mask[j[far]] = True
    adj = gj == gi + 1  # each symmetric pair once
    for g in np.unique(gi[adj]):
        sel = adj & (gi == g)
        left, right = np.unique(i[sel]), np.unique(j[sel])
        mask[left if left.size <= right.size else right] = True
    return mask


def _same(a: sp.spmatrix, b: sp.spmatrix, rtol: float = 1e-10) -> bool:
    """Equal up to round-off (the sparsity patterns may differ by explicit zeros)."""
    if a.shape != b.shape:
        return False
    scale = max(float(abs(a).max()), 1e-300)
    d = abs(sp.csr_matrix(a) - sp.csr_matrix(b))
    return bool(d.nnz == 0 or d.max() <= rtol * scale)


def cms_modes(K: sp.spmatrix, M: sp.spmatrix, dof_x: np.ndarray, cuts: np.ndarray, f_max_hz: float,
              f_check_hz: float, **options: Any) -> RealModes:
    """The Ritz modes of :func:`cms_solve` (same parameters, without ``flexibility_dofs``)."""
    return cms_solve(K, M, dof_x, cuts, f_max_hz, f_check_hz, **options).modes


def cms_solve(
    K: sp.spmatrix,
    M: sp.spmatrix,
    dof_x: np.ndarray,
    cuts: np.ndarray,
    f_max_hz: float,
    f_check_hz: float,
    *,
    sub_f_max_hz: float | None = None,
    check_tolerance: float = 0.01,
    dense_reduced_max: int = DENSE_REDUCED_MAX,
    sub_dense_max: int = SUBSTRUCTURE_DENSE_MAX,
    modes_per_slice: int = 300,
    tol: float = 1e-10,
    residual_sample: int = 48,
    progress: Callable[[int], None] | None = None,
    progress_total: Callable[[int], None] | None = None,
    store: SubstructureStore | None = None,
    flexibility_dofs: np.ndarray | None = None,
) -> SolvedModes:
    """Ritz approximations of all modes with f ≤ ``f_max_hz`` by Craig–Bampton CMS (module doc).

    ``f_check_hz`` ≤ ``f_max_hz``: the frequency of interest (the complex cutoff); the completeness
    check (Sturm count of the full model) is made there and the returned ``lambda_max`` /
    ``sturm_count`` refer to it.  ``sub_f_max_hz``: cutoff of the fixed-interface substructure modes
    (default 2 × ``f_check_hz``).  Completeness: at least ν(f_check) Ritz values must lie below
    f_check·(1 + ``check_tolerance``), else :class:`NumericalCheckError` (raise ``sub_f_max_hz``).
    ``tol``: the Lanczos tolerance (of the substructures at least :data:`SUBSTRUCTURE_LANCZOS_TOL`).
    The reduced model (N = n_η + n_Γ DOFs) is solved dense for N ≤ ``dense_reduced_max``
    (:func:`slabtrack.modal.reduced.reduced_modes_dense`), else by spectrum slicing with
    Schur-complement shift factorisations (:func:`slabtrack.modal.reduced.reduced_modes_sliced`).
    ``store``: fixed-interface modes shared with other solves of the same basis (:class:`SubstructureStore`).
    ``flexibility_dofs``: also K⁻¹ at these DOFs, exactly, from the substructure factorisations the constraint
    modes need (:func:`_static_flexibility`).

    Returns
    -------
    SolvedModes
        The Ritz modes (``lambda_max``/``sturm_count`` at ``f_check_hz``; figures of the solve in their
        ``meta``) and, for ``flexibility_dofs``, K⁻¹ there (m/N, rad/(N·m)), else None."""
    t0 = time.perf_counter()
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    n = K.shape[0]
    if dof_x.shape != (n,):
        raise ValueError("dof_x must give one x per DOF")
    if not (0 < f_check_hz <= f_max_hz):
        raise ValueError("need 0 < f_check_hz ≤ f_max_hz")
    lam_max = (2 * math.pi * f_max_hz) ** 2
    lam_check = (2 * math.pi * f_check_hz) ** 2
    f_sub = 2.0 * f_check_hz if sub_f_max_hz is None else float(sub_f_max_hz)
    flex_dofs = None if flexibility_dofs is None else np.asarray(flexibility_dofs, dtype=np.int64)
    red, G, pieces = _craig_bampton(K, M, dof_x, cuts, f_sub, sub_dense_max=sub_dense_max,
                                    modes_per_slice=modes_per_slice, tol=max(tol, SUBSTRUCTURE_LANCZOS_TOL),
                                    store=store, flex_dofs=flex_dofs)
    flexibility = None if flex_dofs is None else _static_flexibility(flex_dofs, G, pieces, red.Kgg)
    del pieces
    comps, eta_off, N = red.comps, red.eta_off, red.shape[0]
    m_sub = np.diff(eta_off)
    t_sub = time.perf_counter() - t0
    if N <= dense_reduced_max:
        omega2, X = reduced_modes_dense(red, lam_max)
        red_slices: list = []
        if progress_total is not None:
            progress_total(int(omega2.size))
        if progress is not None:
            progress(int(omega2.size))
    else:
        # A tighter Lanczos tolerance than the substructures' (solves here are cheap): eigenvectors of
        # close modes must not mix, or the mirror symmetry the complex step splits on is lost.
        omega2, X, red_slices = reduced_modes_sliced(red, lam_max, modes_per_slice=modes_per_slice,
                                                      tol=min(tol, REDUCED_LANCZOS_TOL), progress=progress,
                                                      progress_total=progress_total)
    red.Kgg = red.Mgg = None  # the expansion below needs the substructure bases only
    t_red = time.perf_counter() - t0 - t_sub

    # ---- completeness at f_check, before the expansion (module doc, Checks; peak memory)
    nu_check, n_strict, t_sturm = _check_complete(K, M, omega2, lam_check, f_check_hz, f_sub, check_tolerance)
    # ---- expansion Φ = T X
    ts = time.perf_counter()
    Phi = _expand(n, G, red, X)
    del X
    t_exp = time.perf_counter() - ts

    orth_err = check_m_orthonormal(Phi, M, 1e-6)
    residuals = _relative_residuals(K, M, Phi, omega2, lam_check, residual_sample)
    meta: dict[str, Any] = {
        "method": "cms",
        "n_substructures": len(comps),
        "n_computed_substructures": sum(c.reused_from is None and not c.from_store for c in comps),
        "n_stored_substructures": sum(c.from_store for c in comps),
        "substructure_modes": m_sub.tolist(),
        "substructure_dofs": [int(c.interior.size) for c in comps],
        "n_interface_dofs": int(G.size),
        "n_reduced_dofs": int(N),
        "f_substructure_hz": f_sub,
        "f_check_hz": f_check_hz,
        "sturm_count_check": nu_check,
        "ritz_count_below_check": n_strict,
        "orthonormality_error": orth_err,
        "check_tolerance": check_tolerance,
        "ritz_count_max": int(omega2.size),
        "reduced_solver": "dense" if N <= dense_reduced_max else "sliced",
        "residual_max_below_check": float(residuals.max(initial=0.0)),
        "time_substructures_s": t_sub,
        "time_reduced_s": t_red,
        "time_expansion_s": t_exp,
        "time_sturm_s": t_sturm,
        "reduced_slices": red_slices,
    }
    return SolvedModes(RealModes(omega2, Phi, lam_check, nu_check, meta=meta), flexibility)


def _check_complete(K: sp.csr_matrix, M: sp.csr_matrix, omega2: np.ndarray, lam_check: float, f_check_hz: float,
                    f_sub: float, check_tolerance: float) -> tuple[int, int, float]:
    """The Sturm count ν of the full K − λM at f_check against the Ritz values: (ν, Ritz values strictly
    below, seconds).  Factorised before the expansion so that the factor (≈ 1–2 GB at the reference mesh)
    never coexists with the full Φ (peak memory)."""
    ts = time.perf_counter()
    fac = ShiftFactor(K, M, lam_check)
    nu_check = fac.nu
    fac.free()
    del fac
    t_sturm = time.perf_counter() - ts
    # Ritz values are upper bounds (k-th Ritz value ≥ k-th eigenvalue), so "no missed mode" means:
    # at least ν(f_check) Ritz values lie below f_check·(1 + check_tolerance).
    n_check = int(np.count_nonzero(omega2 < lam_check * (1.0 + check_tolerance) ** 2))
    if n_check < nu_check:
        raise NumericalCheckError(
            "Sturm count",
            f"CMS found {n_check} modes below {f_check_hz * (1 + check_tolerance):.6g} Hz but the inertia of "
            f"the full K − λM counts {nu_check} below {f_check_hz:.6g} Hz; raise modal.cms_mode_factor "
            f"(substructure modes now up to {f_sub:.6g} Hz)",
        )
    return nu_check, int(np.count_nonzero(omega2 < lam_check)), t_sturm


def _craig_bampton(
    K: sp.csr_matrix, M: sp.csr_matrix, dof_x: np.ndarray, cuts: np.ndarray, f_sub: float, *,
    sub_dense_max: int, modes_per_slice: int, tol: float, store: SubstructureStore | None = None,
    flex_dofs: np.ndarray | None = None,
) -> tuple[ReducedModel, np.ndarray, list]:
    """Steps 1–3 of the module doc: partition, substructure modes (Craig & Bampton 1968), reduced
    model.  Returns the reduced model, the interface DOFs Γ (full numbering) and, for ``flex_dofs``, the
    substructure pieces of K⁻¹ there (:func:`_flexibility_piece`)."""
    cuts = np.sort(np.asarray(cuts, dtype=float))
    # Nodes exactly on a cut belong to the group to its right (one side for every part of the mesh).
    group = np.searchsorted(cuts, dof_x + 1e-9 * max(1.0, float(np.ptp(dof_x))), side="left")
    pattern = (abs(K) + abs(M)).tocsr()
    iface = interface_mask(pattern, group)
    G = np.flatnonzero(iface)

    K_cols_G = K[:, G].tocsr()
    M_cols_G = M[:, G].tocsr()
    comps: list[Component] = []
    pieces: list = []
    keys: list[tuple[sp.spmatrix, ...]] = []
    for g in np.unique(group):
        ts = time.perf_counter()
        interior = np.flatnonzero((group == g) & ~iface)
        if interior.size == 0:
            continue
        Kss = K[interior][:, interior].tocsc()
        Mss = M[interior][:, interior].tocsc()
        KsG_all = K_cols_G[interior]
        MsG_all = M_cols_G[interior]
        gamma = np.unique(np.concatenate([KsG_all.indices, MsG_all.indices]))
        KsG = KsG_all[:, gamma].tocsc()
        MsG = MsG_all[:, gamma].tocsc()
        key = (Kss, Mss, KsG, MsG)
        src = next((k for k, other in enumerate(keys)
                    if all(_same(a, b) for a, b in zip(key, other, strict=True))), None)
        keys.append(key)
        if src is not None:
            c = comps[src]
            comps.append(Component(interior, gamma, c.mu, c.Phi, c.Psi, c.K_hat, c.M_hat, c.M_eta_gamma,
                                    reused_from=src, time_s=time.perf_counter() - ts))
            if flex_dofs is not None:  # its own rows of K_ss⁻¹: the original's where they sit alike
                pieces.append(_flexibility_piece(None, interior, c.Psi, gamma, flex_dofs, pieces[src], (Kss, Mss)))
            continue
        # The loose check here is a sanity check only: the Rayleigh–Ritz step below makes the
        # substructure basis exactly M_ss-orthonormal, which the reduced model assumes (M_ηη = I).
        skey = None if store is None else store.key(Kss, Mss, (f_sub, tol, modes_per_slice, sub_dense_max))
        hit = None if store is None else store.get(skey)
        if hit is None:
            sub = real_modes(Kss, Mss, f_sub, modes_per_slice=modes_per_slice, tol=tol, orth_tol=1e-3,
                             dense_max_dofs=sub_dense_max)
            mu_s, Phi_s = _rayleigh_ritz(Kss, Mss, sub.Phi)
            if store is not None:
                store.put(skey, mu_s, Phi_s)
        else:
            mu_s, Phi_s = hit
        fac = ShiftFactor(Kss, Mss, 0.0)  # K_ss is definite: the interface is held
        Psi = -np.asarray(fac.solve(np.asarray(KsG.toarray())))
        if Psi.ndim == 1:
            Psi = Psi[:, None]
        if flex_dofs is not None:
            pieces.append(_flexibility_piece(fac, interior, Psi, gamma, flex_dofs))
        fac.free()
        MPsi = Mss @ Psi
        K_hat = np.asarray(KsG.T @ Psi)  # K_Γs Ψ (plus K_ΓΓ later)
        K_hat = 0.5 * (K_hat + K_hat.T)
        MsG_d = np.asarray(MsG.toarray())
        cross = Psi.T @ MsG_d
        M_hat = Psi.T @ MPsi + cross + cross.T
        M_eta_gamma = Phi_s.T @ (MPsi + MsG_d)
        comps.append(Component(interior, gamma, mu_s, Phi_s, Psi, K_hat, M_hat, M_eta_gamma,
                                time_s=time.perf_counter() - ts, from_store=hit is not None))

    del keys, K_cols_G, M_cols_G

    # ---- reduced model: [η_1, …, η_S, q_Γ]
    m_sub = np.array([c.mu.size for c in comps], dtype=np.int64)
    eta_off = np.concatenate([[0], np.cumsum(m_sub)])
    Kgg = np.asarray(K[G][:, G].toarray())
    Mgg = np.asarray(M[G][:, G].toarray())
    for c in comps:
        ix = np.ix_(c.gamma, c.gamma)
        Kgg[ix] += c.K_hat
        Mgg[ix] += c.M_hat
    Kgg = 0.5 * (Kgg + Kgg.T)
    Mgg = 0.5 * (Mgg + Mgg.T)
    mu = np.concatenate([c.mu for c in comps])
    return ReducedModel(mu, comps, eta_off, Kgg, Mgg), G, [p for p in pieces if p is not None]


def _flexibility_piece(fac: ShiftFactor | None, interior: np.ndarray, Psi: np.ndarray, gamma: np.ndarray,
                       flex_dofs: np.ndarray, like: tuple | None = None, matrices: tuple | None = None) -> tuple | None:
    """A substructure's part of K⁻¹ at the ``flex_dofs`` inside it: (those DOFs, K_ss⁻¹ there, their rows
    of Ψ_s, the Γ positions of Ψ_s's columns, their interior positions); None if it holds none.  A copy (``like``:
    its original's piece) takes the original's K_ss⁻¹ block if its DOFs sit alike, else factorises ``matrices``."""
    loc = np.flatnonzero(np.isin(interior, flex_dofs))  # interior is ascending
    if loc.size == 0:
        return None
    if like is not None and np.array_equal(like[4], loc):
        return interior[loc], like[1], Psi[loc], gamma, loc
    own = ShiftFactor(*matrices, 0.0) if fac is None else None
    unit = np.zeros((interior.size, loc.size))
    unit[loc, np.arange(loc.size)] = 1.0
    Y = np.asarray((own if fac is None else fac).solve(unit)).reshape(interior.size, loc.size)[loc]
    if own is not None:
        own.free()
    return interior[loc], 0.5 * (Y + Y.T), Psi[loc], gamma, loc


def _static_flexibility(flex_dofs: np.ndarray, G: np.ndarray, pieces: list, S: np.ndarray) -> np.ndarray:
    """K⁻¹ at ``flex_dofs`` (ascending) from the Craig–Bampton partition, exactly: with the interior I, the
    interface Γ and Ψ = −K_II⁻¹K_IΓ, K⁻¹ = diag(K_II⁻¹, 0) + [Ψ; I] S⁻¹ [Ψ; I]ᵀ, S = K_ΓΓ + K_ΓI Ψ the
    condensed interface stiffness (``S`` = K̂_ΓΓ of the reduced model; K_II block diagonal over the substructures).
    Why: the substructure factorisations exist for Ψ anyway, so K⁻¹ at the rail DOFs costs a few solves."""
    n_f = flex_dofs.size
    F = np.zeros((n_f, n_f))
    P = np.zeros((n_f, G.size))  # rows of [Ψ; I] at the DOFs
    for rows, Y, Psi_rows, gamma, _ in pieces:
        ix = np.searchsorted(flex_dofs, rows)
        F[np.ix_(ix, ix)] += Y
        P[np.ix_(ix, gamma)] = Psi_rows
    on_gamma = np.isin(flex_dofs, G)
    P[np.flatnonzero(on_gamma), np.searchsorted(G, flex_dofs[on_gamma])] = 1.0
    W = la.solve_triangular(la.cholesky(S, lower=True), P.T, lower=True)  # L⁻¹ Pᵀ, S = L Lᵀ
    F += W.T @ W
    return 0.5 * (F + F.T)


def _expand(n: int, G: np.ndarray, red: ReducedModel, X: np.ndarray, block_bytes: int = 1 << 27) -> np.ndarray:
    """Full-space Ritz vectors Φ = T X (T: the Craig–Bampton transformation), n × m.

    Written column block by column block (each product ≤ ``block_bytes``): a whole-width
    ``c.Phi @ X_η + c.Psi @ X_Γ`` would hold three n_s × m temporaries next to Φ (≈ 3 GB for a
    panel substructure of the reference mesh).  Each component's bases are dropped once it is
    expanded, so a substructure's modes are freed when every copy that reuses them is done."""
    comps, eta_off, n_eta = red.comps, red.eta_off, red.n_eta
    m = X.shape[1]
    Phi = np.empty((n, m))
    Phi[G] = X[n_eta:]
    for k, c in enumerate(comps):
        X_eta = X[eta_off[k] : eta_off[k + 1]]
        X_gamma = X[n_eta + c.gamma]
        step = max(1, min(m, block_bytes // (8 * max(1, c.interior.size))))
        for j0 in range(0, m, step):
            j1 = min(m, j0 + step)
            block = c.Phi @ X_eta[:, j0:j1]
            block += c.Psi @ X_gamma[:, j0:j1]
            Phi[c.interior, j0:j1] = block
        c.Phi = c.Psi = c.M_eta_gamma = None
    return Phi


def _rayleigh_ritz(K: sp.spmatrix, M: sp.spmatrix, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rayleigh–Ritz on span(V): (μ, Φ) with ΦᵀMΦ = I and ΦᵀKΦ = diag(μ) to round-off (spectrum
    slicing leaves ≈ 10⁻⁹ cross products between modes of different slices)."""
    G = V.T @ (M @ V)
    R = la.cholesky(0.5 * (G + G.T), lower=False)
    W = la.solve_triangular(R, V.T, trans="T", lower=False).T  # V R⁻¹
    H = W.T @ (K @ W)
    mu, Q = la.eigh(0.5 * (H + H.T))
    return mu, W @ Q


def _relative_residuals(K: sp.spmatrix, M: sp.spmatrix, Phi: np.ndarray, lam: np.ndarray, lam_check: float,
                        sample: int) -> np.ndarray:
    """‖D(Kφ − λMφ)‖/‖DKφ‖ for ``sample`` modes below ``lam_check`` (evenly spread, always the top
    one), D = diag(K)^(-1/2): the Jacobi scaling makes translations and rotations comparable."""
    below = np.flatnonzero(lam < lam_check)
    if below.size == 0 or sample <= 0:
        return np.zeros(0)
    pick = np.unique(np.linspace(0, below.size - 1, min(sample, below.size)).round().astype(int))
    idx = below[pick]
    P = Phi[:, idx]
    D = 1.0 / np.sqrt(np.maximum(np.abs(K.diagonal()), 1e-300))[:, None]
    KP = D * (K @ P)
    R = KP - D * (M @ P) * lam[idx]
    return np.linalg.norm(R, axis=0) / np.maximum(np.linalg.norm(KP, axis=0), 1e-300)


def cuts_per_panel(parts: Track3DParts, dof_xs: list[np.ndarray], requested: int | None = None) -> int:
    """Substructures per shell panel: ``requested``, or (None) enough that no substructure of the solved
    models (``dof_xs``: the ``dof_x`` of each, e.g. of each parity class) holds more than
    :data:`SUBSTRUCTURE_DOFS` DOFs (at most 8)."""
    if requested is not None:
        return int(requested)
    joints = track_cuts(parts, 1)
    largest = max((int(np.histogram(np.asarray(x, dtype=float), bins=joints)[0].max(initial=0)) for x in dof_xs),
                  default=0)
    return int(np.clip(math.ceil(largest / SUBSTRUCTURE_DOFS), 1, 8))


def track_cuts(parts: Track3DParts, per_panel: int = 1) -> np.ndarray:
    """Cut positions of a ``track3d`` model: every panel joint of the shell zone, its two ends
    included (the beam zones are one substructure each), and ``per_panel`` − 1 equally spaced cuts
    inside each shell panel (``per_panel`` substructures per panel)."""
    if per_panel < 1:
        raise ValueError("per_panel must be ≥ 1")
    lay = parts.layout
    x0s = np.asarray(lay.panel_x0, dtype=float)
    xs0, xs1 = lay.shell_x
    Lp = float(lay.panel_length)
    joints = np.concatenate([x0s, [x0s[-1] + Lp]])
    tol = 1e-6
    joints = joints[(joints >= xs0 - tol) & (joints <= xs1 + tol)]
    inner = (joints[:-1, None] + Lp * np.arange(1, per_panel)[None, :] / per_panel).ravel()
    return np.sort(np.concatenate([joints, inner]))
