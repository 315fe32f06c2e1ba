"""Rail nodal loads of a passage's contact forces: the load vector of the static corrections (the
residual quasi-static response of the truncated modes, docs/modal.md) for the stress path
(:mod:`slabtrack.stress.superposition`) and the receivers (:mod:`slabtrack.dynamics.receivers`)."""

from __future__ import annotations

import numpy as np

from slabtrack.fe.elements.beam import rail_point_weights
from slabtrack.fe.model import TrackModel


def rail_load_matrix(
    model: TrackModel, passage, sample_idx: np.ndarray, rail_dofs: np.ndarray, rail_EI: float, rail_kappa_GA: float
) -> np.ndarray:
    """Rail nodal loads f (n_rd, n_t) of the contact forces at the samples (N_w of the rail element, docs/modal.md).

    Loads on DOFs outside ``rail_dofs`` are dropped; force positive downward (= w)."""
    col = -np.ones(model.n_dofs, dtype=np.int64)
    col[rail_dofs] = np.arange(rail_dofs.size)
    x = passage.contact_x[sample_idx]
    F = passage.contact_force[sample_idx]
    out = np.zeros((rail_dofs.size, sample_idx.size))
    tcols = np.arange(sample_idx.size)
    for j in range(x.shape[1]):
        rl = model.rails[int(passage.contact_rail[j])]
        nodes, N = rail_point_weights(rl.x, x[:, j], rail_EI, rail_kappa_GA)
        dofs = np.stack([rl.w_dofs[nodes[:, 0]], rl.theta_dofs[nodes[:, 0]],
                         rl.w_dofs[nodes[:, 1]], rl.theta_dofs[nodes[:, 1]]], axis=1)
        for a in range(4):
            d = dofs[:, a]
            c = np.where(d >= 0, col[np.maximum(d, 0)], -1)
            ok = c >= 0
            np.add.at(out, (c[ok], tcols[ok]), N[ok, a] * F[ok, j])
    return out
