"""Vectorised sparse assembly and master–slave constraint elimination.

Element matrices come stacked, ``(n_el, n, n)``, with the global DOF numbers of each element in
``(n_el, n)``; assembly is one COO build, never a Python loop over elements.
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


def assemble_vector(element_vectors: ArrayLike, element_dofs: ArrayLike, n_dofs: int) -> np.ndarray:
    """Sum stacked element vectors ``(n_el, n)`` into a global vector (negative DOFs dropped)."""
    fe = np.asarray(element_vectors, dtype=float)
    dofs = np.asarray(element_dofs, dtype=np.int64)
    keep = dofs >= 0
    out = np.zeros(n_dofs)
    np.add.at(out, dofs[keep], fe[keep])
    return out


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
