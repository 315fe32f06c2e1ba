"""Complex modes of the non-proportionally damped track (docs/modal.md, Complex modes; paper Eq. 6).

The damping matrix is projected on the M-orthonormal real basis Φ (``RealModes``):
``q = Φ x``, ``ẍ + C_r ẋ + Ω² x = Φᵀ f`` with ``C_r = Φᵀ C Φ``.  The reduced first-order problem
with ``A_t = [[C_r, I], [I, 0]]`` and ``B_t = [[Ω², 0], [0, −I]]`` (the symmetric first-order form; docs/modal.md, Complex modes)
is solved through its state matrix ``[[0, I], [−Ω², −C_r]]``; each eigenvector ``ψ = [x; λx]`` is
normalised with the plain transpose, ``ψᵀ A_t ψ = xᵀC_r x + 2λ xᵀx = 1`` (a_r = 1, complex square
root).  Then ``η̇_r = λ_r η_r + φ_rᵀ f`` with ``φ_r = Φ x_r`` (= Φ Z[:, r]).

Kept: |λ|/2π < f_max.  One eigenvalue of each conjugate pair (Im λ > 0) is stored with weight 2,
real (over-damped) eigenvalues with weight 1 (``slabtrack.modal.basis``).  When the real basis is
complete (the dense path), the result is the exact complex modal decomposition of the full model.

Decoupling: ``C_r`` and Ω² often split into independent blocks — the 3D track is mirror-symmetric
about its centre line, so symmetric and antisymmetric real modes are not coupled by C (φ_sᵀCφ_a = 0).
The modes are grouped into the connected components of the coupling graph (|C_r,ij| > ``decouple_tol``
· √(C_r,ii C_r,jj)) and each component's state matrix is solved on its own: exact up to the dropped
entries (reported in ``info``; ≈ 6·10⁻⁸ relative at the 0.22 m mesh, eigenvalue error ≈ 10⁻¹² vs the
undivided solve) and 4× cheaper for two halves.  Dropping couplings ≤ ε moves an eigenvalue by
≲ ε·ζ_max·|λ| (first order only for near-degenerate cross pairs, else ε²; measured 3·10⁻⁹ at
ε = 10⁻⁵ on a small track), far below the truncation error of the real basis; the default ε = 10⁻⁵
clears the ≈ 10⁻⁶ mixing of close symmetric/antisymmetric pairs left by the iterative real solvers.

Static correction [assumption, on by default for the contact forces, ``modal.static_correction``;
docs/dynamics.md, Modal truncation]: residual flexibility of the dropped modes at chosen
DOFs, ``R = K⁻¹ − (−Σ_kept φφᵀ/λ)`` (both members of each pair), docs/modal.md, Complex modes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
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
    info: dict | None = None  # solver details (Arnoldi: shifts, coverage depth, completeness)


def project_damping(Phi: np.ndarray, C: sp.spmatrix, block: int = 256, block_bytes: int = 1 << 27) -> np.ndarray:
    """``ΦᵀCΦ`` using only the DOFs where C has entries (C acts on the resilient layers only).

    ΦᵀCΦ = Σ_b Φ[R_b]ᵀ (C[R_b, :] Φ) over blocks R_b of the rows R where C has entries.  A block
    holds three row buffers of about ``block_bytes`` each, never a copy of all of Φ[R] (about half
    of Φ for the 3D track, which used to set the peak memory of the modal basis).  Within a block
    only the upper block triangle is formed (column blocks of ``block``): |R|·m² flops (BLAS-3)."""
    C = sp.csr_matrix(C)
    m = Phi.shape[1]
    rows = np.flatnonzero(np.diff(C.indptr))
    out = np.zeros((m, m))
    if rows.size == 0 or m == 0:
        return out
    n_rows = max(1, block_bytes // (8 * m))
    for r0 in range(0, rows.size, n_rows):
        rb = rows[r0 : r0 + n_rows]
        Cb = C[rb]
        cols = np.unique(Cb.indices)
        # Φ[cols] is a C-ordered copy, so the sparse product never copies Φ itself (scipy ravels
        # a non-C-contiguous dense operand).
        W = Cb[:, cols] @ Phi[cols]
        P = Phi[rb]
        for j0 in range(0, m, block):
            j1 = min(m, j0 + block)
            out[:j1, j0:j1] += P[:, :j1].T @ W[:, j0:j1]
        del P, W, Cb
    upper = np.triu(out)
    return upper + np.triu(out, 1).T


def decoupled_blocks(Cr: np.ndarray, tol: float = 1e-5) -> tuple[np.ndarray, float]:
    """Group modes into independent blocks of the damping coupling (module doc, "Decoupling").

    Returns (labels, dropped): ``labels[i]`` is the block of mode i (connected components of the
    graph |C_ij| > tol·√(C_ii C_jj), largest block first) and ``dropped`` the largest relative
    coupling |C_ij|/√(C_ii C_jj) between different blocks, i.e. what the block solve neglects.
    Undamped modes (C_ii = 0, so the whole row is 0 since C_r ⪰ 0) are blocks of their own."""
    m = Cr.shape[0]
    d = np.sqrt(np.maximum(np.diag(Cr), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(d > 0, 1.0 / d, 0.0)
    rel = np.abs(Cr) * inv[:, None] * inv[None, :]
    np.fill_diagonal(rel, 0.0)
    _n, labels = csgraph.connected_components(sp.csr_matrix(rel > tol), directed=False)
    sizes = np.bincount(labels)
    rank = np.empty_like(sizes)
    rank[np.argsort(-sizes, kind="stable")] = np.arange(sizes.size)
    labels = rank[labels]
    across = labels[:, None] != labels[None, :]
    dropped = float(rel[across].max(initial=0.0)) if m > 1 else 0.0
    return labels, dropped


def _dense_blocks(omega2: np.ndarray, Cr: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every eigenpair of λ²x + λC_r x + Ω²x = 0, one LAPACK ``eig`` of the state matrix
    [[0, I], [−Ω², −C_b]] per block; x is zero outside its block."""
    m = omega2.size
    lams, cols = [], []
    for b in range(int(labels.max()) + 1 if m else 0):
        idx = np.flatnonzero(labels == b)
        k = idx.size
        S = np.zeros((2 * k, 2 * k))
        S[:k, k:] = np.eye(k)
        S[k:, :k] = -np.diag(omega2[idx])
        S[k:, k:] = -Cr[np.ix_(idx, idx)]
        lam, V = la.eig(S, overwrite_a=True, check_finite=False)
        X = np.zeros((m, 2 * k), dtype=complex)
        X[idx] = V[:k]
        lams.append(lam)
        cols.append(X)
    return np.concatenate(lams), np.concatenate(cols, axis=1)


def complex_modes(
    real: RealModes, C: sp.spmatrix, f_max_hz: float, *, imag_tol: float = 1e-9, method: str = "auto",
    dense_max_modes: int = 2000, per_shift: int = 300, coverage_damping: float = 0.3,
    decouple_tol: float = 1e-5, damping_projection: np.ndarray | None = None,
) -> ComplexModes:
    """Complex eigen-solution of the damped track projected on ``real`` (docs/modal.md, Complex modes).

    ``method``: "dense" (LAPACK on the state matrix of each decoupled block, every eigenvalue),
    "arnoldi" (shift-invert Arnoldi at imaginary shifts, only |λ| < ω_cut; see
    :func:`_arnoldi_eigs`), "auto" (dense when the largest block has ≤ ``dense_max_modes`` modes or
    the cutoff is infinite).  ``decouple_tol``: see :func:`decoupled_blocks`; 0 solves one block.
    ``damping_projection``: ΦᵀCΦ when the caller has formed it (per parity class,
    ``slabtrack.modal.symmetric``); C is then not used."""
    m = real.n_modes
    if m == 0:
        return ComplexModes(np.zeros(0, complex), np.zeros(0), np.zeros((0, 0), complex), 0, 0)
    w_cut = 2 * np.pi * float(f_max_hz)
    if damping_projection is not None:
        Cr = np.asarray(damping_projection, dtype=float)
        if Cr.shape != (m, m):
            raise ValueError("damping_projection must be n_real × n_real")
    else:
        Cr = project_damping(real.Phi, C)
    if decouple_tol > 0:
        labels, dropped = decoupled_blocks(Cr, decouple_tol)
    else:
        labels, dropped = np.zeros(m, dtype=np.int64), 0.0
    sizes = np.bincount(labels)
    use_dense = method == "dense" or (
        method == "auto" and (int(sizes.max()) <= dense_max_modes or not np.isfinite(w_cut))
    )
    if use_dense:
        lam, X = _dense_blocks(real.omega2, Cr, labels)
        info = {"method": "dense", "complete": True, "n_blocks": int(sizes.size),
                "largest_blocks": sizes[:4].tolist(), "dropped_coupling": dropped}
    else:
        lam, X, info = _arnoldi_eigs(real.omega2, Cr, w_cut, per_shift, coverage_damping)
    below = np.abs(lam) < w_cut
    n_below = int(np.count_nonzero(below))
    is_real = np.abs(lam.imag) <= imag_tol * np.maximum(np.abs(lam), 1.0)
    keep = below & ((lam.imag > 0) & ~is_real | is_real)
    if not use_dense:
        # Arnoldi returns only Im λ ≥ 0; count both members of each pair as the dense path does.
        n_below = int(np.count_nonzero(below & ~is_real)) * 2 + int(np.count_nonzero(below & is_real))
    lam = lam[keep]
    X = X[:, keep]
    lam = np.where(is_real[keep], lam.real + 0j, lam)
    # Over-damped: make the vector real before normalising (a real mode has a real shape).
    if np.any(is_real[keep]):
        rk = np.flatnonzero(is_real[keep])
        for_real = X[:, rk]
        idx = np.argmax(np.abs(for_real), axis=0)
        phase = for_real[idx, np.arange(rk.size)] / np.abs(for_real[idx, np.arange(rk.size)])
        X[:, rk] = (for_real / phase).real
    a = np.einsum("ir,ir->r", X, Cr @ X) + 2 * lam * np.einsum("ir,ir->r", X, X)
    if np.any(np.abs(a) < 1e-300):
        raise NumericalCheckError("complex-mode normalisation", "ψᵀA_tψ vanishes (defective eigenvalue)")
    Z = X / np.sqrt(a)
    weight = np.where(is_real[keep], 1.0, 2.0)
    order = np.lexsort((lam.imag, np.abs(lam)))
    return ComplexModes(lam[order], weight[order], np.ascontiguousarray(Z[:, order]), 2 * m, n_below, info)


def merge_complex_modes(parts: list[tuple[ComplexModes, np.ndarray]], n_real: int) -> ComplexModes:
    """One :class:`ComplexModes` from independent blocks of the real basis (e.g. parity classes,
    ``slabtrack.modal.symmetric``): ``parts`` lists each block's modes with the positions of its
    real modes in the whole basis; Z is zero outside each block (exact when C does not couple the
    blocks).  Sorted as :func:`complex_modes` sorts."""
    k_all = sum(cm.lam.size for cm, _rows in parts)
    Z = np.zeros((n_real, k_all), dtype=complex)
    lam, weight, c0 = [], [], 0
    for cm, rows in parts:
        k = cm.lam.size
        Z[np.asarray(rows)[:, None], np.arange(c0, c0 + k)[None, :]] = cm.Z
        lam.append(cm.lam)
        weight.append(cm.weight)
        c0 += k
    lam_all = np.concatenate(lam) if lam else np.zeros(0, complex)
    w_all = np.concatenate(weight) if weight else np.zeros(0)
    order = np.lexsort((lam_all.imag, np.abs(lam_all)))
    infos = [cm.info or {} for cm, _rows in parts]
    info = {
        "method": "+".join(sorted({str(i.get("method")) for i in infos})),
        "complete": all(i.get("complete", False) for i in infos),
        "n_blocks": int(sum(i.get("n_blocks", 1) for i in infos)),
        "largest_blocks": sorted((b for i in infos for b in i.get("largest_blocks", [])), reverse=True)[:4],
        "dropped_coupling": max((float(i.get("dropped_coupling", 0.0)) for i in infos), default=0.0),
        "per_class": infos,
    }
    return ComplexModes(lam_all[order], w_all[order], np.ascontiguousarray(Z[:, order]),
                        sum(cm.n_all for cm, _r in parts), sum(cm.n_below for cm, _r in parts), info)


def _arnoldi_eigs(
    omega2: np.ndarray, Cr: np.ndarray, w_cut: float, per_shift: int, coverage_damping: float = 0.3
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Eigenvalues |λ| < ω_cut, Im λ ≥ 0 of λ²x + λC_r x + Ω²x = 0 by shift-invert Arnoldi.

    Shifts s_j = iω_j on the imaginary axis; ``(S − sI)⁻¹`` is applied through one complex LU of
    Q(s) = s²I + sC_r + Ω² per shift.  Each run returns the k eigenvalues nearest s_j, so all
    eigenvalues in the disk of radius ρ_j (distance of the farthest) are found.  Every eigenvalue
    satisfies Re λ ≥ −‖C_r‖₂ (Rayleigh quotient of the quadratic, C_r ⪰ 0), so the disks must cover
    the strip −‖C_r‖₂ ≤ Re λ ≤ 0, 0 ≤ Im λ ≤ ω_cut; this is checked and k grows until it holds.
    Eigenvalues are assigned to the first disk that contains them (no duplicates).

    The strip depth is capped at ``coverage_damping`` · ω_cut [assumption, default 0.3]: if
    ‖C_r‖₂ is larger, eigenvalues with Re λ below the cap (damping ratio above ≈ the cap) are not
    searched, and ``info["complete"]`` is False."""
    m = omega2.size
    c_norm = float(sla.eigsh(Cr, k=1, which="LA", return_eigenvectors=False)[0]) if m > 2 else float(la.eigvalsh(Cr).max())
    c_norm = max(c_norm, 0.0) * 1.001 + 1e-12 * w_cut
    a = min(c_norm, coverage_damping * w_cut)
    Cr_c = Cr.astype(complex)
    lams: list[np.ndarray] = []
    vecs: list[np.ndarray] = []
    disks: list[tuple[float, float]] = []
    covered = -np.inf  # the strip is covered for Im ≤ covered
    omega = 1e-3 * w_cut
    k = min(per_shift, m - 2)
    for _ in range(20 * (m // max(per_shift, 1) + 2)):
        s = 1j * omega
        Q = Cr_c * s
        Q[np.diag_indices(m)] += s * s + omega2
        lu = la.lu_factor(Q, overwrite_a=True, check_finite=False)

        def op(v: np.ndarray, s=s, lu=lu) -> np.ndarray:
            u, w = v[:m], v[m:]
            x = -la.lu_solve(lu, w + Cr_c @ u + s * u, check_finite=False)
            return np.concatenate([x, u + s * x])

        A = sla.LinearOperator((2 * m, 2 * m), matvec=op, dtype=complex)
        for _attempt in range(8):
            kk = int(min(k, 2 * m - 2))
            mu, V = sla.eigs(A, k=kk, which="LM", ncv=int(min(2 * m, max(2 * kk + 1, kk + 40))), tol=1e-12)
            lam = s + 1.0 / mu
            rho = float(np.max(np.abs(lam - s))) * (1 - 1e-9)
            half = np.sqrt(max(rho * rho - a * a, 0.0))
            lo = omega - half
            if rho > a and (lo <= max(covered, 0.0) or not np.isfinite(covered) and lo <= 0.0):
                break
            k = int(min(2 * m - 2, np.ceil(1.5 * kk) + 10))
        else:
            raise NumericalCheckError("complex modes", f"Arnoldi disk at {omega / 2 / np.pi:.1f} Hz cannot cover the strip")
        inside = np.abs(lam - s) < rho
        for c, r in disks:
            inside &= np.abs(lam - 1j * c) >= r
        inside &= lam.imag >= -1e-9 * np.abs(lam)
        lams.append(lam[inside])
        vecs.append(V[:m, inside])
        disks.append((omega, rho))
        covered = omega + half
        if covered >= w_cut:
            break
        omega = covered + 0.9 * half
    else:
        raise NumericalCheckError("complex modes", "too many Arnoldi shifts")
    info = {"method": "arnoldi", "n_shifts": len(disks), "coverage_depth": a, "norm_Cr": c_norm,
            "complete": bool(a >= c_norm)}
    return np.concatenate(lams), np.concatenate(vecs, axis=1), info


def static_modal_flexibility(phi: np.ndarray, lam: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Static limit of the modal receptance, −Σ φφᵀ/λ over both members of each pair (real)."""
    # The conjugate member of a pair adds the complex conjugate, so member r contributes
    # weight_r · Re(φ_r φ_rᵀ (−1/λ_r)) (weight 2 for a pair, 1 for a real mode).  With B = φ·(−w/λ):
    # Re(B φᵀ) = B_r φ_rᵀ − B_i φ_iᵀ, one real GEMM of twice the inner size (a three-operand einsum
    # runs an unblocked loop: minutes for ~2 000 rail DOFs × 5 000 modes).
    B = phi * (-np.asarray(weight, dtype=float) / lam)
    return np.hstack([B.real, -B.imag]) @ np.hstack([phi.real, phi.imag]).T


def static_flexibility(K: sp.spmatrix, dofs: np.ndarray, block: int = 256, classes: list | None = None) -> np.ndarray:
    """Columns of K⁻¹ at ``dofs``, restricted to ``dofs`` (one factorisation, block solves).

    ``classes``: the parity classes of symmetries of K (:func:`slabtrack.fe.symmetry.parity_classes`).  K is
    block diagonal in them, so K⁻¹ = Σ_χ V_χ K_χ⁻¹ V_χᵀ with K_χ = V_χᵀ K V_χ: one factorisation of ≈ n/4
    DOFs per class, solved only for the class vectors of the orbits of ``dofs`` (≈ |dofs|/4 per class).
    At the reference mesh (1 924 rail DOFs) 10.8 s against 27.3 s, equal to 6·10⁻¹⁴."""
    if classes:
        return _static_flexibility_by_class(K, np.asarray(dofs, dtype=np.int64), classes, block)
    dofs = np.asarray(dofs, dtype=np.int64)
    n = K.shape[0]
    from slabtrack.modal.factor import ShiftFactor

    K = sp.csc_matrix(K)
    fac = ShiftFactor(K, sp.csc_matrix(K.shape), 0.0)  # PARDISO (large models) or SuperLU
    out = _unit_solves(fac, n, dofs, block)
    fac.free()
    return 0.5 * (out + out.T)


def _unit_solves(fac, n: int, dofs: np.ndarray, block: int) -> np.ndarray:
    """(A⁻¹)[dofs, dofs] from the factorisation ``fac`` of the n × n A, in blocks of unit right-hand sides."""
    out = np.empty((dofs.size, dofs.size))
    for s in range(0, dofs.size, block):
        cols = dofs[s : s + block]
        B = np.zeros((n, cols.size))
        B[cols, np.arange(cols.size)] = 1.0
        out[:, s : s + block] = fac.solve(B)[dofs]
    return out


def _static_flexibility_by_class(K: sp.spmatrix, dofs: np.ndarray, classes: list, block: int) -> np.ndarray:
    K = sp.csr_matrix(K)
    out = sum(class_share_of_flexibility(K, cls.basis, dofs, block) for cls in classes)
    return 0.5 * (out + out.T)


def class_share_of_flexibility(K: sp.spmatrix, basis: sp.spmatrix, dofs: np.ndarray, block: int = 256) -> np.ndarray:
    """:func:`class_static_flexibility` of the class with parity basis ``basis``, K_χ = V_χᵀ K V_χ formed here."""
    V = sp.csr_matrix(basis)
    return class_static_flexibility(V.T @ K @ V, V[dofs], block)


def class_static_flexibility(Kc: sp.spmatrix | None, V_at_dofs: sp.spmatrix, block: int = 256,
                             inverse: np.ndarray | None = None) -> np.ndarray:
    """One parity class's share of K⁻¹ at some DOFs, V_χ[dofs] K_χ⁻¹ V_χ[dofs]ᵀ (``Kc`` = V_χᵀ K V_χ,
    ``V_at_dofs`` = V_χ[dofs]): solved only for the class vectors of the orbits of the DOFs
    (:func:`flexibility_columns`), or taken from ``inverse`` = K_χ⁻¹ at those vectors when already known
    (e.g. from the CMS partition, :func:`slabtrack.modal.cms.cms_solve`).  The sum over the classes is K⁻¹
    at the DOFs (:func:`static_flexibility`)."""
    from slabtrack.modal.factor import ShiftFactor

    cols, Vc = flexibility_columns(V_at_dofs)
    if cols.size == 0:
        return np.zeros((Vc.shape[0], Vc.shape[0]))
    Y = inverse
    if Y is None:
        Kc = sp.csc_matrix(Kc)
        fac = ShiftFactor(Kc, sp.csc_matrix(Kc.shape), 0.0)
        Y = _unit_solves(fac, Kc.shape[0], cols, block)
        fac.free()
    return Vc @ (0.5 * (Y + Y.T)) @ Vc.T


def flexibility_columns(V_at_dofs: sp.spmatrix) -> tuple[np.ndarray, np.ndarray]:
    """The class vectors of the orbits of some DOFs (``V_at_dofs`` = V_χ[dofs]): their indices, ascending,
    and V_χ[dofs] restricted to them (dense)."""
    Vr = sp.csc_matrix(V_at_dofs)  # (|dofs|, n_χ)
    cols = np.flatnonzero(np.diff(Vr.indptr))
    return cols, Vr[:, cols].toarray()


def residual_flexibility(
    K: sp.spmatrix, dofs: np.ndarray, phi_at_dofs: np.ndarray, lam: np.ndarray, weight: np.ndarray,
    classes: list | None = None, static: np.ndarray | None = None,
) -> np.ndarray:
    """Static correction for the truncated modes at ``dofs`` (docs/modal.md, Complex modes): K⁻¹ − (−Σ_kept φφᵀ/λ)
    (``classes``: the parity classes of symmetries of K, see :func:`static_flexibility`; ``static``: K⁻¹ at
    ``dofs`` when already known, e.g. summed from the class workers)."""
    if static is None:
        static = static_flexibility(K, dofs, classes=classes)
    return static - static_modal_flexibility(phi_at_dofs, lam, weight)
