"""The modal basis handed from the modal analysis to the interaction and stress recovery.

Complex modes of the non-proportionally damped track (docs/modal.md, Complex modes): with
A_t = [[C, M], [M, 0]], B_t = [[K, 0], [0, -M]] and (λ A_t + B_t) ψ = 0, ψ = [φ; λφ], normalised
ψᵀ A_t ψ = 1 (plain transpose), the modal equations are

    η̇_r = λ_r η_r + φ_rᵀ f(t),        q = Σ_r φ_r η_r.

Only one eigenvalue of each conjugate pair is stored (Im λ > 0) with ``weight`` 2, so that for a
real load q = Σ_r weight_r · Re(φ_r η_r); real (overdamped) eigenvalues have ``weight`` 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class ModalBasis:
    lam: np.ndarray  # (n_modes,) complex eigenvalues, Im ≥ 0, sorted by |λ|
    weight: np.ndarray  # (n_modes,) 2.0 for a conjugate pair, 1.0 for a real eigenvalue
    rail_x: np.ndarray  # (n_nodes,) x of the rail nodes (all rails share them)
    rail_shapes: np.ndarray  # (n_rails, n_nodes, 2, n_modes) complex φ at (w, θ) of each rail node
    real_frequencies_hz: np.ndarray  # undamped frequencies of the real basis used for the projection
    projection: np.ndarray | None = None  # (n_real, n_modes) complex Z: φ_r = Φ_real Z[:, r]
    residual_flexibility: np.ndarray | None = None  # optional static correction data (rail DOFs)
    meta: dict[str, Any] = field(default_factory=dict)
    # Added by the modal analysis:
    real_dofs: np.ndarray | None = None  # (n_keep,) reduced DOF numbers where the real basis is kept
    real_shapes: np.ndarray | None = None  # (n_keep, n_real) real Φ at ``real_dofs`` (M-orthonormal)
    residual_dofs: np.ndarray | None = None  # (n_res,) reduced DOFs of ``residual_flexibility`` rows/cols
    extras: dict[str, np.ndarray] = field(default_factory=dict)  # per-mode data from a caller's hook
    # (the streamed ones memory-mapped from the cache: read rows with modal.stream.take_rows)
    full_shapes: np.ndarray | None = None  # (n_dofs, n_real) full real Φ, only with modal.keep_full (mapped)

    def shapes_at(self, dofs: np.ndarray) -> np.ndarray:
        """Complex φ at reduced ``dofs`` (each must be in ``real_dofs``): Φ[dofs] Z, (n, n_modes)."""
        if self.real_dofs is None or self.real_shapes is None or self.projection is None:
            raise ValueError("this basis keeps no real shapes")
        d = np.asarray(dofs, dtype=np.int64).ravel()
        idx = np.searchsorted(self.real_dofs, d)  # real_dofs is sorted and unique
        if np.any(idx >= self.real_dofs.size) or np.any(self.real_dofs[np.minimum(idx, self.real_dofs.size - 1)] != d):
            raise ValueError("some DOFs are not in real_dofs (pass them as keep_dofs to modal_basis)")
        return self.real_shapes[idx] @ self.projection

    @property
    def n_modes(self) -> int:
        return int(self.lam.size)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.abs(self.lam) / (2 * np.pi)

    @property
    def damping_ratios(self) -> np.ndarray:
        return -self.lam.real / np.abs(self.lam)
