"""``[[vehicle.wheel_defects]]``: wheel flats and out-of-round wheels (docs/dynamics.md, "Wheel defects").

The schema of one defect and the checks that need the wheel (radius, wheelsets), made by
:func:`check_wheel_defects` from :class:`~slabtrack.config.dynamics.VehicleConfig`; a measured
roughness file is read and checked here, at the boundary, so a bad file stops the run before any work.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError

from slabtrack.config.base import StrictModel, warn_input

#: A flat longer than this (m) is unusual (EN 15313 in-service limits are about 60 mm on large wheels).
FLAT_LENGTH_WARNING = 0.1
#: The last row of a measured revolution must repeat the first one within this, m.
PERIODIC_TOLERANCE = 1e-6


class WheelDefectConfig(StrictModel):
    """One wheel defect.  ``type = "flat"`` (``length``, ``shape`` new|rounded, for rounded optionally
    ``depth`` or ``depth_convention``), ``"polygon"`` (``orders``, ``amplitudes``, ``phases``) or
    ``"profile"`` (``file``: CSV ``theta_rad,r_m`` or ``s_m,r_m`` over one revolution)."""

    type: Literal["flat", "polygon", "profile"] = Field(description="defect kind")
    wheelset: int = Field(default=1, ge=1, le=100, description="1 = leading wheelset (as in the vehicle model)")
    side: Literal["left", "right", "both"] = Field(
        default="both", description="wheel(s) of the wheelset; ignored by the one-rail (2D) model")
    position: float | None = Field(
        default=None, ge=-1e5, le=1e5,
        description="track x where the defect's centre first touches the rail, m; None: the middle of the evaluation window")
    length: float | None = Field(default=None, gt=0, le=10.0, description="flat length L (the chord of a new flat), m")
    shape: Literal["new", "rounded"] | None = Field(default=None, description="flat shape (default new)")
    depth: float | None = Field(default=None, gt=0, le=0.1, description="rounded flat depth, m; None: by depth_convention")
    depth_convention: Literal["same_length", "from_new_flat"] | None = Field(
        default=None, description="rounded flat: d = L²/(16R) over L (same_length, default) or the new flat's depth "
                                  "over the longer rounded length √(16Rd) (from_new_flat)")
    orders: list[int] | None = Field(default=None, description="polygon orders n (≥ 1)")
    amplitudes: list[float] | None = Field(default=None, description="polygon amplitudes, m")
    phases: list[float] | None = Field(default=None, description="polygon phases, rad (default 0)")
    file: str | None = Field(default=None, description="measured roughness around the wheel, CSV (theta_rad,r_m or s_m,r_m)")


_FIELDS_OF = {"flat": {"length", "shape", "depth", "depth_convention"},
              "polygon": {"orders", "amplitudes", "phases"},
              "profile": {"file"}}
_COMMON = {"type", "wheelset", "side", "position"}


def _fail(loc: tuple[Any, ...], message: str, value: Any) -> None:
    """Raise a validation error at ``loc`` (relative to the vehicle section), so the message names the field."""
    raise ValidationError.from_exception_data(
        "VehicleConfig", [InitErrorDetails(type=PydanticCustomError("value_error", message), loc=loc, input=value)])


def check_wheel_defects(defects: list[WheelDefectConfig], radius: float, n_wheelsets: int) -> None:
    """Cross-field limits of every defect (the wheel radius R and the number of wheelsets known), raised as
    validation errors naming ``wheel_defects.<i>.<field>``; a measured file is read and checked."""
    D = 2.0 * radius
    for i, d in enumerate(defects):
        loc = ("wheel_defects", i)
        given = {n for n in d.model_fields_set - _COMMON if getattr(d, n) is not None}  # a dump writes None back
        for name in sorted(given - _FIELDS_OF[d.type]):
            _fail(loc + (name,), f"not a field of a {d.type} defect", getattr(d, name))
        if d.wheelset > n_wheelsets:
            _fail(loc + ("wheelset",), f"the vehicle has {n_wheelsets} wheelset(s)", d.wheelset)
        if d.type == "flat":
            _check_flat(d, loc, radius, D)
        elif d.type == "polygon":
            _check_polygon(d, loc, radius)
        else:
            if d.file is None:
                _fail(loc + ("file",), "required for a profile defect", None)
            read_wheel_profile(d.file, radius, loc + ("file",))


def _check_flat(d: WheelDefectConfig, loc: tuple[Any, ...], radius: float, D: float) -> None:
    if d.length is None:
        _fail(loc + ("length",), "required for a flat (m)", None)
    if not d.length < D:
        _fail(loc + ("length",), f"must be < the wheel diameter {D:g} m", d.length)
    if d.length > FLAT_LENGTH_WARNING:
        warn_input(f"vehicle.wheel_defects.{loc[1]}.length",
                   f"{d.length:g} m is longer than the usual {FLAT_LENGTH_WARNING:g} m; check the value and unit")
    if d.shape in (None, "new"):
        for name in ("depth", "depth_convention"):
            if getattr(d, name) is not None:
                _fail(loc + (name,), "a new flat's depth follows from its length, R(1 − cos(asin(L/D)))", getattr(d, name))
    elif d.depth is not None and d.depth_convention is not None:
        _fail(loc + ("depth",), "give depth or depth_convention, not both", d.depth)
    elif d.depth is not None and not d.depth < radius:
        _fail(loc + ("depth",), f"must be < the wheel radius {radius:g} m", d.depth)
    elif d.depth_convention == "from_new_flat" and not math.sqrt(16 * radius * radius * (1 - math.cos(math.asin(d.length / D)))) < math.pi * radius:
        _fail(loc + ("length",), "the rounded length √(16Rd) of this new flat exceeds half the circumference", d.length)


def _check_polygon(d: WheelDefectConfig, loc: tuple[Any, ...], radius: float) -> None:
    if not d.orders:
        _fail(loc + ("orders",), "required for a polygon (a list of orders ≥ 1)", d.orders)
    if d.amplitudes is None or len(d.amplitudes) != len(d.orders):
        _fail(loc + ("amplitudes",), f"needs one amplitude (m) per order ({len(d.orders)})", d.amplitudes)
    if d.phases is not None and len(d.phases) != len(d.orders):
        _fail(loc + ("phases",), f"needs one phase (rad) per order ({len(d.orders)})", d.phases)
    for k, n in enumerate(d.orders):
        if n < 1:
            _fail(loc + ("orders", k), "must be ≥ 1", n)
    for k, a in enumerate(d.amplitudes):
        if not 0 <= a < radius:
            _fail(loc + ("amplitudes", k), f"must be ≥ 0 and < the wheel radius {radius:g} m", a)
    for k, p in enumerate(d.phases or ()):
        if not abs(p) <= 100.0:
            _fail(loc + ("phases", k), "must lie in [−100, 100] rad", p)


def read_wheel_profile(path: str | Path, radius: float, loc: tuple[Any, ...] = ("file",)) -> tuple[np.ndarray, np.ndarray]:
    """(θ rad, r m) of a measured revolution from a CSV with the header ``theta_rad,r_m`` or ``s_m,r_m``
    (s the arc length, m, θ = s/R).  One revolution: θ increasing, the last row at θ_0 + 2π repeating
    the first r (within :data:`PERIODIC_TOLERANCE`), which is dropped.  Bad files are refused with the
    file and the line."""
    p = Path(path)

    def bad(message: str) -> None:
        _fail(loc, f"{p}: {message}", str(path))

    if not p.is_file():
        bad("file not found")
    rows: list[tuple[int, list[str]]] = [(n, ln.split(",")) for n, ln in enumerate(p.read_text().splitlines(), 1)
                                         if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        bad("empty file")
    head = [h.strip() for h in rows[0][1]]
    if head not in (["theta_rad", "r_m"], ["s_m", "r_m"]):
        bad(f"line {rows[0][0]}: the header must be theta_rad,r_m or s_m,r_m")
    scale = 1.0 if head[0] == "theta_rad" else 1.0 / radius
    th, r = [], []
    for n, cells in rows[1:]:
        try:
            a, b = (float(c) for c in cells)
        except ValueError:
            bad(f"line {n}: expected two numbers")
        if not (math.isfinite(a) and math.isfinite(b)):
            bad(f"line {n}: NaN or infinite value")
        if th and a * scale <= th[-1]:
            bad(f"line {n}: {head[0]} is not increasing")
        if abs(b) >= radius:
            bad(f"line {n}: |r| = {abs(b):g} m is not below the wheel radius (values must be in m)")
        th.append(a * scale)
        r.append(b)
    if len(th) < 5:
        bad(f"only {len(th)} rows (need at least 5)")
    span = th[-1] - th[0]
    last = rows[-1][0]
    if abs(span - 2 * math.pi) > 1e-6 * 2 * math.pi:
        bad(f"line {last}: the rows must cover exactly one revolution ({2 * math.pi:.6g} rad, "
            f"{2 * math.pi * radius:.6g} m), got {span * (1.0 if scale == 1.0 else radius):.6g}")
    if abs(r[-1] - r[0]) > PERIODIC_TOLERANCE:
        bad(f"line {last}: non-periodic ends, r = {r[-1]:g} m at the end against {r[0]:g} m at the start")
    return np.asarray(th[:-1]), np.asarray(r[:-1])
