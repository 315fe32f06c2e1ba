"""The settled rail seen by the vehicle (docs/fe_model.md, Settlement): with
``track.foundation.settlement.rail_profile`` the static rail deflection of the settled state
(``fe.foundation_loads.settlement_state``, w downward = a dip, the sign of the irregularity) is added
to each rail's irregularity profile, on the measured-profile grid."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from slabtrack.dynamics.irregularity import MEASURED_DX, GridProfile, Irregularity, SumProfile
from slabtrack.fe.foundation_loads import rail_deflection, settlement_state
from slabtrack.fe.model import TrackModel


def settled_irregularity(irr: Irregularity, model: TrackModel, config) -> Irregularity:
    """``irr`` plus the settled rails of ``model`` (unchanged without a settlement or with
    ``rail_profile = false``).

    Parameters
    ----------
    irr : Irregularity
        The rails' irregularity profiles (m, r > 0 a dip).
    model : TrackModel
        The track the vehicle runs on (3D or 2D).
    config : SlabtrackConfig
        Its configuration (``track.foundation.settlement``).

    Returns
    -------
    Irregularity
        The profiles with the static rail deflection under the settlement added (m)."""
    st = config.track.foundation.settlement
    if st is None or not st.rail_profile:
        return irr
    q = settlement_state(model, config)
    rails = []
    peak = 0.0
    for r, profile in enumerate(irr.rails):
        x = np.asarray(model.rails[r].x)
        n = int(np.floor((x[-1] - x[0]) / MEASURED_DX)) + 1
        w = rail_deflection(model, q, r, x[0] + np.arange(n) * MEASURED_DX)
        peak = max(peak, float(np.abs(w).max()))
        rails.append(SumProfile((profile, GridProfile(float(x[0]), MEASURED_DX, w))))
    meta = dict(irr.meta or {}) | {"settlement": {"shape": st.shape, "max_rail_deflection_m": peak}}
    return replace(irr, rails=tuple(rails), meta=meta)
