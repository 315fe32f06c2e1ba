"""A moving bogie passing from a soft to a stiff foundation on the 2D model (a ``[[track.foundation.zones]]``
step), modal superposition against the direct integration of the same model.

Reference: our direct Newmark (β = ¼, γ = ½) integration of the full FE matrices with Newton on Hertz
(``dynamics.newmark``; an independent time integrator, no modes).  With all modes kept, the modal
solution equals it to the time-discretisation error: max |ΔF| < 0.2 % of P₀ at h = 10⁻⁵ s (the tolerance
of the uniform-track comparison in tests/test_interaction.py)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.config.dynamics import VehicleConfig
from slabtrack.config.modal import ModalConfig
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import Irregularity, RailProfile
from slabtrack.dynamics.newmark import simulate_newmark
from slabtrack.dynamics.vehicle import build_half_bogie_2d
from slabtrack.fe.track2d import build_track2d
from slabtrack.modal.solve import modal_basis

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def test_stiffness_step_modal_against_newmark():
    n, l = 24, 0.65
    L = n * l
    soft, stiff = 50e6, 400e6
    cfg = load_config(None, {"track": {
        "layout": {"n_seats": n, "seats_per_panel": 4}, "mesh": {"rail_elements_per_bay": 2},
        "foundation": {"stiffness": soft, "damping": 41e3,
                       "zones": [{"x_min": L / 2, "x_max": L, "y_min": -1.6, "y_max": 1.6, "stiffness": stiff}]}}})
    model = build_track2d(cfg)
    basis = modal_basis(model, ModalConfig(all_modes=True, method="dense"), cache=False)
    vehicle = build_half_bogie_2d(VehicleConfig())
    flat = Irregularity((RailProfile(np.zeros(1), np.zeros(1), np.zeros(1)),))
    geo = RunGeometry(speed=250 / 3.6, x_start=4.0, duration=0.06, time_step=1e-5)
    rail = {"rail_EI": cfg.track.rail.EI, "rail_kappa_GA": cfg.track.rail.kappa_GA}
    pm = simulate_modal(basis, vehicle, flat, geo, **rail)
    pn = simulate_newmark(model, vehicle, flat, geo, **rail)
    P0 = vehicle.static_wheel_load
    assert np.abs(pm.contact_force - pn.contact_force).max() < 2e-3 * P0
    # the step is in the run: the front wheel starts on the soft and ends on the stiff bed
    front = int(np.argmax(pn.contact_x[0]))
    assert pn.contact_x[0, front] < L / 2 - 1.0 < L / 2 + 1.0 < pn.contact_x[-1, front]
    w0, w1 = pn.rail_displacement[:200, front].mean(), pn.rail_displacement[-200:, front].mean()
    assert w1 < 0.85 * w0
    np.testing.assert_allclose(pm.rail_displacement, pn.rail_displacement, atol=2e-3 * w0)
