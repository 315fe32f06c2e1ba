"""Wheel tread defects (docs/dynamics.md, "Wheel defects"): the wheel-centre path of a rigid wheel over a
flat against closed-form geometry and a brute-force envelope, the roughness shapes, and the config checks."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.dynamics.wheel_defects import (
    NewFlat,
    Polygon,
    RoundedFlat,
    WheelRoughness,
    rounded_flat_depth,
)
from slabtrack.errors import SlabtrackInputError

R = 0.46


def brute_force_drop(shape, x: np.ndarray, radius: float, n: int = 400_001, half: float = 0.06) -> np.ndarray:
    """Drop of the wheel centre by direct geometry (independent of the module): the tread as Cartesian
    points (ρ sin θ, −ρ cos θ) around the centre on a fine grid of θ, rotated by the rolled angle; the
    centre height is minus the lowest point."""
    out = np.empty(x.size)
    th = np.linspace(-half, half, n) / radius  # tread angle from the defect's centre
    rho = radius + shape(th * radius)
    px, py = rho * np.sin(th), -rho * np.cos(th)
    for i, xi in enumerate(x):
        phi = xi / radius  # wheel turned so that tread angle φ is at the bottom
        y = py * np.cos(phi) - px * np.sin(phi)  # = −ρ cos(θ − φ), the vertical coordinate after the rotation
        out[i] = radius + y.min()  # height above the rail = −min y; drop = R − height
    return out


def test_new_flat_centre_path_is_a_circle_rolling_over_a_chord():
    """A circle with a chord of length L (half-angle α = asin(L/D)) rolling on a line pivots about the chord's
    edges: the centre drops by R(1 − cos(α − |s|/R)) for |s| ≤ Rα, and by the depth d = R(1 − cos α) at s = 0
    (closed form of plane geometry), to 1e-9 m."""
    for L in (0.02, 0.05, 0.1):
        flat = NewFlat(L, R)
        a = np.arcsin(L / (2 * R))
        assert flat.depth == pytest.approx(R * (1 - np.cos(a)), rel=1e-14)
        wheel = WheelRoughness(R, ((flat, 12.0),))
        s = np.linspace(-0.08, 0.08, 3001)
        p = wheel.centre_path(12.0 + s)
        ref = np.where(np.abs(s) <= R * a, R * (1 - np.cos(a - np.abs(s) / R)), 0.0)
        assert np.max(np.abs(p - ref)) < 1e-9
        # one circumference later the flat comes round again
        assert wheel.centre_path(np.array([12.0 + 2 * np.pi * R]))[0] == pytest.approx(flat.depth, abs=1e-9)


@pytest.mark.parametrize("convention", ["same_length", "from_new_flat"])
def test_rounded_flat_against_brute_force_envelope(convention):
    """Rounded 50 mm flat (z = −(d/2)(1 − cos 2πs/L)): the path against the lowest point of the rotated tread over
    400 001 points (:func:`brute_force_drop`); the default depth L²/(16R) bridges the concave middle, so the
    centre drops less than d."""
    length, depth = rounded_flat_depth(0.05, R, convention)
    flat = RoundedFlat(length, depth)
    wheel = WheelRoughness(R, ((flat, 0.0),))
    s = np.linspace(-0.05, 0.05, 401)
    p = wheel.centre_path(s)
    ref = brute_force_drop(flat, s, R)
    assert np.max(np.abs(p - ref)) < 2e-9
    assert p.max() < depth  # bridging
    if convention == "same_length":
        assert depth == pytest.approx(0.05**2 / (16 * R))
    else:
        assert depth == pytest.approx(NewFlat(0.05, R).depth) and length == pytest.approx(np.sqrt(16 * R * depth))


def test_small_polygon_path_follows_the_tread():
    """A polygon whose curvature stays below the wheel's keeps contact everywhere (no bridging): maximising
    (R + r(x + u)) cos(u/R) to second order gives u* = R r' and p = −r − R r'²/2 (the contact runs ahead
    on a rising tread), and the path is periodic in πD."""
    poly = Polygon(np.array([5, 11]), np.array([2e-5, 5e-6]), np.array([0.3, 1.0]), R)
    wheel = WheelRoughness(R, ((poly, 1.0),))
    x = np.linspace(0, 2 * np.pi * R, 2001)
    p = wheel.centre_path(x)
    r = wheel.roughness(x)
    th = (x - 1.0) / R
    dr = -(poly.amplitudes * poly.orders / R * np.sin(np.multiply.outer(th, poly.orders) + poly.phases)).sum(axis=1)
    assert np.max(np.abs(p + r + 0.5 * R * dr**2)) < 2e-9  # against 2.6e-8 of the second-order term itself
    np.testing.assert_allclose(wheel.centre_path(x + 2 * np.pi * R), p, atol=1e-12)


def test_round_wheel_has_no_path():
    assert np.all(WheelRoughness(R, ((RoundedFlat(0.05, 3e-4), 0.0),)).centre_path(np.array([1.0, 2.0])) == 0.0)


# --------------------------------------------------------------------------------------- config


def _cfg(defect: dict, **vehicle):
    return load_config(overrides={"vehicle": {"wheel_defects": [defect], **vehicle}})


@pytest.mark.parametrize(("defect", "field", "match"), [
    ({"type": "flat", "length": 0.95}, "vehicle.wheel_defects.0.length", "diameter"),
    ({"type": "flat", "length": 0.0}, "vehicle.wheel_defects.0.length", "must be > 0 m"),
    ({"type": "flat"}, "vehicle.wheel_defects.0.length", "required"),
    ({"type": "flat", "length": 0.05, "depth": 1e-3}, "vehicle.wheel_defects.0.depth", "follows from its length"),
    ({"type": "flat", "length": 0.05, "orders": [2]}, "vehicle.wheel_defects.0.orders", "not a field"),
    ({"type": "polygon", "orders": [0], "amplitudes": [1e-5]}, "vehicle.wheel_defects.0.orders.0", "≥ 1"),
    ({"type": "polygon", "orders": [3], "amplitudes": [-1e-5]}, "vehicle.wheel_defects.0.amplitudes.0", "≥ 0"),
    ({"type": "polygon", "orders": [3], "amplitudes": [0.5]}, "vehicle.wheel_defects.0.amplitudes.0", "radius"),
    ({"type": "polygon", "orders": [3, 4], "amplitudes": [1e-5]}, "vehicle.wheel_defects.0.amplitudes", "per order"),
    ({"type": "flat", "length": 0.05, "wheelset": 3}, "vehicle.wheel_defects.0.wheelset", "2 wheelset"),
    ({"type": "flat", "length": 0.05, "side": "middle"}, "vehicle.wheel_defects.0.side", "left"),
    ({"type": "flat", "length": 0.05, "position": float("nan")}, "vehicle.wheel_defects.0.position", "finite"),
    ({"type": "profile"}, "vehicle.wheel_defects.0.file", "required"),
])
def test_bad_defects_are_refused_naming_the_field(defect, field, match):
    with pytest.raises(SlabtrackInputError, match=match) as err:
        _cfg(defect)
    assert err.value.field == field


def test_defaults_are_key_neutral():
    from slabtrack.config import SlabtrackConfig

    dump = SlabtrackConfig().model_dump(mode="json")["vehicle"]
    assert not {"wheel_radius", "wheel_defects", "defect_phases"} & set(dump)
    used = _cfg({"type": "flat", "length": 0.05}).model_dump(mode="json")["vehicle"]
    assert used["wheel_defects"][0]["length"] == 0.05


def test_long_flat_warns(capsys):
    from slabtrack.config.base import set_quiet

    set_quiet(False)
    _cfg({"type": "flat", "length": 0.12})
    assert "vehicle.wheel_defects.0.length" in capsys.readouterr().err


def _write(tmp_path, text: str):
    p = tmp_path / "wheel.csv"
    p.write_text(text)
    return str(p)


def test_measured_profile_reads_and_is_checked(tmp_path):
    th = np.linspace(0, 2 * np.pi, 65)
    r = 1e-5 * np.cos(3 * th)
    good = "theta_rad,r_m\n" + "\n".join(f"{a:.17g},{b:.17g}" for a, b in zip(th, r, strict=True)) + "\n"
    cfg = _cfg({"type": "profile", "file": _write(tmp_path, good)})
    assert cfg.vehicle.wheel_defects[0].type == "profile"
    rows = good.splitlines()
    bad_nan = "\n".join(rows[:5] + ["0.4,nan"] + rows[6:])
    with pytest.raises(SlabtrackInputError, match="line 6: NaN") as err:
        _cfg({"type": "profile", "file": _write(tmp_path, bad_nan)})
    assert err.value.field == "vehicle.wheel_defects.0.file"
    unsorted = "\n".join(rows[:4] + [rows[5], rows[4]] + rows[6:])
    with pytest.raises(SlabtrackInputError, match="line 6: theta_rad is not increasing"):
        _cfg({"type": "profile", "file": _write(tmp_path, unsorted)})
    jump = "\n".join(rows[:-1] + [f"{2 * np.pi:.17g},2e-5"])
    with pytest.raises(SlabtrackInputError, match="line 66: non-periodic ends"):
        _cfg({"type": "profile", "file": _write(tmp_path, jump)})
    short = "\n".join(rows[:-3])
    with pytest.raises(SlabtrackInputError, match="one revolution"):
        _cfg({"type": "profile", "file": _write(tmp_path, short)})


def test_measured_profile_equals_the_polygon_it_samples():
    """Cross-check of two representations: a measured revolution sampled from a polygon (720 points, periodic
    cubic spline) gives the polygon's roughness and wheel-centre path (spline error ~ a (nΔθ)⁴/384 < 1e-10 m)."""
    from slabtrack.dynamics.wheel_defects import MeasuredProfile

    poly = Polygon(np.array([3, 7]), np.array([3e-5, 1e-5]), np.array([0.2, 1.3]), R)
    th = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    meas = MeasuredProfile(th, poly(th * R), R)
    x = np.linspace(0, 2 * np.pi * R, 997)
    a, b = WheelRoughness(R, ((poly, 0.5),)), WheelRoughness(R, ((meas, 0.5),))
    assert np.max(np.abs(a.roughness(x) - b.roughness(x))) < 1e-10
    assert np.max(np.abs(a.centre_path(x) - b.centre_path(x))) < 1e-10
