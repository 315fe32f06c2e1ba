"""The frugal search of the dynamic design (docs/design.md, "Search").

Every design point costs a 3D modal basis per bed modulus plus its passages, so the search uses the
mechanics instead of a grid:

1. at fixed roadbed thickness t2, the panel stresses fall monotonically with the panel thickness t1, so
   the smallest feasible t1 on the ``t1_step`` grid is *bracketed and bisected*, with the next trial
   predicted from a power law σ ∝ t1^−p fitted through the two nearest trials (p = 2 from one trial:
   plate bending) and safeguarded by plain bisection whenever the bracket did not halve;
2. the cheap constraints (static check, reinforcement fit and EC2 minimum) give the lower end of the
   bracket without any dynamic run;
3. monotonicity is checked on every trial; where it fails, a coarse scan of the whole t1 range is
   evaluated in one batch and the smallest t1 above which every trial is feasible is bisected;
4. with ``dynamic_rc`` the steel falls as t1 grows, so the CO2 is followed upwards from the boundary
   (doubling steps) while it falls;
5. the boundary t1*(t2) is found on the ``t2_values`` first, then the CO2 along it is minimised by
   zooming on the best t2 (the Fig. 6 kink logic of ``slabtrack.static.optimise``) down to ``t2_step``,
   each new t2 warm-started between its neighbours' t1*.

The search functions are generators: they *yield* a batch of :class:`~slabtrack.design.evaluate.
PassageRequest` and receive the results, so independent searches (roadbed thicknesses, classes) are
advanced in lockstep by :func:`gather` and every batch runs in parallel on the evaluator.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from slabtrack.codes.ec2 import f_ctm_fl
from slabtrack.design import constraints as cons
from slabtrack.design.evaluate import PassageRequest

DYNAMIC = ("dynamic_uncracked", "dynamic_rc", "roadbed")
#: Margins are compared with this slack only in the monotonicity check (float noise of the superposition).
_MONO_TOL = 1e-6

Search = Generator[list[PassageRequest], list[dict[str, float]], Any]


@dataclass(frozen=True)
class Problem:
    """What one design run evaluates: the config and the resolved ``[dynamic_design]`` options."""

    config: Any
    constraints: tuple[str, ...]
    k: float
    seeds: tuple[int, ...]
    track_classes: tuple[str, ...]
    speeds_kmh: tuple[float, ...]
    bed_moduli: tuple[float, ...]
    bar_diameters: tuple[float, ...]
    continuous: bool
    temperature: bool
    gamma_ct: float
    roadbed_limit: float
    t1_grid: np.ndarray
    t2_values: tuple[float, ...]
    t2_step: float
    rc_max_iterations: int
    confirm_step: int = 2
    w1: float = 2.6
    w2: float = 3.2
    #: memo of the closed-form constraints (shared by copies from :meth:`with_`; keyed by the constraints)
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_config(cls, config, constraints: Sequence[str] | None = None) -> Problem:
        from slabtrack.static.optimise import W_LOWER

        dd = config.dynamic_design
        n = int(round((dd.t1_max - dd.t1_min) / dd.t1_step))
        grid = np.round(dd.t1_min + dd.t1_step * np.arange(n + 1), 10)
        s0 = int(config.simulation.seed)
        return cls(
            config=config, constraints=tuple(constraints or dd.constraints), k=dd.k(),
            seeds=tuple(range(s0, s0 + dd.realisations)), track_classes=tuple(dd.track_classes),
            speeds_kmh=tuple(dd.speeds_kmh), bed_moduli=tuple(dd.bed_moduli), bar_diameters=tuple(dd.bar_diameters),
            continuous=dd.spacing == "continuous", temperature=dd.temperature, gamma_ct=dd.gamma_ct,
            roadbed_limit=float(dd.roadbed_stress_limit or config.materials.roadbed.f_flex), t1_grid=grid,
            t2_values=tuple(dd.t2_values), t2_step=dd.t2_step, rc_max_iterations=dd.rc_max_iterations,
            confirm_step=dd.monotonicity_check_steps, w1=W_LOWER[0], w2=W_LOWER[1])

    def with_(self, **changes) -> Problem:
        return replace(self, **changes)

    @property
    def dynamic(self) -> tuple[str, ...]:
        return tuple(c for c in self.constraints if c in DYNAMIC)

    def requests(self, cls: str, t1: float, t2: float, state: str = "uncracked",
                 reinf: cons.Reinforcement | None = None) -> list[PassageRequest]:
        bar = None if state == "uncracked" or reinf is None else reinf.bar_diameter_m
        sp = None if state == "uncracked" or reinf is None else reinf.spacing_m
        return [PassageRequest(cls, float(t1), float(t2), self.w1, self.w2, float(k), tc, float(v), int(s), state, bar, sp)
                for k in self.bed_moduli for tc in self.track_classes for v in self.speeds_kmh for s in self.seeds]


@dataclass
class PointResult:
    """All constraints of one design (class, t1, t2) with its reinforcement and CO2."""

    panel_class: str
    t1: float
    t2: float
    w1: float
    w2: float
    constraints: tuple[str, ...]
    margins: dict[str, float]
    reinforcement: cons.Reinforcement
    co2_concrete: float
    co2_steel: float
    info: dict[str, Any] = field(default_factory=dict)
    statistics: list[dict[str, Any]] = field(default_factory=list)
    dynamic_evaluated: bool = False

    @property
    def co2_total(self) -> float:
        return self.co2_concrete + self.co2_steel

    @property
    def feasible(self) -> bool:
        return all(v >= 0.0 for v in self.margins.values())

    @property
    def governing(self) -> str:
        return min(self.margins, key=self.margins.__getitem__)

    @property
    def worst_margin(self) -> float:
        return min(self.margins.values())

    def dynamic_margin(self) -> float | None:
        vals = [self.margins[c] for c in DYNAMIC if c in self.margins]
        return min(vals) if vals else None

    def to_dict(self) -> dict[str, Any]:
        return {"concrete_class": self.panel_class, "t1_m": self.t1, "t2_m": self.t2, "w1_m": self.w1, "w2_m": self.w2,
                "constraints": list(self.constraints), "feasible": self.feasible, "governing": self.governing,
                "margins": dict(self.margins), "reinforcement": self.reinforcement.to_dict(),
                "co2_concrete_kg_per_m": self.co2_concrete, "co2_steel_kg_per_m": self.co2_steel,
                "co2_total_kg_per_m": self.co2_total, "dynamic_evaluated": self.dynamic_evaluated,
                "info": self.info, "statistics": self.statistics}


# ----------------------------------------------------------------------------------------- plumbing
def gather(searches: Sequence[Search]) -> Search:
    """Advance independent searches in lockstep; each round's requests form one batch.  Returns their
    results in order."""
    gens = list(searches)
    results: list[Any] = [None] * len(gens)
    sends: dict[int, Any] = {i: None for i in range(len(gens))}
    active = list(range(len(gens)))
    while active:
        batch: list[PassageRequest] = []
        spans = []
        for i in active:
            try:
                req = gens[i].send(sends[i])
            except StopIteration as stop:
                results[i] = stop.value
                continue
            spans.append((i, len(batch), len(req)))
            batch.extend(req)
        if not spans:
            break
        out = yield batch
        active = []
        for i, a, n in spans:
            sends[i] = out[a:a + n]
            active.append(i)
    return results


def drive(search: Search, evaluator: Callable[[list[PassageRequest]], list[dict[str, float]]],
          budget: int | None = None) -> Any:
    """Run a search generator to completion on ``evaluator``; ``budget`` caps the design points computed."""
    send = None
    while True:
        try:
            reqs = search.send(send)
        except StopIteration as stop:
            return stop.value
        send = evaluator(reqs)
        stats = getattr(evaluator, "stats", None)
        if budget is not None and stats is not None and len(stats.points_computed) > budget:
            raise RuntimeError(f"dynamic_design.max_evaluations: more than {budget} design points needed")


# ----------------------------------------------------------------------------------------- one point
def _aggregate(prob: Problem, reqs: list[PassageRequest], res: list[dict[str, float]]):
    """Per load case (bed modulus, track class, speed): the characteristic of each maximum over the
    seeds; and the demand = the largest characteristic over the load cases."""
    groups: dict[tuple, list[dict[str, float]]] = {}
    for r, out in zip(reqs, res, strict=True):
        groups.setdefault((r.bed_modulus, r.track_class, r.speed_kmh), []).append(out)
    stats, demand = [], {}
    for (k, tc, v), outs in groups.items():
        row: dict[str, Any] = {"bed_modulus_N_per_m3": k, "track_class": tc, "speed_kmh": v}
        mom = [max(o["max_moment_longitudinal_Nm_per_m"], o["max_moment_lateral_Nm_per_m"]) for o in outs]
        series = {"panel_sigma1_Pa": [o["max_principal_stress_Pa"] for o in outs], "panel_moment_Nm_per_m": mom,
                  "roadbed_sigma1_Pa": [o.get("roadbed_max_principal_stress_Pa", float("nan")) for o in outs]}
        for q, vals in series.items():
            c = cons.characteristic(vals, prob.k)
            row[q] = c.to_dict()
            demand[q] = max(demand.get(q, -math.inf), c.value)
        stats.append(row)
    return stats, demand


def cheap_point(prob: Problem, cls: str, t1: float, t2: float) -> PointResult:
    """The point with the closed-form constraints only (static, reinforcement); a fresh copy each call."""
    import copy

    key = ("cheap", prob.constraints, cls, round(float(t1), 9), round(float(t2), 9))
    if key not in prob.memo:
        prob.memo[key] = _cheap_point(prob, cls, t1, t2)
    return copy.deepcopy(prob.memo[key])


def _cheap_point(prob: Problem, cls: str, t1: float, t2: float) -> PointResult:
    cfg = prob.config
    with_static = "static" in prob.constraints
    m_static, sf, sig_t = cons.static_margins(cfg, cls, t1, t2, prob.w1, prob.w2, with_static)
    reinf = cons.minimum_reinforcement(cfg, cls, t1, prob.w1, prob.bar_diameters, prob.continuous)
    margins: dict[str, float] = {}
    if with_static:
        margins["static"] = m_static
    margins["reinforcement"] = reinf.margin
    cc = cfg.materials.concrete_class(cls, field="dynamic_design.concrete_classes")
    info = {"static_safety_factors": sf, "curling_stress_Pa": sig_t, "f_ctm_fl_Pa": float(f_ctm_fl(cc.f_ctm, t1)),
            "f_ctk_005_fl_Pa": float(f_ctm_fl(cc.f_ctk_005, t1)), "static_margin": m_static}
    return PointResult(cls, float(t1), float(t2), prob.w1, prob.w2, prob.constraints, margins, reinf,
                       cons.co2_concrete(cfg, cls, t1, t2, prob.w1, prob.w2), reinf.co2_kg_per_m, info)


def evaluate_point(prob: Problem, cls: str, t1: float, t2: float, *, screen: bool = True) -> Search:
    """All constraints of one design.  With ``screen``, a design failing a closed-form constraint is not
    run on the dynamic model (its dynamic margins stay unknown)."""
    p = cheap_point(prob, cls, t1, t2)
    dyn = prob.dynamic
    if not dyn or (screen and not p.feasible):
        return p
    cfg = prob.config
    info = p.info
    reinf = p.reinforcement
    parts: dict[str, float] = {}  # dynamic demand of each stress constraint (for the search's predictor)
    if "dynamic_rc" in dyn and "dynamic_uncracked" not in dyn:
        # cracked panel: equivalent-panel stiffness of the current mesh → dynamic moments → minimum steel
        history = []
        current = reinf
        converged = False
        for it in range(prob.rc_max_iterations):
            reqs = prob.requests(cls, t1, t2, "cracked_long", current)
            res = yield reqs
            stats, demand = _aggregate(prob, reqs, res)
            new, rcm = cons.rc_reinforcement(cfg, cls, t1, prob.w1, demand["panel_moment_Nm_per_m"],
                                             prob.bar_diameters, prob.continuous)
            history.append({"iteration": it + 1, "bar_diameter_m": current.bar_diameter_m,
                            "spacing_m": current.spacing_m, "moment_Nm_per_m": demand["panel_moment_Nm_per_m"],
                            "next_bar_diameter_m": new.bar_diameter_m, "next_spacing_m": new.spacing_m})
            same = (new.bar_diameter_m, new.spacing_m) == (current.bar_diameter_m, current.spacing_m)
            if same or not new.fits:
                converged = same
                current = new
                break
            current = new
        info["rc_iterations"] = history
        info["rc_converged"] = converged
        info["rc_margins"] = rcm
        reinf = current
        p.margins["dynamic_rc"] = min(rcm.values())
        p.margins["reinforcement"] = reinf.margin if reinf.qualified or not reinf.fits else p.margins["reinforcement"]
    else:
        reqs = prob.requests(cls, t1, t2)
        res = yield reqs
        stats, demand = _aggregate(prob, reqs, res)
        if "dynamic_uncracked" in dyn:
            sig_t = info["curling_stress_Pa"] if prob.temperature else 0.0
            s = demand["panel_sigma1_Pa"] + sig_t
            p.margins["dynamic_uncracked"] = cons.margin(s, info["f_ctm_fl_Pa"] / prob.gamma_ct)
            parts["dynamic_uncracked"] = demand["panel_sigma1_Pa"]
            info["dynamic_stress_Pa"] = s
            info["margin_f_ctk_005"] = cons.margin(s, info["f_ctk_005_fl_Pa"])
        if "dynamic_rc" in dyn:
            new, rcm = cons.rc_reinforcement(cfg, cls, t1, prob.w1, demand["panel_moment_Nm_per_m"],
                                             prob.bar_diameters, prob.continuous)
            reinf = new
            info["rc_margins"] = rcm
            p.margins["dynamic_rc"] = min(rcm.values())
    if "roadbed" in dyn:
        p.margins["roadbed"] = cons.margin(demand["roadbed_sigma1_Pa"], prob.roadbed_limit)
        parts["roadbed"] = demand["roadbed_sigma1_Pa"]
        info["roadbed_stress_Pa"] = demand["roadbed_sigma1_Pa"]
    info["demand"] = demand
    info["dynamic_parts"] = parts
    p.reinforcement = reinf
    p.co2_steel = reinf.co2_kg_per_m
    p.statistics = stats
    p.dynamic_evaluated = True
    return p


# ----------------------------------------------------------------------------------------- t1 boundary
@dataclass
class Boundary:
    """Smallest feasible t1 on the grid at one t2 (``point`` None: none up to t1_max)."""

    t2: float
    point: PointResult | None
    trials: list[PointResult]
    monotone: bool
    fallback: bool
    lower_bound_t1: float | None  #: the closed-form constraints' smallest t1
    critical_t1: float | None = None  #: smallest feasible grid t1 (the boundary; ``point`` may lie above it)

    @property
    def t1(self) -> float | None:
        return None if self.point is None else self.point.t1


def cheap_lower_index(prob: Problem, cls: str, t2: float) -> int | None:
    """Smallest grid index above which every t1 passes the closed-form constraints (None: none does)."""
    grid = prob.t1_grid
    key = ("lower", prob.constraints, cls, round(float(t2), 9))
    if key in prob.memo:
        return prob.memo[key]
    ok = np.array([cheap_point(prob, cls, t, t2).feasible for t in grid])
    i = grid.size - 1
    if not ok[-1]:
        i = None
    else:
        while i > 0 and ok[i - 1]:
            i -= 1
    prob.memo[key] = None if i is None else int(i)
    return prob.memo[key]


def _fit_power(pts: list[tuple[float, float]], p_default: float) -> Callable[[float], float] | None:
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


def _predict_index(prob: Problem, cls: str, t2: float, known: dict[int, PointResult], lo: int | None,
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
            law = _fit_power(pts, 1.25 if c == "dynamic_uncracked" else 0.5)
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


def _predict(prob: Problem, known: dict[int, PointResult], lo: int | None, hi: int | None) -> float | None:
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


def _monotone(prob: Problem, known: dict[int, PointResult]) -> bool:
    idx = sorted(known)
    feas = [known[i].feasible for i in idx]
    if any(feas[j] and not feas[j + 1] for j in range(len(feas) - 1)):
        return False
    m = [known[i].dynamic_margin() for i in idx]
    m = [v for v in m if v is not None]
    return all(m[j + 1] >= m[j] - _MONO_TOL for j in range(len(m) - 1))


def boundary_search(prob: Problem, cls: str, t2: float, guess_t1: float | None = None,
                    hints: Sequence[float] = ()) -> Search:
    """Bracket and bisect the smallest feasible grid t1 at ``t2`` (module docstring, steps 1–3).

    ``hints``: t1 values whose passages are already known (e.g. from the search with the static
    constraint at the same t2); they are evaluated first, in one batch, to start from their bracket."""
    grid = prob.t1_grid
    n = grid.size
    i0 = cheap_lower_index(prob, cls, t2)
    if i0 is None:
        trial = cheap_point(prob, cls, float(grid[-1]), t2)
        return Boundary(t2, None, [trial], True, False, None)
    known: dict[int, PointResult] = {}

    def ev(i: int) -> Search:
        if i not in known:
            known[i] = yield from evaluate_point(prob, cls, float(grid[i]), t2)
        return known[i]

    lo, hi = i0 - 1, None  # lo: infeasible (i0 − 1 by the closed-form constraints, virtual)
    i = i0 if guess_t1 is None else int(np.clip(np.searchsorted(grid, guess_t1 - 1e-9), i0, n - 1))
    hinted = sorted({int(np.searchsorted(grid, t - 1e-9)) for t in hints} & set(range(i0, n)))
    if hinted:
        yield from gather([ev(j) for j in hinted])
        feas = [j for j in hinted if known[j].feasible]
        infeas = [j for j in hinted if not known[j].feasible and (not feas or j < min(feas))]
        if feas:
            hi = min(feas)
        if infeas:
            lo = max(infeas)
        i = hi if hi is not None else lo
        if hi is not None and hi == lo + 1 or (hi is None and lo >= n - 1):
            i = None
    step, last_width = 1, None
    while i is not None:
        r = yield from ev(i)
        if r.feasible:
            hi = i if hi is None else min(hi, i)
        else:
            lo = max(lo, i)
        if not _monotone(prob, known):
            break
        if hi is not None and hi == lo + 1:
            break
        if hi is None and lo >= n - 1:
            break
        lo_k = lo if lo >= i0 else None
        if hi is None:  # expand upwards: the predicted crossing, at least doubling the step
            j = _predict_index(prob, cls, t2, known, lo_k, None, lo + 1, n - 1)
            if j is None:
                t_pred = _predict(prob, known, lo_k, None)
                j = lo + step if t_pred is None else int(np.searchsorted(grid, t_pred - 1e-9)) + 1
            j = max(j, lo + 1)
            if step > 1 and j <= lo + step // 2:
                j = lo + step
            step *= 2
            i = int(min(j, n - 1))
            continue
        width = hi - lo
        j = _predict_index(prob, cls, t2, known, lo_k, hi, lo + 1, hi - 1)
        if j is None:
            t_pred = _predict(prob, known, lo_k, hi)
            j = None if t_pred is None else int(np.searchsorted(grid, t_pred - 1e-9))
        if j is None or (last_width is not None and width > last_width / 2):
            j = (lo + hi) // 2
        i = int(np.clip(j, lo + 1, hi - 1))
        last_width = width
    if hi is not None and hi > i0 and prob.confirm_step > 0:
        # one trial above the boundary, so that a margin falling again with t1 is seen
        j = min(n - 1, hi + prob.confirm_step)
        if j not in known:
            yield from ev(j)
    mono = _monotone(prob, known)
    fallback = False
    if not mono:
        fallback = True
        stride = max(1, (n - i0) // 8)
        scan = [j for j in range(i0, n, stride)] + [n - 1]
        yield from gather([ev(j) for j in dict.fromkeys(scan) if j not in known])
        while True:
            hi = _lowest_all_feasible_above(known)
            if hi is None:
                break
            below = [j for j in sorted(known) if j < hi]
            lo = below[-1] if below else i0 - 1
            if hi == lo + 1:
                break
            yield from ev((lo + hi) // 2)
    if hi is not None and "dynamic_rc" in prob.dynamic:
        # the steel of a cracked panel falls with t1: follow the CO2 upwards while it falls
        step, cur = 1, hi
        while cur < n - 1:
            j = min(n - 1, cur + step)
            r = yield from ev(j)
            if not r.feasible or r.co2_total >= known[cur].co2_total:
                break
            cur, step = j, step * 2
    point = None
    if hi is not None and hi in known:
        point = min((known[j] for j in known if j >= hi and known[j].feasible), key=lambda p: p.co2_total)
    return Boundary(t2, point, [known[i] for i in sorted(known)], mono, fallback, float(grid[i0]),
                    None if hi is None else float(grid[hi]))


def _lowest_all_feasible_above(known: dict[int, PointResult]) -> int | None:
    hi = None
    for j in sorted(known, reverse=True):
        if not known[j].feasible:
            break
        hi = j
    return hi


# ----------------------------------------------------------------------------------------- CO2 along t2
@dataclass
class ClassSearch:
    panel_class: str
    constraints: tuple[str, ...]
    boundaries: dict[float, Boundary]
    best: PointResult | None

    def trials(self) -> list[PointResult]:
        return [p for b in self.boundaries.values() for p in b.trials]

    def least_violated(self) -> PointResult | None:
        """The evaluated design closest to feasibility (largest worst margin)."""
        pts = self.trials()
        return max(pts, key=lambda p: p.worst_margin) if pts else None


def _snap(t2: float, step: float) -> float:
    return float(np.round(round(t2 / step) * step, 10))


def class_search(prob: Problem, cls: str, extra_t2: Sequence[float] = (),
                 hints: dict[float, Sequence[float]] | None = None) -> Search:
    """CO2 optimum of one class along the critical t1(t2) boundary (module docstring, step 5).

    ``extra_t2``: further first nodes, e.g. the static optimum's t2 (the kink of the static boundary);
    ``hints``: t2 → t1 values already run (see :func:`boundary_search`); their t2 become nodes too."""
    bounds: dict[float, Boundary] = {}
    hints = dict(hints or {})
    first = sorted({float(np.round(t, 10)) for t in (*prob.t2_values, *extra_t2, *hints)})
    found = yield from gather([boundary_search(prob, cls, t2, hints=hints.get(t2, ())) for t2 in first])
    bounds.update({b.t2: b for b in found})
    while True:
        feas = [b for b in bounds.values() if b.point is not None]
        if not feas:
            break
        best = min(feas, key=lambda b: b.point.co2_total)
        order = sorted(bounds)
        k = order.index(best.t2)
        new: list[tuple[float, float | None]] = []
        for nb in (k - 1, k + 1):
            if not 0 <= nb < len(order):
                continue
            a, b = sorted((best.t2, order[nb]))
            if b - a <= prob.t2_step * (1 + 1e-9):
                continue
            mid = _snap(0.5 * (a + b), prob.t2_step)
            if mid in bounds or not a < mid < b:
                continue
            ts = [bounds[x].t1 for x in (a, b) if bounds[x].t1 is not None]
            new.append((mid, float(np.mean(ts)) if ts else None))
        if not new:
            break
        found = yield from gather([boundary_search(prob, cls, t2, g, hints.get(t2, ())) for t2, g in new])
        bounds.update({b.t2: b for b in found})
    feas = [b.point for b in bounds.values() if b.point is not None]
    best_point = min(feas, key=lambda p: p.co2_total) if feas else None
    return ClassSearch(cls, prob.constraints, dict(sorted(bounds.items())), best_point)
