"""The next trial of the bracket-and-bisect search (:func:`slabtrack.design.search.boundary_search`):
the t1 where the governing margin is predicted to vanish, from power laws D ∝ t1^−p of the dynamic
demand fitted through the trials nearest the bracket (docs/design.md, "Search", step 1).  The search
safeguards every prediction with plain bisection.

Where fewer than two trials bracket the crossing (the first trial at a new t2, or one side of the
bracket still open), the slope and level come from a *response model* fitted to every design evaluated
so far under the same load set: log D = a_class + b log t1 + c log t2 (least squares, with a weak pull
of b towards ``DEFAULT_SLOPE`` and of c towards 0, so that one t2 or one t1 is enough).  Demands move smoothly
with t1 and t2 and a concrete class shifts them little (only E_cm changes), so after the first boundary
the next t2's first trial usually lands within a grid step of its crossing."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slabtrack.design.constraints import added_curling_stress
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


#: Slope p of D ∝ t1^−p assumed before any fit: the thickness study's σ_I slope for the panel, a
#: weaker one for the roadbed (its stress depends mostly on t2).
DEFAULT_SLOPE = {"dynamic_uncracked": 1.25, "roadbed": 0.5}
#: Weight of the pull of the response model's slopes towards (DEFAULT_SLOPE, 0) against one design's
#: squared log-residual: small, so that two designs at different t1 (or t2) decide the slope.
PRIOR_WEIGHT = 1e-2


@dataclass(frozen=True)
class ResponseModel:
    """log D = offset[class] + b log t1 + c log t2 of one dynamic demand, fitted to the designs so far."""

    offsets: dict[str, float]
    b: float
    c: float
    n: int

    def slope_t1(self) -> float:
        return -self.b

    def __call__(self, cls: str, t1: float, t2: float) -> float:
        a = self.offsets.get(cls, float(np.mean(list(self.offsets.values()))))
        return float(math.exp(a + self.b * math.log(t1) + self.c * math.log(max(t2, 1e-3))))


def response_model(prob: Problem, constraint: str) -> ResponseModel | None:
    """The response model of ``constraint``'s demand over every design evaluated under ``prob``'s load set
    (None before the first)."""
    pts = [(k[0], k[1], k[2], d[constraint]) for k, d in prob.demands().items()
           if constraint in d and d[constraint] > 0 and np.isfinite(d[constraint])]
    if not pts:
        return None
    classes = sorted({p[0] for p in pts})
    nc = len(classes)
    rows, rhs = [], []
    for cls, t1, t2, d in pts:
        r = np.zeros(nc + 2)
        r[classes.index(cls)] = 1.0
        r[nc], r[nc + 1] = math.log(t1), math.log(max(t2, 1e-3))
        rows.append(r)
        rhs.append(math.log(d))
    w = math.sqrt(PRIOR_WEIGHT)
    for j, prior in ((nc, -DEFAULT_SLOPE[constraint]), (nc + 1, 0.0)):
        r = np.zeros(nc + 2)
        r[j] = w
        rows.append(r)
        rhs.append(w * prior)
    beta = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    b = float(np.clip(beta[nc], -4.0, 0.0))
    c = float(np.clip(beta[nc + 1], -4.0, 1.0))
    # offsets again with the clipped slopes (mean log-residual per class)
    offsets = {cls: float(np.mean([math.log(d) - b * math.log(t1) - c * math.log(max(t2, 1e-3))
                                   for k, t1, t2, d in pts if k == cls])) for cls in classes}
    return ResponseModel(offsets, b, c, len(pts))


def _law(prob: Problem, cls: str, t2: float, c: str, pts: list[tuple[float, float]]) -> Callable[[float], float] | None:
    """D(t1) at ``t2``: through two bracketing trials; through one with the response model's slope; from
    the response model alone without any."""
    model = response_model(prob, c)
    pts = [(t, d) for t, d in pts if d > 0 and np.isfinite(d)]
    if len(pts) >= 2 or (pts and model is None):
        return fit_power(pts, DEFAULT_SLOPE[c])
    if model is None:
        return None
    if pts:
        return fit_power(pts, model.slope_t1())
    return lambda t: model(cls, t, t2)


def predict_index(prob: Problem, cls: str, t2: float, known: dict[int, PointResult], lo: int | None,
                   hi: int | None, lo_bound: int, hi_bound: int) -> int | None:
    """Smallest grid index in [lo_bound, hi_bound] predicted feasible: each stress constraint's dynamic
    demand follows a power law in t1 fitted through the trials nearest the bracket, or the response model
    where fewer than two are known (module docstring); the curling stress and the strengths are exact
    closed forms.  None: nothing to predict from (or ``dynamic_rc``, whose steel is not a power law)."""
    if "dynamic_rc" in prob.dynamic:
        return None
    near = [i for i in (lo, hi) if i is not None and i in known and known[i].dynamic_evaluated]
    grid = prob.t1_grid
    laws = {}
    for c in ("dynamic_uncracked", "roadbed"):
        if c in prob.dynamic:
            pts = [(float(grid[i]), known[i].info.get("dynamic_parts", {}).get(c, np.nan)) for i in near]
            law = _law(prob, cls, t2, c, pts)
            if law is None:
                return None
            laws[c] = law
    if not laws:
        return None
    for j in range(lo_bound, hi_bound + 1):
        t = float(grid[j])
        cp = cheap_point(prob, cls, t, t2)
        ok = True
        if "dynamic_uncracked" in laws:
            sig = laws["dynamic_uncracked"](t) + added_curling_stress(prob.temperature, prob.temperature_model,
                                                                 cp.info["curling_stress_Pa"])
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
