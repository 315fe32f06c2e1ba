"""Vectorised sparse assembly and master–slave constraint elimination.

Element matrices come stacked, ``(n_el, n, n)``, with the global DOF numbers of each element in
``(n_el, n)``; assembly is one COO build, never a Python loop over elements.  The builders
(``fe.track3d``, ``fe.track2d``) accumulate into one :class:`Assembler` per system matrix, directly in
the reduced numbering of a :func:`transformation_matrix`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike


def assemble(element_matrices: ArrayLike, element_dofs: ArrayLike, n_dofs: int) -> sp.csr_matrix:
    """Sum stacked element matrices ``(n_el, n, n)`` into a CSR matrix of size ``n_dofs``.

    ``element_dofs`` ``(n_el, n)`` holds global DOF numbers; a negative number drops that row/column
    (a constrained-to-zero DOF)."""
    ke = np.asarray(element_matrices, dtype=float)
    dofs = np.asarray(element_dofs, dtype=np.int64)
    if ke.ndim == 2:
        ke = ke[None]
        dofs = dofs[None]
    n = dofs.shape[1]
    if ke.shape[1:] != (n, n) or ke.shape[0] != dofs.shape[0]:
        raise ValueError(f"element matrices {ke.shape} do not match element dofs {dofs.shape}")
    rows = np.broadcast_to(dofs[:, :, None], ke.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], ke.shape).ravel()
    vals = ke.ravel()
    keep = (rows >= 0) & (cols >= 0)
    mat = sp.coo_matrix((vals[keep], (rows[keep], cols[keep])), shape=(n_dofs, n_dofs))
    return mat.tocsr()


def reduce_with_transformation(matrix: sp.spmatrix, T: sp.spmatrix) -> sp.csr_matrix:
    """Master–slave elimination: with full DOFs ``q = T q_red`` the reduced matrix is ``Tᵀ A T``."""
    T = sp.csr_matrix(T)
    return (T.T @ sp.csr_matrix(matrix) @ T).tocsr()


def transformation_matrix(
    n_dofs: int, slave_dofs: ArrayLike, master_dofs: ArrayLike, coefficients: ArrayLike,
    fixed_dofs: ArrayLike = (),
) -> tuple[sp.csr_matrix, np.ndarray]:
    """Build ``T`` for linear constraints ``q_s = Σ c q_m`` (one row per (slave, master, c) triple) and
    DOFs fixed at zero.

    Returns ``(T, retained)``: ``T`` is ``(n_dofs, n_retained)`` and ``retained`` the full-DOF numbers
    of the reduced DOFs, in order.  Masters must not themselves be slaves."""
    slave = np.asarray(slave_dofs, dtype=np.int64)
    master = np.asarray(master_dofs, dtype=np.int64)
    coef = np.asarray(coefficients, dtype=float)
    fixed = np.asarray(fixed_dofs, dtype=np.int64)
    eliminated = np.zeros(n_dofs, dtype=bool)
    eliminated[slave] = True
    eliminated[fixed] = True
    if np.any(eliminated[master]):
        raise ValueError("a master DOF is itself constrained")
    retained = np.flatnonzero(~eliminated)
    new_index = -np.ones(n_dofs, dtype=np.int64)
    new_index[retained] = np.arange(retained.size)
    rows = np.concatenate([retained, slave])
    cols = np.concatenate([np.arange(retained.size), new_index[master]])
    vals = np.concatenate([np.ones(retained.size), coef])
    T = sp.coo_matrix((vals, (rows, cols)), shape=(n_dofs, retained.size)).tocsr()
    return T, retained


class Assembler:
    """COO accumulation directly in the reduced numbering (one CSR build per system matrix).

    ``red`` maps full → reduced DOFs (−1 for a DOF fixed at zero, whose rows and columns are
    dropped).  Elements whose DOFs are all retained or fixed are mapped through ``red``; only the
    few elements touching an MPC slave (``slave_mask``) are kept in full numbering and reduced as
    Tᵀ K_s T by :meth:`csr` (master–slave elimination, docs/fe_model.md "Constraints")."""

    def __init__(self, n_red: int, red: np.ndarray, slave_mask: np.ndarray | None = None):
        self.n = int(n_red)
        self.red = np.asarray(red).astype(np.int32)
        self.slave = np.zeros(self.red.size, dtype=bool) if slave_mask is None else np.asarray(slave_mask, bool)
        self._coo: dict[bool, tuple[list, list, list]] = {False: ([], [], []), True: ([], [], [])}

    @classmethod
    def for_transformation(cls, n_full: int, retained: np.ndarray, slaves: np.ndarray = ()) -> Assembler:
        """An assembler in the reduced numbering of ``transformation_matrix(n_full, slaves, …)``."""
        red = -np.ones(n_full, dtype=np.int64)
        red[retained] = np.arange(retained.size)
        slave_mask = np.zeros(n_full, dtype=bool)
        slave_mask[np.asarray(slaves, dtype=np.int64)] = True
        return cls(retained.size, red, slave_mask)

    def add(self, mats: np.ndarray, dofs: np.ndarray, scale: float = 1.0) -> None:
        """Stacked element matrices (n_el, m, m) on full DOFs (n_el, m), times ``scale``."""
        if mats.size == 0 or scale == 0.0:
            return
        touches = self.slave[dofs].any(axis=1)
        for full, sel in ((False, ~touches), (True, touches)):
            if not sel.any():
                continue
            d = dofs[sel].astype(np.int32) if full else self.red[dofs[sel]]
            n_el, m = d.shape
            rows, cols, vals = self._coo[full]
            rows.append(np.broadcast_to(d[:, :, None], (n_el, m, m)).ravel())
            cols.append(np.broadcast_to(d[:, None, :], (n_el, m, m)).ravel())
            vals.append((np.broadcast_to(mats[sel], (n_el, m, m)) * scale).ravel())

    def _build(self, full: bool, n: int) -> sp.csr_matrix:
        rows, cols, vals = self._coo[full]
        if not vals:
            return sp.csr_matrix((n, n))
        r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        rows.clear()
        cols.clear()
        vals.clear()
        keep = (v != 0.0) & (r >= 0) & (c >= 0)
        return sp.csr_matrix((v[keep], (r[keep], c[keep])), shape=(n, n))

    def csr(self, T: sp.spmatrix | None = None) -> sp.csr_matrix:
        """The reduced matrix; ``T`` (full × reduced) is needed when an element touched a slave."""
        A = self._build(False, self.n)
        S = self._build(True, self.red.size)
        if S.nnz:
            if T is None:
                raise ValueError("elements touch MPC slaves: the reduction needs T")
            A = A + (T.T @ S @ T)
        return A.tocsr()


class SystemAssembler:
    """The K, C, M accumulators of one model, sharing one reduced numbering.

    :meth:`add` takes an element block once: its stiffness (and, with ``damping`` = β, the
    stiffness-proportional damping β K), its mass, or an explicit damping block."""

    def __init__(self, n_full: int, retained: np.ndarray, slaves: np.ndarray = ()):
        base = Assembler.for_transformation(n_full, retained, slaves)
        self.K = base
        self.C = Assembler(base.n, base.red, base.slave)
        self.M = Assembler(base.n, base.red, base.slave)

    def add(self, dofs: np.ndarray, *, K: np.ndarray | None = None, damping: float = 0.0,
            M: np.ndarray | None = None) -> None:
        """Element blocks on full DOFs ``dofs`` (n_el, m): K into K and β·K into C, M into M."""
        if K is not None:
            self.K.add(K, dofs)
            if damping:
                self.C.add(K, dofs, damping)
        if M is not None:
            self.M.add(M, dofs)

    def matrices(self, T: sp.spmatrix | None = None) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """(K, C, M) in the reduced numbering."""
        return self.K.csr(T), self.C.csr(T), self.M.csr(T)
