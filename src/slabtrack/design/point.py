"""One point of the dynamic design search (docs/design.md, "Search"): the problem a design run
evaluates (:class:`Problem`), the typed result of one design (class, t1, t2) (:class:`PointResult`),
and its evaluation — the closed-form constraints first (:func:`cheap_point`), then the dynamic ones
from passages on the 3D model (:func:`evaluate_point`, a generator that yields its
:class:`~slabtrack.design.evaluate.PassageRequest` batch and receives the results).
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from slabtrack.codes.ec2 import f_ctm_fl
from slabtrack.config import SlabtrackConfig
from slabtrack.config.dynamic_design import LoadCaseConfig
from slabtrack.design import constraints as cons
from slabtrack.design.evaluate import PassageRequest

DYNAMIC = ("dynamic_uncracked", "dynamic_rc", "roadbed")

Search = Generator[list[PassageRequest], list[dict[str, float]], Any]

#: The label of the plain track_classes × speeds_kmh × bed_moduli cases in the per-case results.
PLAIN = "plain"
#: the statistics quantity whose characteristic value is the demand of each dynamic constraint
DEMAND_QUANTITY = {"dynamic_uncracked": "panel_sigma1_Pa", "dynamic_rc": "panel_moment_Nm_per_m",
                   "roadbed": "roadbed_sigma1_Pa"}


@dataclass(frozen=True)
class LoadCase:
    """A named design load case (``[[dynamic_design.load_cases]]``) resolved on the design's config: its
    track class, speed (km/h) and seeds from the merged config, on the first bed modulus of the design."""

    name: str
    track_class: str
    speed_kmh: float
    bed_modulus: float
    seeds: tuple[int, ...]

    @classmethod
    def resolve(cls, config: SlabtrackConfig, case: LoadCaseConfig) -> LoadCase:
        merged = config.updated(case.overrides)
        n = case.realisations or config.dynamic_design.realisations
        s0 = int(merged.simulation.seed)
        return cls(case.name, merged.irregularity.track_class, float(merged.simulation.speed) * 3.6,
                   float(config.dynamic_design.bed_moduli[0]), tuple(range(s0, s0 + n)))


@dataclass(frozen=True)
class Problem:
    """What one design run evaluates: the config and the resolved ``[dynamic_design]`` options."""

    config: SlabtrackConfig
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
    load_cases: tuple[LoadCase, ...] = ()
    temperature_model: str = "bradbury"  #: dynamic_design.temperature_model
    w1: float = 2.6
    w2: float = 3.2
    #: memo of the closed-form constraints (shared by copies from :meth:`with_`; keyed by the constraints)
    memo: dict = field(default_factory=dict, compare=False, repr=False)

    @classmethod
    def from_config(cls, config: SlabtrackConfig, constraints: Sequence[str] | None = None) -> Problem:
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
            confirm_step=dd.monotonicity_check_steps, w1=W_LOWER[0], w2=W_LOWER[1],
            load_cases=tuple(LoadCase.resolve(config, c) for c in dd.load_cases),
            temperature_model=dd.temperature_model)

    def with_(self, **changes) -> Problem:
        return replace(self, **changes)

    @property
    def dynamic(self) -> tuple[str, ...]:
        return tuple(c for c in self.constraints if c in DYNAMIC)

    @property
    def load_key(self) -> tuple:
        """What the dynamic demands of a design depend on besides (class, t1, t2): the load cases and the
        characteristic value's definition (so demands of the sensitivity's load sets are kept apart)."""
        return (self.bed_moduli, self.track_classes, self.speeds_kmh, self.seeds, self.k, self.load_cases)

    def demands(self) -> dict[tuple[str, float, float], dict[str, float]]:
        """Dynamic demands of every design evaluated so far under this load set: (class, t1, t2) →
        {constraint: demand} (the search's response model, :mod:`slabtrack.design.predict`)."""
        return self.memo.setdefault(("demands", self.load_key), {})

    def requests(self, cls: str, t1: float, t2: float, state: str = "uncracked",
                 reinf: cons.Reinforcement | None = None) -> list[PassageRequest]:
        bar = None if state == "uncracked" or reinf is None else reinf.bar_diameter_m
        sp = None if state == "uncracked" or reinf is None else reinf.spacing_m
        plain = [PassageRequest(cls, float(t1), float(t2), self.w1, self.w2, float(k), tc, float(v), int(s), state, bar, sp)
                 for k in self.bed_moduli for tc in self.track_classes for v in self.speeds_kmh for s in self.seeds]
        # named load cases are added to the plain ones, not multiplied by them
        return plain + [PassageRequest(cls, float(t1), float(t2), self.w1, self.w2, c.bed_modulus, c.track_class,
                                       c.speed_kmh, int(s), state, bar, sp, c.name)
                        for c in self.load_cases for s in c.seeds]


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


def _aggregate(prob: Problem, reqs: list[PassageRequest], res: list[dict[str, float]]):
    """Per load case (named case or plain bed modulus, track class, speed): the characteristic of each maximum
    over the seeds; the demand = the largest characteristic over the load cases, and the case that gives it
    (``governing``, quantity → case label)."""
    groups: dict[tuple, list[dict[str, float]]] = {}
    for r, out in zip(reqs, res, strict=True):
        groups.setdefault((r.load_case or PLAIN, r.bed_modulus, r.track_class, r.speed_kmh), []).append(out)
    stats, demand, governing = [], {}, {}
    for (case, k, tc, v), outs in groups.items():
        row: dict[str, Any] = {"load_case": case, "bed_modulus_N_per_m3": k, "track_class": tc, "speed_kmh": v}
        mom = [max(o["max_moment_longitudinal_Nm_per_m"], o["max_moment_lateral_Nm_per_m"]) for o in outs]
        series = {"panel_sigma1_Pa": [o["max_principal_stress_Pa"] for o in outs], "panel_moment_Nm_per_m": mom,
                  "roadbed_sigma1_Pa": [o.get("roadbed_max_principal_stress_Pa", float("nan")) for o in outs]}
        for q, vals in series.items():
            c = cons.characteristic(vals, prob.k)
            row[q] = c.to_dict()
            if c.value > demand.get(q, -math.inf):
                demand[q], governing[q] = c.value, _label(case, k, tc, v)
        stats.append(row)
    return stats, demand, governing


def _label(case: str, k: float, tc: str, v: float) -> str:
    return case if case != PLAIN else f"{PLAIN} class {tc}, {v:g} km/h, {k:g} N/m3"


def _case_margins(prob: Problem, stats: list[dict[str, Any]], info: dict[str, Any]) -> None:
    """Margin of each dynamic stress constraint per load case, in place (the design JSON's per-case rows)."""
    sig_t = info["curling_stress_Pa"] if prob.temperature else 0.0
    for row in stats:
        m: dict[str, float] = {}
        if "dynamic_uncracked" in prob.dynamic:
            m["dynamic_uncracked"] = cons.margin(row["panel_sigma1_Pa"]["value"] + sig_t,
                                                 info["f_ctm_fl_Pa"] / prob.gamma_ct)
        if "roadbed" in prob.dynamic:
            m["roadbed"] = cons.margin(row["roadbed_sigma1_Pa"]["value"], prob.roadbed_limit)
        row["margins"] = m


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
            stats, demand, governing = _aggregate(prob, reqs, res)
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
        stats, demand, governing = _aggregate(prob, reqs, res)
        if "dynamic_uncracked" in dyn:
            sig_t = cons.added_curling_stress(prob.temperature, prob.temperature_model, info["curling_stress_Pa"])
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
    _case_margins(prob, stats, info)
    info["governing_load_case"] = {c: governing.get(DEMAND_QUANTITY[c]) for c in dyn}
    if parts and "dynamic_rc" not in dyn:
        prob.demands()[(cls, round(float(t1), 9), round(float(t2), 9))] = dict(parts)
    p.reinforcement = reinf
    p.co2_steel = reinf.co2_kg_per_m
    p.statistics = stats
    p.dynamic_evaluated = True
    return p
