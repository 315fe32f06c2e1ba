"""The online step of a reduced basis over the design parameters: the real modes of a new design μ
from a reduced space per parity class, certified on the full model (docs/modal.md "Parameter
dependence of the operators", "Online modes").

Offline (:func:`class_space`): snapshot bases of one parity class (the class modes of fresh bases at
training designs) are M-orthonormalised together (the method of snapshots, with the mass matrix of
the reference design; near-dependent directions trimmed) into W_χ, and the affine terms of
``fe.affine`` are projected once on Z_χ = V_χ W_χ (V_χ the class subspace, ``fe.symmetry``, which does
not depend on μ: a reflection maps every element onto one with the same parameters).

Online (:func:`online_class_modes`): the reduced K_r(μ), M_r(μ) are summed from the reduced terms,
one dense generalised eigenproblem K_r y = θ M_r y gives the Ritz pairs (θ, φ = Z_χ y) kept below
``f_max_hz``, and the **certificate** — the one of basis reuse (``modal.reuse``) — is formed on the
full class model K_χ(μ), M_χ(μ) (assembled from the same terms):

* the Sturm count ν(σ) of K_χ − σM_χ at σ = (2π f_check)²: at least ν Ritz values must lie below
  f_check·(1 + ``check_tolerance``), so a mode the space misses cannot pass (Ritz values are upper
  bounds, Poincaré);
* every Ritz pair below f_check has the relative energy-norm residual
  η = √(rᵀK_χ⁻¹r/θ) ≤ ``residual_tol``, r = K_χφ − θM_χφ: an eigenvalue λ lies within |θ/λ − 1| ≤ η of
  each θ (Krylov–Weinstein in the K inner product; Parlett, *The Symmetric Eigenvalue Problem*,
  Thm 4.5.1), a frequency error of at most η/2.

Not here yet: choosing the training designs (greedy by the certificate), storing the spaces in the
cache, the complex step, rail rows, flexibility and stress resultants from reduced quantities, and
any wiring into ``modal_basis``, ``design`` or the configuration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from slabtrack.fe.affine import AffineOperators, ReducedOperators, TrackParameters
from slabtrack.fe.symmetry import ParityClass
from slabtrack.modal.complex import class_static_flexibility, flexibility_columns
from slabtrack.modal.factor import ShiftFactor
from slabtrack.modal.real import RealModes
from slabtrack.modal.reuse import energy_residuals

#: Relative trim of the snapshot Gram matrix's eigenvalues (directions below it are dependent).
SNAPSHOT_RTOL = 1e-10


@dataclass(frozen=True)
class ClassSpace:
    """The reduced space of one parity class: ``W`` (n_χ × r) M-orthonormal at the reference design
    in the class coordinates, the affine terms projected on Z = V_χ W (``reduced``, dense r × r) and
    on V_χ (``class_terms``, the sparse full class model of the certificate)."""

    parity_class: ParityClass
    W: np.ndarray
    reduced: ReducedOperators
    class_terms: ReducedOperators
    n_snapshots: int

    @property
    def dimension(self) -> int:
        return int(self.W.shape[1])


@dataclass(frozen=True)
class OnlineCertificate:
    """The certificate of one class at one design (module doc)."""

    sturm_count: int  # ν(σ_check) of the full class model
    ritz_within_tolerance: int  # Ritz values below f_check·(1 + check_tolerance)
    residual_max: float  # max η of the Ritz pairs below f_check (relative, energy norm)
    residual_tol: float
    f_check_hz: float
    passed: bool


@dataclass(frozen=True)
class OnlineClassModes:
    """Online modes of one class: ``modes.Phi`` in the class coordinates (n_χ × m, M_χ-orthonormal),
    ``modes.omega2`` ascending (rad²/s²), ``modes.lambda_max``/``sturm_count`` the certificate's check
    (the modes are complete below it only when ``certificate.passed``); ``residuals`` η of the Ritz
    pairs below f_check; ``damping_projection`` ΦᵀC(μ)Φ (m × m, N·s/m per unit modal mass) from the reduced terms alone —
    the input of the complex step (``modal.complex.complex_modes(..., damping_projection=)``);
    ``static_flexibility`` the class's exact share of K(μ)⁻¹ at the requested DOFs (m/N or rad/(N·m);
    the shares of all classes sum to K⁻¹ there), from the certificate's factorisation of K_χ;
    timings in seconds (reduced solve; certificate)."""

    name: str
    modes: RealModes
    certificate: OnlineCertificate
    residuals: np.ndarray
    damping_projection: np.ndarray
    time_reduced_s: float
    time_certificate_s: float
    static_flexibility: np.ndarray | None = None

    def full_shapes(self, parity_class: ParityClass) -> np.ndarray:
        """The mode shapes in the model's reduced numbering, V_χ Φ (n × m)."""
        return np.asarray(parity_class.basis @ self.modes.Phi)

    def rows(self, parity_class: ParityClass, dofs: np.ndarray) -> np.ndarray:
        """The mode shapes at some reduced DOFs (e.g. the rail rows), V_χ[dofs] Φ (|dofs| × m),
        without forming the full shapes."""
        return np.asarray(sp.csr_matrix(parity_class.basis)[np.asarray(dofs, dtype=np.int64)] @ self.modes.Phi)


def class_space(ops: AffineOperators, parity_class: ParityClass, snapshots: list[np.ndarray], *,
                rtol: float = SNAPSHOT_RTOL) -> ClassSpace:
    """The reduced space of one class from snapshot bases (offline).

    Parameters
    ----------
    ops : AffineOperators
        The affine decomposition of the model (``fe.affine.affine_operators``).
    parity_class : ParityClass
        The class (``fe.symmetry.parity_classes`` of the model's verified reflections).
    snapshots : list of ndarray
        Mode shapes at training designs, each (n_χ, m_i) in the class coordinates or (n, m_i) in the
        model's reduced numbering (then projected, V_χᵀΦ).
    rtol : float
        Directions whose Gram eigenvalue is below ``rtol`` × the largest are dropped.

    Returns
    -------
    ClassSpace
        W M-orthonormal for M_χ at ``ops.reference`` and the projected terms."""
    V = sp.csc_matrix(parity_class.basis)
    n, n_c = V.shape
    blocks = []
    for S in snapshots:
        S = np.asarray(S, dtype=float)
        if S.ndim != 2 or S.shape[0] not in (n, n_c):
            raise ValueError(f"snapshot of shape {S.shape}: expected ({n_c}, m) or ({n}, m)")
        blocks.append(np.asarray(V.T @ S) if S.shape[0] != n_c else S)
    X = np.concatenate(blocks, axis=1)
    class_terms = ops.project(V)
    _, _, M0 = class_terms.assemble(ops.reference)
    X = X / np.sqrt(np.maximum(np.einsum("ij,ij->j", X, M0 @ X), 1e-300))
    G = X.T @ (M0 @ X)
    w, U = la.eigh(0.5 * (G + G.T))
    keep = w > w.max() * rtol
    W = X @ (U[:, keep] / np.sqrt(w[keep]))
    # Zᵀ A_q Z = Wᵀ (V_χᵀ A_q V_χ) W: projected from the class's own sparse terms
    return ClassSpace(parity_class, W, class_terms.project(W), class_terms, int(X.shape[1]))


def online_class_modes(
    space: ClassSpace, mu: TrackParameters, f_max_hz: float, *,
    f_check_hz: float | None = None, residual_tol: float = 0.005, check_tolerance: float = 0.01,
    flexibility_dofs: np.ndarray | None = None,
) -> OnlineClassModes:
    """Real modes of one class at μ from its reduced space, certified on the full class model.

    Parameters
    ----------
    space : ClassSpace
        The class's reduced space (:func:`class_space`), with the class model's terms.
    mu : TrackParameters
        The design (SI).
    f_max_hz : float
        Modes kept up to this frequency, Hz.
    f_check_hz : float, optional
        The certificate's frequency, Hz (default ``f_max_hz``).
    residual_tol : float
        Bound on the relative energy-norm residual η of each Ritz pair below ``f_check_hz``.
    check_tolerance : float
        Relative frequency slack of the Sturm comparison (the Ritz values are upper bounds).
    flexibility_dofs : ndarray, optional
        Reduced DOFs (e.g. the rail DOFs) at which the class's share of K(μ)⁻¹ is returned.

    Returns
    -------
    OnlineClassModes
        The modes (class coordinates) and the certificate; ``certificate.passed`` False means the
        design needs a fresh basis of this class."""
    f_check = float(f_max_hz if f_check_hz is None else f_check_hz)
    lam_max, lam_check = (2 * np.pi * float(f_max_hz)) ** 2, (2 * np.pi * f_check) ** 2
    t0 = time.perf_counter()
    Kr, Cr, Mr = space.reduced.assemble(mu)
    lam_keep = max(lam_max, lam_check * (1 + check_tolerance) ** 2)
    # only the pairs kept are formed (LAPACK's subset driver); the reduction to tridiagonal form stays
    theta, Y = la.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T), subset_by_value=(-np.inf, lam_keep))
    Phi = space.W @ Y
    kept = theta <= lam_max
    Yk = Y[:, kept]
    Cm = Yk.T @ (0.5 * (Cr + Cr.T)) @ Yk
    t1 = time.perf_counter()
    K, _, M = space.class_terms.assemble(mu)
    top = ShiftFactor(K, M, lam_check)
    nu = int(top.nu)
    top.free()
    below = np.flatnonzero(theta < lam_check)
    eta, flex = np.zeros(0), None
    if below.size or flexibility_dofs is not None:
        k0 = ShiftFactor(K, M, 0.0)
        try:
            if below.size:
                eta = energy_residuals(K, M, Phi[:, below], theta[below], k0)
            if flexibility_dofs is not None:
                flex = _class_flexibility(k0, space.parity_class, np.asarray(flexibility_dofs, dtype=np.int64))
        finally:
            k0.free()
    n_tol = int(np.count_nonzero(theta < lam_check * (1 + check_tolerance) ** 2))
    res_max = float(eta.max(initial=0.0))
    cert = OnlineCertificate(nu, n_tol, res_max, float(residual_tol), f_check,
                             bool(n_tol >= nu and res_max <= residual_tol))
    modes = RealModes(theta[kept], np.ascontiguousarray(Phi[:, kept]), lam_check, nu,
                      meta={"method": "reduced", "dimension": space.dimension})
    return OnlineClassModes(space.parity_class.name, modes, cert, eta, Cm, t1 - t0, time.perf_counter() - t1, flex)


def _class_flexibility(k0: ShiftFactor, parity_class: ParityClass, dofs: np.ndarray, block: int = 256) -> np.ndarray:
    """V_χ[dofs] K_χ⁻¹ V_χ[dofs]ᵀ with the factor of K_χ, solved only for the class vectors the DOFs'
    orbits touch (``modal.complex.flexibility_columns``)."""
    V_at = sp.csr_matrix(parity_class.basis)[dofs]
    cols, Vc = flexibility_columns(V_at)
    n_c = parity_class.n_dofs
    Y = np.empty((cols.size, cols.size))
    for s in range(0, cols.size, block):
        c = cols[s : s + block]
        E = np.zeros((n_c, c.size))
        E[c, np.arange(c.size)] = 1.0
        Y[:, s : s + c.size] = np.asarray(k0.solve(E)).reshape(n_c, c.size)[cols]
    return class_static_flexibility(None, V_at, inverse=Y)


def online_modes(spaces: list[ClassSpace], mu: TrackParameters, f_max_hz: float, *,
                 f_check_hz: float | None = None, residual_tol: float = 0.005,
                 flexibility_dofs: np.ndarray | None = None) -> list[OnlineClassModes]:
    """:func:`online_class_modes` of every class, in the order of ``spaces``."""
    return [online_class_modes(s, mu, f_max_hz, f_check_hz=f_check_hz, residual_tol=residual_tol,
                               flexibility_dofs=flexibility_dofs) for s in spaces]
