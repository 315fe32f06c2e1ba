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
   count from Haynsworth's inertia additivity, ν = #(μ < σ) + ν(S(σ)) (:class:`_SchurShiftFactor`).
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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.errors import NumericalCheckError
from slabtrack.fe.model import Track3DParts
from slabtrack.modal.factor import ShiftFactor
from slabtrack.modal.real import RealModes, check_m_orthonormal, real_modes, sliced_modes

#: Reduced models up to this many DOFs are solved dense (LAPACK ``syevr`` of the standard form, O(N³));
#: larger ones by spectrum slicing with Schur-complement factorisations (:func:`_reduced_modes_sliced`,
#: ≈ O(N·m)).  Measured crossover (one BLAS thread, modes to 1500 Hz): N = 3133 dense 6.5 s / sliced
#: 9 s, N = 4314 20 s / 16 s, N = 6191 62 s / 34 s, N = 9171 (0.22 m track) 307 s / 63 s.
DENSE_REDUCED_MAX = 4000
REDUCED_LANCZOS_TOL = 1e-11


@dataclass
class _Component:
    interior: np.ndarray  # reduced DOF numbers of the interior
    gamma: np.ndarray  # positions in the interface list Γ of the interface DOFs it couples to
    mu: np.ndarray  # fixed-interface eigenvalues
    Phi: np.ndarray | None  # (n_s, m_s) fixed-interface modes (M_ss-orthonormal); None once expanded
    Psi: np.ndarray | None  # (n_s, |γ|) constraint modes
    K_hat: np.ndarray  # (|γ|, |γ|) contribution to K̂_ΓΓ
    M_hat: np.ndarray  # (|γ|, |γ|) contribution to M̂_ΓΓ
    M_eta_gamma: np.ndarray | None  # (m_s, |γ|)
    reused_from: int | None = None
    time_s: float = 0.0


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


def cms_modes(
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
    sub_dense_max: int = 4000,
    modes_per_slice: int = 300,
    tol: float = 1e-10,
    residual_sample: int = 48,
    progress: Callable[[int], None] | None = None,
    progress_total: Callable[[int], None] | None = None,
) -> RealModes:
    """Ritz approximations of all modes with f ≤ ``f_max_hz`` by Craig–Bampton CMS (module doc).

    ``f_check_hz`` ≤ ``f_max_hz``: the frequency of interest (the complex cutoff); the completeness
    check (Sturm count of the full model) is made there and the returned ``lambda_max`` /
    ``sturm_count`` refer to it.  ``sub_f_max_hz``: cutoff of the fixed-interface substructure modes
    (default 2 × ``f_check_hz``).  Completeness: at least ν(f_check) Ritz values must lie below
    f_check·(1 + ``check_tolerance``), else :class:`NumericalCheckError` (raise ``sub_f_max_hz``).
    The reduced model (N = n_η + n_Γ DOFs) is solved dense for N ≤ ``dense_reduced_max``
    (:func:`_reduced_modes_dense`), else by spectrum slicing with Schur-complement shift
    factorisations (:func:`_reduced_modes_sliced`)."""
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
    red, G = _craig_bampton(K, M, dof_x, cuts, f_sub, sub_dense_max=sub_dense_max,
                            modes_per_slice=modes_per_slice, tol=tol)
    comps, eta_off, N = red.comps, red.eta_off, red.shape[0]
    m_sub = np.diff(eta_off)
    t_sub = time.perf_counter() - t0
    if N <= dense_reduced_max:
        omega2, X = _reduced_modes_dense(red, lam_max)
        red_slices: list = []
        if progress_total is not None:
            progress_total(int(omega2.size))
        if progress is not None:
            progress(int(omega2.size))
    else:
        # A tighter Lanczos tolerance than the substructures' (solves here are cheap): eigenvectors of
        # close modes must not mix, or the mirror symmetry the complex step splits on is lost.
        omega2, X, red_slices = _reduced_modes_sliced(red, lam_max, modes_per_slice=modes_per_slice,
                                                      tol=min(tol, REDUCED_LANCZOS_TOL), progress=progress,
                                                      progress_total=progress_total)
    red.Kgg = red.Mgg = None  # the expansion below needs the substructure bases only
    t_red = time.perf_counter() - t0 - t_sub

    # ---- completeness at f_check: Sturm count of the full model.  Factorised before the expansion so
    # that the factor (≈ 1–2 GB at the reference mesh) never coexists with the full Φ (peak memory).
    ts = time.perf_counter()
    fac = ShiftFactor(K, M, lam_check)
    nu_check = fac.nu
    fac.free()
    del fac
    t_sturm = time.perf_counter() - ts
    # Ritz values are upper bounds (k-th Ritz value ≥ k-th eigenvalue), so "no missed mode" means:
    # at least ν(f_check) Ritz values lie below f_check·(1 + check_tolerance).
    n_check = int(np.count_nonzero(omega2 < lam_check * (1.0 + check_tolerance) ** 2))
    n_strict = int(np.count_nonzero(omega2 < lam_check))
    if n_check < nu_check:
        raise NumericalCheckError(
            "Sturm count",
            f"CMS found {n_check} modes below {f_check_hz * (1 + check_tolerance):.6g} Hz but the inertia of "
            f"the full K − λM counts {nu_check} below {f_check_hz:.6g} Hz; raise modal.cms_mode_factor "
            f"(substructure modes now up to {f_sub:.6g} Hz)",
        )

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
        "n_computed_substructures": sum(c.reused_from is None for c in comps),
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
    return RealModes(omega2, Phi, lam_check, nu_check, meta=meta)


def _craig_bampton(
    K: sp.csr_matrix, M: sp.csr_matrix, dof_x: np.ndarray, cuts: np.ndarray, f_sub: float, *,
    sub_dense_max: int, modes_per_slice: int, tol: float,
) -> tuple[_ReducedModel, np.ndarray]:
    """Steps 1–3 of the module doc: partition, substructure modes (Craig & Bampton 1968), reduced
    model.  Returns the reduced model and the interface DOFs Γ (full numbering)."""
    cuts = np.sort(np.asarray(cuts, dtype=float))
    # Nodes exactly on a cut belong to the group to its right (one side for every part of the mesh).
    group = np.searchsorted(cuts, dof_x + 1e-9 * max(1.0, float(np.ptp(dof_x))), side="left")
    pattern = (abs(K) + abs(M)).tocsr()
    iface = interface_mask(pattern, group)
    G = np.flatnonzero(iface)

    K_cols_G = K[:, G].tocsr()
    M_cols_G = M[:, G].tocsr()
    comps: list[_Component] = []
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
            comps.append(_Component(interior, gamma, c.mu, c.Phi, c.Psi, c.K_hat, c.M_hat, c.M_eta_gamma,
                                    reused_from=src, time_s=time.perf_counter() - ts))
            continue
        # The loose check here is a sanity check only: the Rayleigh–Ritz step below makes the
        # substructure basis exactly M_ss-orthonormal, which the reduced model assumes (M_ηη = I).
        sub = real_modes(Kss, Mss, f_sub, modes_per_slice=modes_per_slice, tol=tol, orth_tol=1e-3,
                         dense_max_dofs=sub_dense_max)
        mu_s, Phi_s = _rayleigh_ritz(Kss, Mss, sub.Phi)
        fac = ShiftFactor(Kss, Mss, 0.0)  # K_ss is definite: the interface is held
        Psi = -np.asarray(fac.solve(np.asarray(KsG.toarray())))
        if Psi.ndim == 1:
            Psi = Psi[:, None]
        fac.free()
        MPsi = Mss @ Psi
        K_hat = np.asarray(KsG.T @ Psi)  # K_Γs Ψ (plus K_ΓΓ later)
        K_hat = 0.5 * (K_hat + K_hat.T)
        MsG_d = np.asarray(MsG.toarray())
        cross = Psi.T @ MsG_d
        M_hat = Psi.T @ MPsi + cross + cross.T
        M_eta_gamma = Phi_s.T @ (MPsi + MsG_d)
        comps.append(_Component(interior, gamma, mu_s, Phi_s, Psi, K_hat, M_hat, M_eta_gamma,
                                time_s=time.perf_counter() - ts))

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
    return _ReducedModel(mu, comps, eta_off, Kgg, Mgg), G


def _expand(n: int, G: np.ndarray, red: _ReducedModel, X: np.ndarray, block_bytes: int = 1 << 27) -> np.ndarray:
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


@dataclass
class _ReducedModel:
    """The Craig–Bampton reduced model in the coordinates [η_1, …, η_S, q_Γ] (Craig & Bampton 1968):

    ``K_r = diag(μ) ⊕ K̂``, ``M_r = [[I, B], [Bᵀ, M̂]]`` with K̂ = ``Kgg``, M̂ = ``Mgg`` (dense
    n_Γ × n_Γ).  B (n_η × n_Γ) is block sparse — component k holds rows ``eta_off[k]:eta_off[k+1]``
    and columns ``comps[k].gamma`` (the dense ``comps[k].M_eta_gamma``) — and is applied block by
    block, never formed (except by the dense solver and :meth:`dense`)."""

    mu: np.ndarray
    comps: list[_Component]
    eta_off: np.ndarray
    Kgg: np.ndarray | None
    Mgg: np.ndarray | None
    n_gamma: int = field(init=False)

    def __post_init__(self) -> None:
        self.n_gamma = int(self.Kgg.shape[0])

    @property
    def n_eta(self) -> int:
        return int(self.eta_off[-1])

    @property
    def shape(self) -> tuple[int, int]:
        N = self.n_eta + self.n_gamma
        return (N, N)

    def B(self, x_gamma: np.ndarray) -> np.ndarray:
        """B x_Γ, (n_Γ, k) → (n_η, k)."""
        out = np.empty((self.n_eta, x_gamma.shape[1]))
        for k, c in enumerate(self.comps):
            out[self.eta_off[k] : self.eta_off[k + 1]] = c.M_eta_gamma @ x_gamma[c.gamma]
        return out

    def Bt(self, x_eta: np.ndarray) -> np.ndarray:
        """Bᵀ x_η, (n_η, k) → (n_Γ, k)."""
        out = np.zeros((self.n_gamma, x_eta.shape[1]))
        for k, c in enumerate(self.comps):
            # c.gamma has no repeated entries, so the fancy-indexed += adds every row once.
            out[c.gamma] += c.M_eta_gamma.T @ x_eta[self.eta_off[k] : self.eta_off[k + 1]]
        return out

    def coupling_dense(self) -> np.ndarray:
        """B as a dense n_η × n_Γ array (dense solver and tests only)."""
        B = np.zeros((self.n_eta, self.n_gamma))
        for k, c in enumerate(self.comps):
            B[self.eta_off[k] : self.eta_off[k + 1], c.gamma] += c.M_eta_gamma
        return B

    def dense(self) -> tuple[np.ndarray, np.ndarray]:
        """K_r, M_r as dense N × N arrays (test reference for small models only)."""
        ne, N = self.n_eta, self.shape[0]
        B = self.coupling_dense()
        Kr = np.zeros((N, N))
        Kr[np.arange(ne), np.arange(ne)] = self.mu
        Kr[ne:, ne:] = self.Kgg
        Mr = np.eye(N)
        Mr[:ne, ne:] = B
        Mr[ne:, :ne] = B.T
        Mr[ne:, ne:] = self.Mgg
        return Kr, Mr

    def mass(self) -> _ReducedMass:
        return _ReducedMass(self)


class _ReducedMass:
    """M_r of a :class:`_ReducedModel` as an operator (``M @ X``, ``shape``): the block Lanczos of
    :func:`slabtrack.modal.real.sliced_modes` needs no more.  Cost per column n_η + 2·nnz(B) + n_Γ²."""

    def __init__(self, red: _ReducedModel):
        self.red = red
        self.shape = red.shape
        self.dtype = np.dtype(float)

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        red, ne = self.red, self.red.n_eta
        X = np.asarray(X, dtype=float)
        X2 = X.reshape(self.shape[0], -1)
        Y = np.empty_like(X2)
        Y[:ne] = X2[:ne] + red.B(X2[ne:])
        Y[ne:] = red.Bt(X2[:ne]) + red.Mgg @ X2[ne:]
        return Y.reshape(X.shape)


class _SchurShiftFactor:
    """K_r − σM_r of a :class:`_ReducedModel` factorised through the Schur complement on Γ.

    ``K_r − σM_r = [[D, −σB], [−σBᵀ, K̂ − σM̂]]``, D = diag(μ − σ).  Eliminating η (D is diagonal)
    leaves ``S(σ) = K̂ − σM̂ − σ² Bᵀ D⁻¹ B`` (n_Γ × n_Γ, dense), formed per component as
    Σ_k M_kᵀ D_k⁻¹ M_k scattered into (γ_k, γ_k) — n_η·|γ_k|² flops instead of n_η·n_Γ² with a dense B
    — and factorised by the Bunch–Kaufman LDLᵀ (LAPACK ``sytrf`` via :func:`scipy.linalg.ldl`).

    * **Inertia** (Haynsworth 1968, inertia additivity of the Schur complement):
      ν(K_r − σM_r) = ν(D) + ν(S) = #(μ < σ) + ν(S), and ν(S) is the number of negative eigenvalues
      of the block-diagonal (1×1 / 2×2) factor of S = L D_S Lᵀ (Sylvester's law of inertia).
    * **Solve**: ``x_Γ = S⁻¹(b_Γ + σBᵀD⁻¹b_η)``, ``x_η = D⁻¹(b_η + σBx_Γ)`` (multi-RHS, BLAS-3
      triangular solves with the LDLᵀ factor).
    * **Stability**: an η with μ_i close to σ puts the large term σ² B_iᵀB_i/(μ_i − σ) into S, and
      x_η,i is then recovered by cancellation: the solve error grows like |σ|/|μ_i − σ|.  The η with
      |μ_i − σ| < ``close_rtol``·|σ| are therefore not eliminated but kept in the factorised block,
      ``[[D_C, −σB_C], [−σB_Cᵀ, S]]`` (S without them), where the pivoting of ``sytrf`` handles them;
      the error growth is then ≤ 1/``close_rtol``.  Inertia additivity holds for this partition
      alike (ν = #(μ_far < σ) + ν of the bordered block).

    Interface of :class:`slabtrack.modal.real.ShiftFactor` (``nu``, ``nnz``, ``backend``,
    ``solve``, ``free``), for :func:`slabtrack.modal.real.sliced_modes`."""

    backend = "schur-ldl"

    def __init__(self, red: _ReducedModel, sigma: float, close_rtol: float = 1e-2):
        self.red = red
        self.sigma = s = float(sigma)
        mu, off, comps, ne = red.mu, red.eta_off, red.comps, red.n_eta
        nG = red.n_gamma
        d = mu - s
        close = np.flatnonzero(np.abs(d) < close_rtol * abs(s))
        far = np.ones(ne, dtype=bool)
        far[close] = False
        dinv = np.zeros(ne)
        dinv[far] = 1.0 / d[far]  # zero on the kept η: B_Fᵀ D_F⁻¹ B_F only
        nc = close.size
        nZ = nc + nG
        A = np.empty((nZ, nZ))
        S = A[nc:, nc:]
        np.subtract(red.Kgg, s * red.Mgg, out=S)
        s2 = s * s
        for k, c in enumerate(comps):
            Mk = c.M_eta_gamma
            W = Mk * dinv[off[k] : off[k + 1], None]
            S[np.ix_(c.gamma, c.gamma)] -= s2 * (Mk.T @ W)
        if nc:
            # the kept η and their coupling −σB_C (rows of B gathered per component)
            A[:nc, :nc] = np.diag(d[close])
            BC = np.zeros((nc, nG))
            owner = np.searchsorted(off, close, side="right") - 1
            for k in np.unique(owner):
                rows = np.flatnonzero(owner == k)
                c = comps[k]
                BC[np.ix_(rows, c.gamma)] = c.M_eta_gamma[close[rows] - off[k]]
            A[:nc, nc:] = -s * BC
            A[nc:, :nc] = -s * BC.T
        lu, dblk, perm = la.ldl(A, lower=True, hermitian=True, overwrite_a=True, check_finite=False)
        del A, S
        n_neg, self._dinv_diag, self._dinv_off = _block_diagonal_inverse(dblk, s)
        self.nu = int(np.count_nonzero(mu[far] < s)) + n_neg
        self.nnz = int(ne + nZ * (nZ + 1) // 2)
        self.n_kept = int(nc)
        self._L = np.ascontiguousarray(lu[perm])  # unit lower triangular: S = Π L D_S Lᵀ Πᵀ
        self._perm = perm
        self._close = close
        self._dinv = dinv

    def _solve_block(self, r: np.ndarray) -> np.ndarray:
        """Solve with the bordered block: x[perm] = L⁻ᵀ D_S⁻¹ L⁻¹ r[perm]."""
        y = la.solve_triangular(self._L, r[self._perm], lower=True, unit_diagonal=True, check_finite=False)
        z = self._dinv_diag[:, None] * y
        z[:-1] += self._dinv_off[:, None] * y[1:]
        z[1:] += self._dinv_off[:, None] * y[:-1]
        z = la.solve_triangular(self._L, z, lower=True, trans="T", unit_diagonal=True, check_finite=False)
        x = np.empty_like(z)
        x[self._perm] = z
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        red, ne, s, close = self.red, self.red.n_eta, self.sigma, self._close
        nc = close.size
        b = np.asarray(b, dtype=float)
        b2 = b.reshape(red.shape[0], -1)
        be, bg = b2[:ne], b2[ne:]
        r = np.empty((nc + red.n_gamma, b2.shape[1]))
        r[:nc] = be[close]
        r[nc:] = bg + s * red.Bt(self._dinv[:, None] * be)
        xz = self._solve_block(r)
        x = np.empty_like(b2)
        x[ne:] = xz[nc:]
        x[:ne] = self._dinv[:, None] * (be + s * red.B(xz[nc:]))
        x[close] = xz[:nc]
        return x.reshape(b.shape)

    def free(self) -> None:
        self._L = self._dinv_diag = self._dinv_off = None


def _block_diagonal_inverse(d: np.ndarray, sigma: float) -> tuple[int, np.ndarray, np.ndarray]:
    """Negative-eigenvalue count and inverse of the block-diagonal (1×1 / 2×2, i.e. tridiagonal)
    factor of a Bunch–Kaufman LDLᵀ.  Returns (ν, diagonal, off-diagonal) of D⁻¹ (also tridiagonal).
    A 2×2 block [[a, b], [b, c]] has one negative eigenvalue if ac − b² < 0, two if ac − b² > 0 and
    a + c < 0."""
    dd = np.diag(d).copy()
    de = np.diag(d, -1).copy()
    two = np.flatnonzero(de != 0)  # first rows of the 2×2 pivots
    one = np.ones(dd.size, dtype=bool)
    one[two] = one[two + 1] = False
    a, c, b = dd[two], dd[two + 1], de[two]
    det = a * c - b * b
    if np.any(dd[one] == 0) or np.any(det == 0):
        raise NumericalCheckError("sturm count", f"singular reduced K − σM at σ = {sigma:.6g}")
    n_neg = int(np.count_nonzero(dd[one] < 0) + np.count_nonzero(det < 0)
                + 2 * np.count_nonzero((det > 0) & (a + c < 0)))
    inv_d = np.zeros_like(dd)
    inv_d[one] = 1.0 / dd[one]
    inv_d[two], inv_d[two + 1] = c / det, a / det
    inv_e = np.zeros_like(de)
    inv_e[two] = -b / det
    return n_neg, inv_d, inv_e


class _MassCholesky:
    """The structured Cholesky factor of M_r = L Lᵀ, ``L = [[I, 0], [Bᵀ, L_g]]`` with
    ``L_g L_gᵀ = M̂ − BᵀB`` (n_Γ × n_Γ; BᵀB = Σ_k M_kᵀM_k scattered into (γ_k, γ_k)), applied by blocks.
    It turns the pencil into the standard form A = L⁻¹K_rL⁻ᵀ (same eigenvalues; X = L⁻ᵀY)."""

    def __init__(self, red: _ReducedModel):
        self.red = red
        G = np.array(red.Mgg, copy=True)
        for c in red.comps:
            G[np.ix_(c.gamma, c.gamma)] -= c.M_eta_gamma.T @ c.M_eta_gamma
        self.Lg = la.cholesky(0.5 * (G + G.T), lower=True, check_finite=False)

    def L(self, y: np.ndarray) -> np.ndarray:
        ne = self.red.n_eta
        out = np.empty_like(y)
        out[:ne] = y[:ne]
        out[ne:] = self.red.Bt(y[:ne]) + self.Lg @ y[ne:]
        return out

    def Lt(self, x: np.ndarray) -> np.ndarray:
        ne = self.red.n_eta
        out = np.empty_like(x)
        out[:ne] = x[:ne] + self.red.B(x[ne:])
        out[ne:] = self.Lg.T @ x[ne:]
        return out

    def solve_Lt(self, y: np.ndarray) -> np.ndarray:
        """L⁻ᵀ y in place: x_Γ = L_g⁻ᵀ y_Γ, x_η = y_η − B x_Γ."""
        ne = self.red.n_eta
        y[ne:] = la.solve_triangular(self.Lg, y[ne:], lower=True, trans="T", check_finite=False)
        y[:ne] -= self.red.B(y[ne:])
        return y


class _StandardShiftFactor:
    """(A − σI)⁻¹ = Lᵀ(K_r − σM_r)⁻¹L for the standard form A = L⁻¹K_rL⁻ᵀ (:class:`_MassCholesky`);
    the inertia of A − σI = L⁻¹(K_r − σM_r)L⁻ᵀ is that of K_r − σM_r (Sylvester)."""

    def __init__(self, chol: _MassCholesky, sigma: float):
        self.chol = chol
        self._f = _SchurShiftFactor(chol.red, sigma)
        self.sigma, self.nu, self.nnz, self.backend = self._f.sigma, self._f.nu, self._f.nnz, self._f.backend

    def solve(self, y: np.ndarray) -> np.ndarray:
        y2 = np.asarray(y, dtype=float).reshape(self.chol.red.shape[0], -1)
        return self.chol.Lt(self._f.solve(self.chol.L(y2))).reshape(np.shape(y))

    def free(self) -> None:
        self._f.free()


class _Identity:
    """The mass operator of a standard-form problem (the driver then spends nothing on M products)."""

    shape: tuple[int, int]

    def __init__(self, n: int):
        self.shape = (n, n)

    def __matmul__(self, X: np.ndarray) -> np.ndarray:
        return X


def _reduced_modes_sliced(
    red: _ReducedModel, lam_max: float, *, modes_per_slice: int, tol: float,
    progress: Callable[[int], None] | None = None, progress_total: Callable[[int], None] | None = None,
    form: str = "standard",
) -> tuple[np.ndarray, np.ndarray, list]:
    """Eigenpairs ≤ ``lam_max`` of the Craig–Bampton model by spectrum slicing in the reduced space.

    The block shift-invert Lanczos driver of :func:`slabtrack.modal.real.sliced_modes` (Sturm check
    per slice and at λ_max, M-orthogonalisation between slices) with one :class:`_SchurShiftFactor`
    per shift; no N × N matrix anywhere.  ``form``:

    * "standard" (default): the standard form A = L⁻¹K_rL⁻ᵀ with the structured Cholesky factor
      M_r = LLᵀ (:class:`_MassCholesky`), operator (A − σI)⁻¹ = Lᵀ(K_r − σM_r)⁻¹L, identity mass.
      Why: the driver applies M five times per block step (operator, two Gram–Schmidt passes, two
      Cholesky-QR passes); M_r costs ≈ 2·nnz(B) + n_Γ² per column, L and Lᵀ once each about the
      same.  Measured 1.4–1.7× faster than "pencil" at the 0.22 m track (N = 9171).
    * "pencil": the pencil (K_r, M_r) with M_r applied by blocks (:class:`_ReducedMass`).

    Returns (λ, X with XᵀM_rX = I, slice records); the M_r-orthonormality is checked
    (:func:`slabtrack.modal.real.check_m_orthonormal`, 10⁻⁶)."""
    Mr = red.mass()
    if form not in ("standard", "pencil"):
        raise ValueError(f"unknown form {form!r}")
    if form == "pencil":
        modes = sliced_modes(None, Mr, lam_max, modes_per_slice, tol, progress, progress_total, None,
                              factor=lambda s: _SchurShiftFactor(red, s))
        X = modes.Phi
    else:
        chol = _MassCholesky(red)
        modes = sliced_modes(None, _Identity(red.shape[0]), lam_max, modes_per_slice, tol, progress,
                              progress_total, None, factor=lambda s: _StandardShiftFactor(chol, s))
        X = chol.solve_Lt(modes.Phi)
    omega2, X = _reduced_rayleigh_ritz(red, X, Mr @ X)
    check_m_orthonormal(X, Mr, 1e-6)
    return omega2, X, modes.meta["slices"]


def _reduced_rayleigh_ritz(red: _ReducedModel, X: np.ndarray, MX: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Rayleigh–Ritz step of (K_r, M_r) on span(X) (dense m × m pencil, n·m² work).

    Why: slices come from different shifts and Lanczos runs, so the vectors of close eigenvalues in
    different slices, or far from their shift, are mixed at the solver tolerance.  The eigenvalues are
    fine, but mixed vectors of a mirror-symmetric/antisymmetric pair break the symmetry the complex
    step splits on (:func:`slabtrack.modal.complex.decoupled_blocks`).  Ritz vectors of the whole
    (nearly invariant) subspace separate such pairs and make XᵀM_rX = I, XᵀK_rX = diag to round-off."""
    ne = red.n_eta
    KX = np.empty_like(X)
    KX[:ne] = red.mu[:, None] * X[:ne]
    KX[ne:] = red.Kgg @ X[ne:]
    H = X.T @ KX
    G = X.T @ MX
    del KX
    w, Q = la.eigh(0.5 * (H + H.T), 0.5 * (G + G.T), driver="gvd", check_finite=False)
    return w, X @ Q


def _reduced_modes_dense(red: _ReducedModel, lam_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs ≤ ``lam_max`` of the Craig–Bampton model, dense, using its structure.

    With K_r = diag(μ) ⊕ K̂ and M_r = [[I, B], [Bᵀ, M̂]], the Cholesky factor of M_r is
    L = [[I, 0], [Bᵀ, L_g]] with L_g L_gᵀ = M̂ − BᵀB (n_Γ × n_Γ), so the standard form
    A = L⁻¹ K_r L⁻ᵀ costs only n_η·n_Γ² (E = B L_g⁻ᵀ):
    A_ηη = diag(μ), A_ηΓ = −diag(μ) E, A_ΓΓ = Eᵀ diag(μ) E + L_g⁻¹ K̂ L_g⁻ᵀ.
    Then LAPACK ``syevr`` for the eigenvalues ≤ λ_max, and X = L⁻ᵀ Y.  O(N³): small models and the
    test reference of :func:`_reduced_modes_sliced`."""
    mu, Kgg, Mgg = red.mu, red.Kgg, red.Mgg
    n_eta, nG = red.n_eta, red.n_gamma
    B = red.coupling_dense()
    S = Mgg - B.T @ B
    Lg = la.cholesky(0.5 * (S + S.T), lower=True)
    E = la.solve_triangular(Lg, B.T, lower=True).T  # B L_g⁻ᵀ
    Kt = la.solve_triangular(Lg, la.solve_triangular(Lg, Kgg, lower=True).T, lower=True)  # L_g⁻¹ K̂ L_g⁻ᵀ
    N = n_eta + nG
    A = np.empty((N, N))
    A[:n_eta, :n_eta] = 0.0
    A[np.arange(n_eta), np.arange(n_eta)] = mu
    muE = mu[:, None] * E
    A[:n_eta, n_eta:] = -muE
    A[n_eta:, :n_eta] = -muE.T
    AGG = E.T @ muE + Kt
    A[n_eta:, n_eta:] = 0.5 * (AGG + AGG.T)
    del B, S, muE, AGG, Kt
    w, Y = la.eigh(A, subset_by_value=(-np.inf, lam_max), driver="evr", overwrite_a=True, check_finite=False)
    del A
    X = np.empty_like(Y)
    X[n_eta:] = la.solve_triangular(Lg, Y[n_eta:], lower=True, trans="T")  # L_g⁻ᵀ Y_Γ
    X[:n_eta] = Y[:n_eta] - E @ Y[n_eta:]  # Y_η − B X_Γ
    return w, X


def _relative_residuals(
    K: sp.spmatrix, M: sp.spmatrix, Phi: np.ndarray, lam: np.ndarray, lam_check: float, sample: int
) -> np.ndarray:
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
