"""The assembled track model handed from the FE builders (``fe.track3d``, ``fe.track2d``) to the
modal analysis, the interaction and the stress recovery.

Conventions shared by every builder:
* DOF numbers in ``K``, ``C``, ``M`` are the *reduced* numbering (after boundary conditions and the
  master–slave MPC elimination); ``T`` maps reduced to full DOFs (``q_full = T q``).
* z (vertical displacement w) is positive **downward**, x along the track, y lateral; wheel loads are
  positive downward.
* Each rail is a line of Rayleigh–Timoshenko beam nodes with DOFs (w, θ); ``RailLine`` gives, per
  node, its x and the reduced DOF numbers of w and θ (-1 where a DOF was eliminated, e.g. clamped).
  The same ``N_w`` shape functions (``fe.elements.beam``) interpolate the contact point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class RailLine:
    """One rail: node coordinates and the reduced DOF numbers of its vertical deflection and rotation."""

    y: float
    x: np.ndarray  # (n_nodes,) ascending
    w_dofs: np.ndarray  # (n_nodes,) reduced DOF of w, -1 if eliminated
    theta_dofs: np.ndarray  # (n_nodes,) reduced DOF of θ, -1 if eliminated

    def element_containing(self, x: float | np.ndarray) -> np.ndarray:
        """Index of the rail element [x_i, x_{i+1}] containing ``x`` (clipped to the rail)."""
        i = np.searchsorted(self.x, x, side="right") - 1
        return np.clip(i, 0, self.x.size - 2)


@dataclass(frozen=True)
class TrackModel:
    """Sparse track matrices plus the maps needed downstream.

    ``parts`` holds builder-specific data (e.g. the shell mesh of panel and roadbed with element DOF
    maps in full numbering, for stress recovery and VTK output).  ``inputs`` is the JSON-able
    description from which the model was built; its hash keys the modal-basis cache."""

    K: sp.csr_matrix
    C: sp.csr_matrix
    M: sp.csr_matrix
    rails: tuple[RailLine, ...]
    T: sp.csr_matrix | None = None
    parts: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]
