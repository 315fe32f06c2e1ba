"""CO2 emission functions (paper Eq. 1 and Section 5.3)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def concrete_co2_per_m(
    alpha_c: float, c_panel: float, w1: ArrayLike, t1: ArrayLike, c_roadbed: float, w2: ArrayLike, t2: ArrayLike
) -> np.ndarray | float:
    """Cement CO2 per metre of track, f = α_c (c_i w1 t1 + c_r w2 t2) (paper Eq. 1), kg CO2/m.

    ``alpha_c`` in kg CO2/kg cement, cement contents in kg/m³, dimensions in m; broadcasts over arrays."""
    return alpha_c * (c_panel * np.asarray(w1) * np.asarray(t1) + c_roadbed * np.asarray(w2) * np.asarray(t2))


def steel_co2(alpha_s: float, steel_mass: ArrayLike) -> np.ndarray | float:
    """CO2 of reinforcing steel, α_s · m_s (paper Section 5.3, α_s = 0.548 kg CO2/kg), kg CO2."""
    return alpha_s * np.asarray(steel_mass)
