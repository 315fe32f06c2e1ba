"""Options of one passage: the evaluation window, the moving-load vehicle, the rigid base in 3D."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.dynamics.passage import build_track, evaluation_zone, statistics_zone, vehicle_for


@pytest.fixture(scope="module")
def cfg_track():
    cfg = load_config(overrides={"track": {"layout": {"n_seats": 24, "shell_panels": 1}}})
    return cfg, build_track(cfg, "uncracked", "2d")


def test_evaluation_window_options(cfg_track):
    """``shell_zone`` is the shell zone (2D: the middle panel, 5.2 m centred on the 15.6 m model),
    ``middle`` the middle third, ``whole`` no zone (definitions)."""
    cfg, track = cfg_track
    z = statistics_zone(track, cfg)
    assert z == evaluation_zone(track, cfg) and z == pytest.approx((5.2, 10.4))
    mid = statistics_zone(track, cfg.updated({"simulation": {"evaluation": "middle"}}))
    assert mid == pytest.approx((5.2, 10.4))  # one panel of three: the same here
    assert statistics_zone(track, cfg.updated({"simulation": {"evaluation": "whole"}})) is None


def test_moving_load_vehicle_and_rigid_base_3d():
    """The moving load: one DOF per rail, f_ext = the load (P_0 by default, or ``vehicle.moving_load``);
    the 3D rigid-base track has two independent rails at ±y with identical matrices per rail."""
    cfg = load_config(overrides={"vehicle": {"type": "moving_load", "moving_load": 1.0e5},
                                 "track": {"base": "rigid", "layout": {"n_seats": 12}}})
    v2, v3 = vehicle_for(cfg, "2d"), vehicle_for(cfg, "3d")
    assert v2.n_contacts == 1 and v3.n_contacts == 2
    assert v2.static_wheel_load == pytest.approx(1.0e5) and v3.static_wheel_load == pytest.approx(1.0e5)
    t3 = build_track(cfg, "uncracked", "3d")
    assert [r.y for r in t3.rails] == [0.75, -0.75]
    a, b = t3.rails[0].w_dofs, t3.rails[1].w_dofs
    ok = (a >= 0) & (b >= 0)
    K = t3.K.toarray()
    assert np.allclose(K[np.ix_(a[ok], a[ok])], K[np.ix_(b[ok], b[ok])])
    assert np.all(K[np.ix_(a[ok], b[ok])] == 0)
