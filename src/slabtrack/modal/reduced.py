"""The Craig–Bampton reduced model and its eigensolvers (step 3 of :mod:`slabtrack.modal.cms`).

In the coordinates [η_1, …, η_S, q_Γ] (fixed-interface modal coordinates of each substructure, then
the interface DOFs) the reduced model is ``K_r = diag(μ) ⊕ K̂``, ``M_r = [[I, B], [Bᵀ, M̂]]``
(Craig & Bampton 1968).  Its modes up to λ_max are found either dense (structured standard form,
LAPACK ``syevr``: :func:`reduced_modes_dense`) or by spectrum slicing in the reduced space
(:func:`reduced_modes_sliced`: the block Lanczos driver of :func:`slabtrack.modal.real.sliced_modes`
with K_r − σM_r factorised through its Schur complement on Γ, :class:`SchurShiftFactor`, whose Sturm
count follows from Haynsworth's inertia additivity).  No N × N matrix is formed by the sliced solver.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la

from slabtrack.errors import NumericalCheckError
from slabtrack.modal.real import check_m_orthonormal, sliced_modes


@dataclass
class Component:
    """One substructure s of the reduced model: its fixed-interface modes Φ_s (eigenvalues μ_s), its
    constraint modes Ψ_s and its contributions to K̂_ΓΓ, M̂_ΓΓ and to the coupling B."""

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
    from_store: bool = False  # its Φ_s, μ_s came from another solve of the same basis (SubstructureStore)


@dataclass
class ReducedModel:
    """The Craig–Bampton reduced model in the coordinates [η_1, …, η_S, q_Γ] (Craig & Bampton 1968):

    ``K_r = diag(μ) ⊕ K̂``, ``M_r = [[I, B], [Bᵀ, M̂]]`` with K̂ = ``Kgg``, M̂ = ``Mgg`` (dense
    n_Γ × n_Γ).  B (n_η × n_Γ) is block sparse — component k holds rows ``eta_off[k]:eta_off[k+1]``
    and columns ``comps[k].gamma`` (the dense ``comps[k].M_eta_gamma``) — and is applied block by
    block, never formed (except by the dense solver and :meth:`dense`)."""

    mu: np.ndarray
    comps: list[Component]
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
    """M_r of a :class:`ReducedModel` as an operator (``M @ X``, ``shape``): the block Lanczos of
    :func:`slabtrack.modal.real.sliced_modes` needs no more.  Cost per column n_η + 2·nnz(B) + n_Γ²."""

    def __init__(self, red: ReducedModel):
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


class SchurShiftFactor:
    """K_r − σM_r of a :class:`ReducedModel` factorised through the Schur complement on Γ.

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

    Interface of :class:`slabtrack.modal.factor.ShiftFactor` (``nu``, ``nnz``, ``backend``,
    ``solve``, ``free``), for :func:`slabtrack.modal.real.sliced_modes`."""

    backend = "schur-ldl"

    def __init__(self, red: ReducedModel, sigma: float, close_rtol: float = 1e-2):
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

    def __init__(self, red: ReducedModel):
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
        self._f = SchurShiftFactor(chol.red, sigma)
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


def reduced_modes_sliced(
    red: ReducedModel, lam_max: float, *, modes_per_slice: int, tol: float,
    progress: Callable[[int], None] | None = None, progress_total: Callable[[int], None] | None = None,
    form: str = "standard",
) -> tuple[np.ndarray, np.ndarray, list]:
    """Eigenpairs ≤ ``lam_max`` of the Craig–Bampton model by spectrum slicing in the reduced space.

    The block shift-invert Lanczos driver of :func:`slabtrack.modal.real.sliced_modes` (Sturm check
    per slice and at λ_max, M-orthogonalisation between slices) with one :class:`SchurShiftFactor`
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
                              factor=lambda s: SchurShiftFactor(red, s))
        X = modes.Phi
    else:
        chol = _MassCholesky(red)
        modes = sliced_modes(None, _Identity(red.shape[0]), lam_max, modes_per_slice, tol, progress,
                              progress_total, None, factor=lambda s: _StandardShiftFactor(chol, s))
        X = chol.solve_Lt(modes.Phi)
    omega2, X = _reduced_rayleigh_ritz(red, X, Mr @ X)
    check_m_orthonormal(X, Mr, 1e-6)
    return omega2, X, modes.meta["slices"]


def _reduced_rayleigh_ritz(red: ReducedModel, X: np.ndarray, MX: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def reduced_modes_dense(red: ReducedModel, lam_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs ≤ ``lam_max`` of the Craig–Bampton model, dense, using its structure.

    With K_r = diag(μ) ⊕ K̂ and M_r = [[I, B], [Bᵀ, M̂]], the Cholesky factor of M_r is
    L = [[I, 0], [Bᵀ, L_g]] with L_g L_gᵀ = M̂ − BᵀB (n_Γ × n_Γ), so the standard form
    A = L⁻¹ K_r L⁻ᵀ costs only n_η·n_Γ² (E = B L_g⁻ᵀ):
    A_ηη = diag(μ), A_ηΓ = −diag(μ) E, A_ΓΓ = Eᵀ diag(μ) E + L_g⁻¹ K̂ L_g⁻ᵀ.
    Then LAPACK ``syevr`` for the eigenvalues ≤ λ_max, and X = L⁻ᵀ Y.  O(N³): small models and the
    test reference of :func:`reduced_modes_sliced`."""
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
