"""The next trial of the bracket-and-bisect search (:func:`slabtrack.design.search.boundary_search`):
the t1 where the governing margin is predicted to vanish, from power laws D ∝ t1^−p of the dynamic
demand fitted through the trials nearest the bracket (docs/design.md, "Search", step 1).  The search
safeguards every prediction with plain bisection."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from slabtrack.design.point import PointResult, Problem, cheap_point


def fit_power(pts: list[tuple[float, float]], p_default: float) -> Callable[[float], float] | None:
    """D(t) = D_a (t/t_a)^−p through the two given points (or with ``p_default`` through one)."""
    pts = [(t, d) for t, d in pts if d > 0 and np.isfinite(d)]
    if not pts:
        return None
    p = p_default
    if len(pts) == 2 and pts[0][0] != pts[1][0] and pts[0][1] != pts[1][1]:
        (ta, da), (tb, db) = pts
        p = float(np.clip(-math.log(db / da) / math.log(tb / ta), 0.0, 4.0))
    ta, da = pts[-1]
    return lambda t: da * (t / ta) ** (-p)


def predict_index(prob: Problem, cls: str, t2: float, known: dict[int, PointResult], lo: int | None,
                   hi: int | None, lo_bound: int, hi_bound: int) -> int | None:
    """Smallest grid index in [lo_bound, hi_bound] predicted feasible: each stress constraint's dynamic
    demand follows a power law in t1 fitted through the trials nearest the bracket (p = 1.25 from one
    trial, the thickness study's slope); the curling stress and the strengths are exact closed forms."""
    near = [i for i in (lo, hi) if i is not None and i in known and known[i].dynamic_evaluated]
    if not near:
        return None
    grid = prob.t1_grid
    laws = {}
    for c in ("dynamic_uncracked", "roadbed"):
        if c in prob.dynamic:
            pts = [(float(grid[i]), known[i].info.get("dynamic_parts", {}).get(c, np.nan)) for i in near]
            law = fit_power(pts, 1.25 if c == "dynamic_uncracked" else 0.5)
            if law is None:
                return None
            laws[c] = law
    if not laws or "dynamic_rc" in prob.dynamic:
        return None
    for j in range(lo_bound, hi_bound + 1):
        t = float(grid[j])
        cp = cheap_point(prob, cls, t, t2)
        ok = True
        if "dynamic_uncracked" in laws:
            sig = laws["dynamic_uncracked"](t) + (cp.info["curling_stress_Pa"] if prob.temperature else 0.0)
            ok = sig <= cp.info["f_ctm_fl_Pa"] / prob.gamma_ct
        if ok and "roadbed" in laws:
            ok = laws["roadbed"](t) <= prob.roadbed_limit
        if ok:
            return j
    return hi_bound


def predict_t1(prob: Problem, known: dict[int, PointResult], lo: int | None, hi: int | None) -> float | None:
    """t1 where the governing margin vanishes, from (demand/capacity) ∝ t1^−p through the two trials
    nearest to the bracket (p = 2 from one trial); the fallback predictor of ``dynamic_rc``."""
    pts = [(prob.t1_grid[i], 1.0 - known[i].dynamic_margin()) for i in (lo, hi)
           if i is not None and i in known and known[i].dynamic_margin() is not None]
    pts = [(t, r) for t, r in pts if r > 0 and np.isfinite(r)]
    if len(pts) == 2 and pts[0][1] != pts[1][1]:
        (ta, ra), (tb, rb) = pts
        p = -math.log(rb / ra) / math.log(tb / ta)
        if p > 0.05:
            return float(ta * ra ** (1.0 / p))
    if pts:
        t, r = pts[-1]
        return float(t * r ** 0.5)
    return None
