"""Curling: a linear temperature difference through the panel as a static load of the 3D track
(docs/fe_model.md, Curling).

ΔT = T_top − T_bottom (K) over the panel depth t₁ with expansion coefficient α gives the stress-free
curvature κ₀ = −α ΔT/t₁ in x and y (z downward, sagging positive: a free panel with a warm top arches
up at its centre, hogging; held flat by its support it takes sagging moments, bottom in tension).  Shell panels take the initial-curvature load ∫ B_bᵀ D_b κ₀ dA
(``shell8.initial_curvature_load``); panel beams the end moments ∓E I_y κ₀ on θy of their two nodes
(∫ dN_θy/dx dx); the roadbed is not heated [assumption].  The moments of the state q are
M = D_b (κ(q) − κ₀): the recovery's D_b κ less :func:`curling_moment_offset`.
"""

from __future__ import annotations

import numpy as np

from slabtrack.fe.elements import frame, shell8
from slabtrack.fe.model import TrackModel


def curling_curvature(delta_T: float, alpha: float, t: float) -> float:
    """κ₀ = −α ΔT / t (1/m) of a linear temperature drop ΔT = T_top − T_bottom (K) over a depth t (m)."""
    return -float(alpha) * float(delta_T) / float(t)


def curling_load(model: TrackModel, delta_T: float, alpha: float) -> np.ndarray:
    """Reduced load vector (N, N·m) of the curling of every panel of a 3D track (module doc).

    Parameters
    ----------
    model : TrackModel
        A ``fe.track3d`` model.
    delta_T : float
        T_top − T_bottom of the panel, K.
    alpha : float
        Thermal expansion coefficient, 1/K.

    Returns
    -------
    numpy.ndarray
        (n_dofs,) the load in the reduced numbering."""
    parts = model.parts3d
    pan = model.inputs["panel"]
    kappa = curling_curvature(delta_T, alpha, pan["t"])
    f = np.zeros(parts.dofs.n_full_dofs)
    sh = parts.shell
    if sh is not None:
        el = np.arange(sh.n_panel_elements)
        xy = np.asarray(sh.nodes)[np.asarray(sh.elements)[el]][..., :2]
        fe = shell8.initial_curvature_load(xy, np.asarray(sh.thickness)[el], np.asarray(sh.E)[el],
                                           np.asarray(sh.nu)[el], (kappa, kappa, 0.0))
        np.add.at(f, np.asarray(sh.element_dofs)[el][:, shell8.PLATE_DOFS], fe)
    be = np.asarray(parts.beams.elements)
    pb = np.flatnonzero(np.asarray(parts.beams.is_panel))
    if pb.size:
        sec = frame.rect_section(model.inputs["design"]["w1"], pan["t"], pan["E"], pan["nu"], pan["rho"])
        d = np.asarray(parts.beams.node_dofs)[be[pb]]  # (n, 2, 6)
        np.add.at(f, d[:, 0, 4], -sec.EI_y * kappa)
        np.add.at(f, d[:, 1, 4], sec.EI_y * kappa)
    return np.asarray(model.T.T @ f).ravel()


def curling_moment_offset(model: TrackModel, delta_T: float, alpha: float) -> np.ndarray:
    """D_b κ₀ (3,) of the panel, N·m/m: the panel moments of a curled state are the recovered ones less
    this (roadbed points: none)."""
    pan = model.inputs["panel"]
    kappa = curling_curvature(delta_T, alpha, pan["t"])
    return shell8.initial_curvature_moments(pan["t"], pan["E"], pan["nu"], (kappa, kappa, 0.0))[0]
