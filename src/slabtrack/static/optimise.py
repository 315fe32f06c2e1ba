"""CO2-optimal dimensions (paper Eqs. 1-3) by a structured global search.

The constraints SF_j ≥ 1 are non-smooth (kinks where the governing check changes, Fig. 6), so no local solver
from one start is used.  Instead, for the widths at their lower bounds (Eq. 2; :func:`width_penalty_check`
shows that wider sections never lower the CO2):

1. for every t1 of a scan, the smallest feasible t2 is found on a vectorised t2 grid (the first passing point,
   which also catches a non-monotone SF) and refined by vectorised bisection — a root of min_j SF_j − 1;
2. CO2(t1, t2_min(t1)) is minimised over t1 by the coarse scan followed by repeated zooming on the best
   bracket (a robust 1D global search on a 1D function with kinks);
3. f_opt = min over the panel classes (Eq. 3).

The result is verified against a dense (t1, t2) grid in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slabtrack.config import SlabtrackConfig
from slabtrack.errors import require_positive
from slabtrack.static.chain import StaticChain
from slabtrack.static.check import active_checks, check_design
from slabtrack.types import PANEL_CLASSES

Array = NDArray[np.float64]

#: Lower bounds of the widths, paper Eq. 2 (EN 16432-2 Annex C recommendations).
W_LOWER = (2.6, 3.2)

_T2_GRID_STEP = 0.01


@dataclass(frozen=True)
class OptimalDesign:
    """Optimum of one panel class (paper Eq. 1) with its safety factors."""

    concrete_class: str
    co2_kg_per_m: float
    t1_m: float
    w1_m: float
    t2_m: float
    w2_m: float
    limiting: str
    safety_factors: dict[str, float]
    axle_load_kg: float
    method_name: str
    feasible: bool = True
    near_active: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict; quantities of an infeasible class are ``None`` (valid JSON, no NaN)."""
        num = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
        return {
            "concrete_class": self.concrete_class,
            "co2_kg_per_m": num(self.co2_kg_per_m),
            "t1_m": num(self.t1_m),
            "w1_m": self.w1_m,
            "t2_m": num(self.t2_m),
            "w2_m": self.w2_m,
            "limiting": self.limiting,
            "near_active": list(self.near_active),
            "safety_factors": dict(self.safety_factors),
            "axle_load_kg": self.axle_load_kg,
            "method_name": self.method_name,
            "feasible": self.feasible,
        }


def _min_sf(chain: StaticChain, names: tuple[str, ...], t1, t2, w1, w2) -> Array:
    r = chain.evaluate(t1, t2, w1, w2)
    return np.min(np.stack([np.broadcast_to(r[f"sf_{n}"], np.broadcast(t1, t2).shape) for n in names]), axis=0)


def min_feasible_t2(
    chain: StaticChain,
    names: tuple[str, ...],
    t1: Array,
    w1: float,
    w2: float,
    t2_max: float,
    tol: float = 1e-5,
    single_layer_allowed: bool = True,
) -> Array:
    """Smallest t2 with min SF ≥ 1 for each t1 (NaN if none ≤ t2_max); vectorised over t1.

    A t2 grid (step 5 mm, starting at 0 = the single layer) locates the first passing point, then bisection
    between it and the previous (failing) grid point converges to the boundary to ``tol``."""
    t1 = np.atleast_1d(np.asarray(t1, dtype=float))
    n = max(int(np.ceil(t2_max / _T2_GRID_STEP)), 2)
    grid = np.linspace(0.0, t2_max, n + 1)
    if not single_layer_allowed:
        grid = grid[1:]
    ok = _min_sf(chain, names, t1[:, None], grid[None, :], w1, w2) >= 1.0
    any_ok = ok.any(axis=1)
    first = np.argmax(ok, axis=1)
    hi = grid[first]
    lo = np.where(first > 0, grid[np.maximum(first - 1, 0)], hi)
    active = any_ok & (first > 0)
    if not single_layer_allowed:
        active = any_ok
        lo = np.where(first > 0, lo, 1e-4)
    # bisection; the single layer (t2 = 0) and the first two-layer thickness are distinct designs, so the
    # bracket [0, step] is bisected on (0, step] only
    lo = np.where(lo == 0.0, 1e-4, lo)
    while active.any() and np.max(np.where(active, hi - lo, 0.0)) > tol:
        mid = 0.5 * (lo + hi)
        okm = _min_sf(chain, names, t1[active], mid[active], w1, w2) >= 1.0
        h, l_ = hi[active], lo[active]
        h = np.where(okm, mid[active], h)
        l_ = np.where(okm, l_, mid[active])
        hi[active], lo[active] = h, l_
    out = np.where(any_ok, hi, np.nan)
    return out


def optimise_class(
    config: SlabtrackConfig,
    panel_class: str,
    axle_load_kg: float | None = None,
    w1: float | None = None,
    w2: float | None = None,
) -> OptimalDesign:
    """CO2 optimum of one panel class (paper Eq. 1) with widths at their lower bounds (or given)."""
    cfg = config.static
    opts = cfg.optimise
    axle = cfg.load.axle_load if axle_load_kg is None else require_positive("axle_load", axle_load_kg)
    w1 = W_LOWER[0] if w1 is None else require_positive("w1", w1)
    w2 = W_LOWER[1] if w2 is None else require_positive("w2", w2)
    chain = StaticChain(cfg, config.materials, panel_class, axle)
    names = active_checks(config)
    tol = opts.tolerance
    t2_max = 0.0 if opts.single_layer else opts.t2_max

    def co2_of(t1: Array) -> tuple[Array, Array]:
        if opts.single_layer:
            ok = _min_sf(chain, names, t1, 0.0, w1, w2) >= 1.0
            t2 = np.where(ok, 0.0, np.nan)
        else:
            t2 = min_feasible_t2(chain, names, t1, w1, w2, t2_max, tol)
        c = np.where(np.isnan(t2), np.inf, chain.co2(t1, np.nan_to_num(t2), w1, w2))
        return c, t2

    t1 = np.linspace(opts.t1_min, opts.t1_max, opts.t1_scan_points)
    if opts.single_layer:
        t1_star = _single_layer_t1(chain, names, t1, w1, w2, tol)
        if t1_star is None:
            return _infeasible(panel_class, axle, w1, w2, cfg.method_name)
        return _result(config, chain, panel_class, axle, t1_star, 0.0, w1, w2)
    c, t2 = co2_of(t1)
    if not np.isfinite(c).any():
        return _infeasible(panel_class, axle, w1, w2, cfg.method_name)
    # zoom on the best bracket (kinks make CO2(t1) non-smooth; a bracketing scan is robust)
    lo, hi = opts.t1_min, opts.t1_max
    best_t1, best_t2, best_c = float(t1[np.argmin(c)]), float(t2[np.argmin(c)]), float(np.min(c))
    step = t1[1] - t1[0]
    while step > tol:
        lo, hi = max(opts.t1_min, best_t1 - step), min(opts.t1_max, best_t1 + step)
        tt = np.linspace(lo, hi, 21)
        cc, t22 = co2_of(tt)
        i = int(np.argmin(cc))
        if cc[i] <= best_c:
            best_t1, best_t2, best_c = float(tt[i]), float(t22[i]), float(cc[i])
        step = tt[1] - tt[0]
    return _result(config, chain, panel_class, axle, best_t1, best_t2, w1, w2)


def _single_layer_t1(chain, names, t1, w1, w2, tol) -> float | None:
    ok = _min_sf(chain, names, t1, 0.0, w1, w2) >= 1.0
    if not ok.any():
        return None
    i = int(np.argmax(ok))
    if i == 0:
        return float(t1[0])
    lo, hi = float(t1[i - 1]), float(t1[i])
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if _min_sf(chain, names, mid, 0.0, w1, w2) >= 1.0:
            hi = mid
        else:
            lo = mid
    return hi


def _result(config, chain, panel_class, axle, t1, t2, w1, w2) -> OptimalDesign:
    d = config.design.model_copy(update={"panel_class": panel_class, "t1": t1, "t2": t2, "w1": w1, "w2": w2})
    chk = check_design(config, d, axle, chain=chain)
    sf = chk.safety_factors
    near = tuple(n for n, v in sorted(sf.items(), key=lambda kv: kv[1]) if v < 1.0 + 2e-3)
    return OptimalDesign(
        concrete_class=panel_class,
        co2_kg_per_m=chk.co2_kg_per_m,
        t1_m=t1,
        w1_m=w1,
        t2_m=t2,
        w2_m=w2,
        limiting=chk.limiting,
        safety_factors=sf,
        axle_load_kg=float(axle),
        method_name=config.static.method_name,
        near_active=near,
    )


def _infeasible(panel_class, axle, w1, w2, method) -> OptimalDesign:
    nan = float("nan")
    return OptimalDesign(panel_class, nan, nan, w1, nan, w2, "none", {}, float(axle), method, feasible=False)


def optimise_classes(
    config: SlabtrackConfig,
    axle_load_kg: float | None = None,
    classes: tuple[str, ...] = PANEL_CLASSES,
) -> list[OptimalDesign]:
    """The optimum of every panel class (paper Eq. 1), in the given order."""
    return [optimise_class(config, c, axle_load_kg) for c in classes]


def best_design(designs: list[OptimalDesign]) -> OptimalDesign:
    """f_opt = min over the classes (paper Eq. 3)."""
    feasible = [d for d in designs if d.feasible]
    return min(feasible, key=lambda d: d.co2_kg_per_m)


def width_penalty_check(
    config: SlabtrackConfig, panel_class: str, axle_load_kg: float | None = None, increments=(0.2, 0.5)
) -> dict[str, float]:
    """docs/static_method.md Q7: the optimum CO2 at the lower-bound widths and with each width increased (one at a time).

    Returns ``{"base": f, "w1+0.2": f', ...}``; wider sections never lowering CO2 confirms that the widths
    belong at their lower bounds."""
    base = optimise_class(config, panel_class, axle_load_kg)
    out = {"base": base.co2_kg_per_m}
    for dw in increments:
        out[f"w1w2+{dw:g}"] = optimise_class(config, panel_class, axle_load_kg, W_LOWER[0] + dw, W_LOWER[1] + dw).co2_kg_per_m
        out[f"w2+{dw:g}"] = optimise_class(config, panel_class, axle_load_kg, W_LOWER[0], W_LOWER[1] + dw).co2_kg_per_m
    return out
