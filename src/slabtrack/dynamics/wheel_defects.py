"""Wheel tread defects: the roughness around a wheel and the path of the wheel centre rolling over it.

docs/dynamics.md, "Wheel defects".  Coordinates: ``x`` (m) along the track; a wheel of nominal radius R
rolls without slip, so the wheel surface point that touches the rail at x (for a round wheel) is the
point at arc length x from any reference, and the tread is periodic in the circumference C = 2πR = πD.
A defect placed at ``position`` has its centre under the wheel when the wheel's contact is at
``position`` (and again every C).  The roughness r (m) is the radial deviation of the tread from the
circle, negative where material is missing (a flat), so the tread radius is ρ = R + r.

Shapes (per wheel, summed when several defects sit on one wheel):

* :class:`NewFlat` — the sharp flat: a chord of length L, half-angle α = asin(L/D), depth
  d = R(1 − cos α); on the chord ρ(θ) = R cos α / cos θ.
* :class:`RoundedFlat` — the worn flat: r(u) = −(d/2)(1 + cos(2πu/L)) for |u| < L/2, u the arc length from
  the centre (the usual z = −(d/2)(1 − cos(2πs/L)), s = u + L/2 ∈ [0, L]).
* :class:`Polygon` — out-of-round wheel: r(θ) = Σ a_k cos(n_k θ + φ_k), θ = (x − position)/R.
* :class:`MeasuredProfile` — r(θ) from a measured revolution, periodic cubic spline.

**Wheel-centre path** (:meth:`WheelRoughness.centre_path`): a rigid wheel on a straight rigid rail
rests on the tread point that reaches lowest, so the height of the centre above the rail with the
wheel at x is h(x) = max_u ρ(x + u) cos(u/R) (u the arc distance of a tread point from the nominal
contact, u/R its angle from the downward vertical).  Where the tread is concave the maximum jumps
over it (the wheel bridges the hollow and rests on its edges).  The path that enters the contact is
the drop of the centre p(x) = R − h(x) (m, downward positive): the tread point under the centre is p
closer to it, so the compression falls by p as over a rail dip of depth p, and in the Hertz law
δ = w_wheel − w_rail − (r_rail + p) (docs/dynamics.md, Model; r_rail > 0 a dip).  The contact point is taken at the
wheel centre's x (its shift along the track, at most R·α ≈ 25 mm for a 50 mm flat, is neglected).
The maximum is taken over a uniform grid of tread points (:data:`GRID_SPACING`), every breakpoint of
the shapes (the chord's edges) and the nominal point u = 0 — exact for a new flat, and within
(Δ²/8)/R_curvature (< 10⁻⁹ m) on smooth treads.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.config.wheel_defects import WheelDefectConfig, read_wheel_profile

#: Spacing of the tread points over which the wheel-centre envelope is maximised, m.
GRID_SPACING = 5e-5
#: Evaluation points per vectorised block of the envelope (bounds the memory to ~block × window).
BLOCK = 2048


@dataclass(frozen=True)
class NewFlat:
    """The sharp (new) flat: a chord of length ``length`` (m) on a wheel of radius ``radius`` (m)."""

    length: float
    radius: float

    @property
    def half_angle(self) -> float:
        """α = asin(L/D), rad."""
        return float(np.arcsin(self.length / (2.0 * self.radius)))

    @property
    def depth(self) -> float:
        """d = R(1 − cos α), m."""
        return float(self.radius * (1.0 - np.cos(self.half_angle)))

    @property
    def half_extent(self) -> float:
        """Arc half-length of the tread that the chord replaces, R α, m."""
        return self.radius * self.half_angle

    def breakpoints(self) -> np.ndarray:
        """Arc positions of the chord's edges, m."""
        return np.array([-self.half_extent, self.half_extent])

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """r (m) at arc positions ``u`` (m) from the flat's centre, |u| ≤ C/2."""
        R, a = self.radius, self.half_angle
        th = np.asarray(u, dtype=float) / R
        inside = np.abs(th) < a
        c = np.cos(np.where(inside, th, 0.0))
        return np.where(inside, R * np.cos(a) / c - R, 0.0)


@dataclass(frozen=True)
class RoundedFlat:
    """The worn flat of length ``length`` (m, arc) and depth ``depth`` (m): r = −(d/2)(1 + cos(2πu/L))."""

    length: float
    depth: float

    @property
    def half_extent(self) -> float:
        return 0.5 * self.length

    def breakpoints(self) -> np.ndarray:
        return np.array([-self.half_extent, 0.0, self.half_extent])

    def __call__(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        inside = np.abs(u) < 0.5 * self.length
        return np.where(inside, -0.5 * self.depth * (1.0 + np.cos(2.0 * np.pi * u / self.length)), 0.0)


@dataclass(frozen=True)
class Polygon:
    """Out-of-round wheel: r(θ) = Σ a_k cos(n_k θ + φ_k), θ = u/R (orders n, amplitudes a in m, phases φ in rad)."""

    orders: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    radius: float
    half_extent: float | None = None  # rough all round (no impact site)

    def breakpoints(self) -> np.ndarray:
        return np.zeros(0)

    def __call__(self, u: np.ndarray) -> np.ndarray:
        th = np.asarray(u, dtype=float) / self.radius
        arg = np.multiply.outer(th, self.orders) + self.phases
        return np.cos(arg) @ self.amplitudes


@dataclass(frozen=True)
class MeasuredProfile:
    """r(θ) of a measured revolution (θ rad from the defect's reference point, r m), periodic cubic spline."""

    theta: np.ndarray
    r: np.ndarray
    radius: float
    half_extent: float | None = None

    def breakpoints(self) -> np.ndarray:
        return np.zeros(0)

    def __call__(self, u: np.ndarray) -> np.ndarray:
        from scipy.interpolate import CubicSpline

        th = self.theta
        spline = CubicSpline(np.append(th, th[0] + 2 * np.pi), np.append(self.r, self.r[0]), bc_type="periodic")
        return spline(np.mod(np.asarray(u, dtype=float) / self.radius - th[0], 2 * np.pi) + th[0])


def rounded_flat_depth(length: float, radius: float, convention: str = "same_length") -> tuple[float, float]:
    """(arc length, depth) of a rounded flat, m.

    ``same_length`` (default): ``length`` is the rounded flat's own length and d = L²/(16R);
    ``from_new_flat``: ``length`` is that of the new flat it wore from; the depth of that new flat,
    d = R(1 − cos(asin(L/D))), is kept and spread over the rounded length √(16 R d) (≈ √2 L)."""
    if convention == "same_length":
        return float(length), float(length**2 / (16.0 * radius))
    if convention == "from_new_flat":
        d = NewFlat(length, radius).depth
        return float(np.sqrt(16.0 * radius * d)), float(d)
    raise ValueError(f"unknown rounded-flat convention {convention!r}")


@dataclass(frozen=True)
class WheelRoughness:
    """The defects of one wheel: ``parts`` are (shape, position) with position the track x (m) where the
    shape's centre first touches the rail; ``radius`` R (m)."""

    radius: float
    parts: tuple = field(default_factory=tuple)

    @property
    def circumference(self) -> float:
        return 2.0 * np.pi * self.radius

    def _wrap(self, u: np.ndarray) -> np.ndarray:
        C = self.circumference
        return np.mod(np.asarray(u, dtype=float) + 0.5 * C, C) - 0.5 * C

    def roughness(self, x: np.ndarray) -> np.ndarray:
        """r (m) of the tread point that touches at track position ``x`` (m) on a round wheel."""
        x = np.asarray(x, dtype=float)
        out = np.zeros(x.shape)
        for shape, pos in self.parts:
            out = out + shape(self._wrap(x - pos))
        return out

    def _bounds(self) -> tuple[float, float]:
        """(min r, max r) over the tread, m (sampled on the grid and at the breakpoints)."""
        C = self.circumference
        x = np.concatenate([np.arange(0.0, C, GRID_SPACING / 4)] + [pos + s.breakpoints() for s, pos in self.parts])
        r = self.roughness(x)
        return float(min(r.min(), 0.0)), float(r.max())

    def window(self) -> float:
        """Arc half-width (m) beyond which no tread point can carry the wheel: (R + r_max) cos(u/R) must
        reach R + r_min, the value of the nominal point."""
        R = self.radius
        rmin, rmax = self._bounds()
        if rmax <= rmin:
            return 0.0
        return float(R * np.arccos((R + rmin) / (R + rmax))) + 2.0 * GRID_SPACING

    def _candidates(self, lo: float, hi: float) -> np.ndarray:
        """Sorted track positions of the tread points in [lo, hi]: the grid and every breakpoint copy."""
        C = self.circumference
        # the grid is fixed on the wheel (C/Δ an integer, anchored at the first defect) so the path is periodic
        step = C / np.ceil(C / GRID_SPACING)
        x0 = self.parts[0][1]
        grid = x0 + np.arange(np.floor((lo - x0) / step), np.ceil((hi - x0) / step) + 1) * step
        extra = []
        for s, pos in self.parts:
            for b in s.breakpoints():
                k = np.arange(np.floor((lo - pos - b) / C), np.ceil((hi - pos - b) / C) + 1)
                extra.append(pos + b + k * C)
        xs = np.unique(np.concatenate([grid, *extra]))
        return xs[(xs >= lo) & (xs <= hi)]

    def _active(self, x: np.ndarray, half: float) -> np.ndarray:
        """Mask of the points whose window touches a defect (all for a tread rough everywhere)."""
        if any(getattr(s, "half_extent", None) is None for s, _ in self.parts):
            return np.ones(x.shape, dtype=bool)
        act = np.zeros(x.shape, dtype=bool)
        for s, pos in self.parts:
            act |= np.abs(self._wrap(x - pos)) <= s.half_extent + half
        return act

    def centre_path(self, x: np.ndarray) -> np.ndarray:
        """The drop p (m, downward positive) of the wheel centre below its round-wheel height with the
        wheel at track positions ``x`` (m): p = R − max_u (R + r(x + u)) cos(u/R) (module docstring)."""
        x = np.asarray(x, dtype=float)
        p = np.zeros(x.shape)
        if not self.parts or x.size == 0:
            return p
        R = self.radius
        W = self.window()
        flat = x.ravel()
        out = p.ravel()
        act = np.flatnonzero(self._active(flat, W))
        if act.size == 0:
            return p
        xa = flat[act]
        xc = self._candidates(float(xa.min()) - W, float(xa.max()) + W)
        rho = R + self.roughness(xc)
        own = R + self.roughness(xa)
        lo_i = np.searchsorted(xc, xa - W, side="left")
        hi_i = np.searchsorted(xc, xa + W, side="right")
        m = int((hi_i - lo_i).max()) if xa.size else 0
        res = np.empty(xa.size)
        for b0 in range(0, xa.size, BLOCK):
            sl = slice(b0, b0 + BLOCK)
            idx = lo_i[sl, None] + np.arange(m)[None, :]
            ok = idx < hi_i[sl, None]
            idx = np.minimum(idx, xc.size - 1)
            val = np.where(ok, rho[idx] * np.cos((xc[idx] - xa[sl, None]) / R), -np.inf)
            res[sl] = np.maximum(val.max(axis=1), own[sl])
        out[act] = R - res
        return p


@dataclass(frozen=True)
class DefectSite:
    """Where a defect with a centre (a flat) meets the rail: contact index, track x of its first impact (m),
    and the arc half-extent (m) over which the wheel leaves its round path."""

    contact: int
    position: float
    half_extent: float
    label: str


@dataclass(frozen=True)
class WheelDefects:
    """The defective wheels of a run: contact index → :class:`WheelRoughness`, and the impact sites."""

    wheels: dict[int, WheelRoughness]
    sites: tuple[DefectSite, ...] = ()

    @property
    def circumference(self) -> float:
        return next(iter(self.wheels.values())).circumference

    def path(self, x: np.ndarray) -> np.ndarray:
        """The wheel-centre path p (n_t, n_c), m, at the contact positions ``x`` (n_t, n_c); zero on round wheels."""
        p = np.zeros(x.shape)
        for j, wheel in self.wheels.items():
            p[:, j] = wheel.centre_path(x[:, j])
        return p


def defect_shape(d: WheelDefectConfig, radius: float):
    """The tread shape of one ``[[vehicle.wheel_defects]]`` entry (validated by the config)."""
    if d.type == "flat":
        if d.shape in (None, "new"):
            return NewFlat(float(d.length), radius)
        if d.depth is not None:
            return RoundedFlat(float(d.length), float(d.depth))
        return RoundedFlat(*rounded_flat_depth(float(d.length), radius, d.depth_convention or "same_length"))
    if d.type == "polygon":
        ph = d.phases if d.phases is not None else [0.0] * len(d.orders)
        return Polygon(np.asarray(d.orders, float), np.asarray(d.amplitudes, float), np.asarray(ph, float), radius)
    theta, r = read_wheel_profile(d.file, radius)
    return MeasuredProfile(theta, r, radius)


def contact_wheelsets(offsets: np.ndarray) -> np.ndarray:
    """1-based wheelset of each contact from its offset along the vehicle (1 = leading, the largest x)."""
    levels = np.unique(np.round(np.asarray(offsets, float), 9))[::-1]
    return np.searchsorted(-levels, -np.round(np.asarray(offsets, float), 9)) + 1


def wheel_defects_for(cfg: VehicleConfig, contact_offset: np.ndarray, contact_side: np.ndarray,
                      default_position: float, shift: float = 0.0) -> WheelDefects | None:
    """The :class:`WheelDefects` of ``cfg.wheel_defects`` on a vehicle with contacts at ``contact_offset`` (m)
    on sides ``contact_side`` (+1 left, −1 right, 0 one rail: every side matches); a defect without a
    position gets ``default_position`` (m); every position moves by ``shift`` (m, the phase sweep).
    None without defects."""
    if not cfg.wheel_defects:
        return None
    R = float(cfg.wheel_radius)
    ws = contact_wheelsets(contact_offset)
    parts: dict[int, list] = {}
    sites = []
    for i, d in enumerate(cfg.wheel_defects):
        shape = defect_shape(d, R)
        pos = (default_position if d.position is None else float(d.position)) + shift
        want = {"left": (1.0, 0.0), "right": (-1.0, 0.0), "both": (1.0, -1.0, 0.0)}[d.side]
        for j in np.flatnonzero((ws == d.wheelset) & np.isin(contact_side, want)):
            parts.setdefault(int(j), []).append((shape, pos))
            if shape.half_extent is not None:
                sites.append(DefectSite(int(j), pos, float(shape.half_extent), f"defect {i + 1}"))
    wheels = {j: WheelRoughness(R, tuple(p)) for j, p in parts.items()}
    return WheelDefects(wheels, tuple(sites)) if wheels else None
