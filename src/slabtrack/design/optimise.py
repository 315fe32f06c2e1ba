"""``run_design``: the CO2-optimal slab track of every configured class under the chosen constraints
(docs/design.md).  Total CO2 per metre = cement CO2 of panel + roadbed (paper Eq. 1) + reinforcement CO2."""

from __future__ import annotations

import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack import __version__
from slabtrack.config import SlabtrackConfig
from slabtrack.design import constraints as cons
from slabtrack.design.evaluate import StudyEvaluator
from slabtrack.design.point import Problem, evaluate_point
from slabtrack.design.result import ClassDesign, DesignResult, StaticOptimum
from slabtrack.design.search import boundary_search, class_search, drive, gather
from slabtrack.errors import SlabtrackInputError

Evaluator = Callable[[list], list]


def validate_request(config: SlabtrackConfig) -> None:
    """Bad input of a design request, raised before anything is computed or written."""
    dd = config.dynamic_design
    for name in dd.concrete_classes:
        config.materials.concrete_class(name, field="dynamic_design.concrete_classes")
        try:
            config.materials.concrete_class(name).require_cement_content()
        except SlabtrackInputError as err:
            raise SlabtrackInputError("dynamic_design.concrete_classes", err.message) from None
    if "roadbed" in dd.constraints and "roadbed" not in config.stress.parts:
        raise SlabtrackInputError("stress.parts", "the roadbed constraint needs 'roadbed' in stress.parts")
    if any(c in dd.constraints for c in ("dynamic_uncracked", "dynamic_rc")) and "panel" not in config.stress.parts:
        raise SlabtrackInputError("stress.parts", "the dynamic panel constraints need 'panel' in stress.parts")
    dd.k()  # N ≥ 2 for the EN 1990 factor (the config validator already rejects N = 1 with k > 0)
    if dd.quick_overrides:
        try:
            config.updated(dd.quick_overrides)
        except SlabtrackInputError as err:
            raise SlabtrackInputError(f"dynamic_design.quick_overrides.{err.field}", err.message) from None
    for i, case in enumerate(dd.load_cases):  # each named case's effective config, checked before any work
        try:
            config.updated(case.overrides)
        except SlabtrackInputError as err:
            raise SlabtrackInputError(f"dynamic_design.load_cases.{i}.overrides.{err.field}", err.message) from None


def static_optimum(config: SlabtrackConfig, cls: str, prob: Problem) -> StaticOptimum:
    """The static-standard optimum (``static.optimise.optimise_class``) and its EC2 minimum steel."""
    from slabtrack.static.optimise import optimise_class

    o = optimise_class(config, cls)
    if not o.feasible:
        return StaticOptimum(None, None, None, None, "none")
    r = cons.minimum_reinforcement(config, cls, o.t1_m, o.w1_m, prob.bar_diameters, prob.continuous)
    return StaticOptimum(o.t1_m, o.t2_m, o.co2_kg_per_m, r.co2_kg_per_m, o.limiting)


def static_boundary(config: SlabtrackConfig, cls: str, prob: Problem) -> list[tuple[float, float]]:
    """(t1, smallest statically feasible t2) on the t1 grid: the Fig. 6 boundary."""
    from slabtrack.static.chain import StaticChain
    from slabtrack.static.check import active_checks
    from slabtrack.static.optimise import min_feasible_t2

    chain = StaticChain(config.static, config.materials, cls)
    t1 = prob.t1_grid
    t2 = min_feasible_t2(chain, active_checks(config), t1, prob.w1, prob.w2, config.static.optimise.t2_max)
    return [(float(a), float(b)) for a, b in zip(t1, t2, strict=True) if np.isfinite(b)]


def _hints(search) -> dict[float, list[float]]:
    """t1 values with dynamic runs per t2 of a finished class search."""
    out: dict[float, list[float]] = {}
    for p in search.trials():
        if p.dynamic_evaluated:
            out.setdefault(p.t2, []).append(p.t1)
    return out


def _sensitivity(prob: Problem, cls: str, best, extra_k, extra_v):
    """Boundary searches at the optimum t2 with one bed modulus / one speed at a time."""
    jobs = []
    ks = sorted(set(prob.bed_moduli) | set(extra_k))
    vs = sorted(set(prob.speeds_kmh) | set(extra_v))
    if len(ks) > 1:
        jobs += [("bed_modulus", k, prob.with_(bed_moduli=(k,), load_cases=())) for k in ks]
    if len(vs) > 1:
        jobs += [("speed", v, prob.with_(speeds_kmh=(v,), load_cases=())) for v in vs]
    found = yield from gather([boundary_search(p, cls, best.t2, best.t1, confirm=False)
                               for _, _, p in jobs])
    rows = []
    for (kind, x, p), b in zip(jobs, found, strict=True):
        pt = b.point
        rows.append({"kind": kind, "bed_modulus_N_per_m3": p.bed_moduli[0] if kind == "bed_modulus" else None,
                     "speed_kmh": p.speeds_kmh[0] if kind == "speed" else None, "value": x, "t2_m": best.t2,
                     "t1_m": None if pt is None else pt.t1,
                     "co2_total_kg_per_m": None if pt is None else pt.co2_total,
                     "governing": None if pt is None else pt.governing,
                     "dynamic_evaluated": bool(pt is not None and pt.dynamic_evaluated)})
    return rows


def _refine_on_reference(config: SlabtrackConfig, designs: list[ClassDesign], ref: Evaluator) -> None:
    """The full design's last step: at each class's quick optimum t2, bracket and bisect the critical t1
    again on the reference model, starting from the quick optimum's t1 (a fresh :class:`Problem`, so the
    response model of the quick model does not predict the reference one)."""
    ref_prob = Problem.from_config(config)
    found = drive(gather([boundary_search(ref_prob, d.panel_class, d.best.t2, d.best.t1, confirm=False)
                          for d in designs]), ref)
    for d, b in zip(designs, found, strict=True):
        quick_best = d.best
        d.reference = b
        d.quick_best = quick_best
        d.verification = next((p for p in b.trials if p.dynamic_evaluated and abs(p.t1 - quick_best.t1) < 1e-9), None)


def run_design(config: SlabtrackConfig, out_dir: str | Path | None = None, *, quick: bool = False,
               evaluator: Evaluator | None = None, reference_evaluator: Evaluator | None = None,
               progress: Callable[[int], None] | None = None) -> DesignResult:
    """Optimise every class of ``[dynamic_design]``; evaluations go to ``out_dir/evaluations`` (study store)
    unless an ``evaluator`` is given.  The search runs on the quick model (``request_config``); without
    ``quick`` each optimum is then refined on the reference model (``reference_evaluator``,
    :func:`_refine_on_reference`); with ``quick`` it is only re-evaluated there if
    ``dynamic_design.verify``."""
    t0 = time.perf_counter()
    validate_request(config)
    dd = config.dynamic_design
    prob = Problem.from_config(config)
    if evaluator is None:
        if out_dir is None:
            raise SlabtrackInputError("out", "an output folder is needed for the evaluation store")
        evaluator = owned = StudyEvaluator(config, Path(out_dir) / "evaluations", quick=True, progress=progress)
    else:
        owned = None
    classes = list(dd.concrete_classes)
    with_dyn_only = dd.dynamic_only and "static" in prob.constraints and bool(prob.dynamic)
    prob_dyn = prob.with_(constraints=tuple(c for c in prob.constraints if c != "static")) if with_dyn_only else None

    statics = {c: static_optimum(config, c, prob) for c in classes}
    # with the static constraint the static optimum's t2 is where its boundary kinks (Fig. 6)
    kink = {c: (statics[c].t2,) if "static" in prob.constraints and statics[c].t2 else () for c in classes}

    def all_searches():
        main = yield from gather([class_search(prob, c, kink[c]) for c in classes])
        dyn = []
        if prob_dyn is not None:
            # the dynamic margins do not depend on the static constraint: start from the trials already run
            dyn = yield from gather([class_search(prob_dyn, s.panel_class, (), _hints(s)) for s in main])
        sens = yield from gather([_sensitivity(prob, s.panel_class, s.best, dd.sensitivity_bed_moduli,
                                               dd.sensitivity_speeds_kmh)
                                  for s in main if s.best is not None and prob.dynamic])
        return main, dyn, sens

    try:
        main, dyn, sens = drive(all_searches(), evaluator, dd.max_evaluations)
    finally:
        if owned is not None:
            owned.close()
    sens_iter = iter(sens)
    designs = []
    for i, s in enumerate(main):
        cd = ClassDesign(s.panel_class, s, statics[s.panel_class],
                         dynamic_only=dyn[i] if dyn else None,
                         static_boundary=static_boundary(config, s.panel_class, prob))
        if s.best is not None and prob.dynamic:
            cd.sensitivity = next(sens_iter)
        designs.append(cd)
    t_search = time.perf_counter() - t0
    verified = refined = False
    ref_stats = None
    todo = [d for d in designs if d.best is not None]
    if prob.dynamic and todo and (not quick or dd.verify):
        ref = reference_evaluator
        owned_ref = None
        if ref is None and out_dir is not None:
            ref = owned_ref = StudyEvaluator(config, Path(out_dir) / "evaluations", quick=False, progress=progress)
        try:
            if ref is not None and not quick:
                _refine_on_reference(config, todo, ref)
                verified = refined = True
            elif ref is not None:
                res = drive(gather([evaluate_point(prob, d.panel_class, d.best.t1, d.best.t2, screen=False)
                                    for d in todo]), ref)
                for d, r in zip(todo, res, strict=True):
                    d.verification = r
                verified = True
        finally:
            if owned_ref is not None:
                owned_ref.close()
        ref_stats = getattr(ref, "stats", None)
    stats = getattr(evaluator, "stats", None)
    meta: dict[str, Any] = {
        "slabtrack_version": __version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "mode": "quick (search on the quick model)" if quick else
                "full (search on the quick model, optimum refined on the reference model)",
        "refined_on_reference_model": refined,
        "constraints": list(prob.constraints), "always": ["reinforcement fit and EC2 minimum steel"],
        "panel_min_thickness_applies": "static" in prob.constraints,
        "fractile_factor_k": prob.k, "realisations": len(prob.seeds), "seeds": list(prob.seeds),
        "track_classes": list(prob.track_classes), "speeds_kmh": list(prob.speeds_kmh),
        "bed_moduli_N_per_m3": list(prob.bed_moduli), "temperature": prob.temperature,
        "temperature_model": prob.temperature_model, "gamma_ct": prob.gamma_ct,
        "roadbed_stress_limit_Pa": prob.roadbed_limit, "t1_step_m": float(dd.t1_step), "t2_step_m": dd.t2_step,
        "verified_on_reference_model": verified,
        "evaluations": None if stats is None else stats.to_dict(),
        "reference_evaluations": None if ref_stats is None else ref_stats.to_dict(),
        "search_wall_time_s": t_search, "wall_time_s": time.perf_counter() - t0,
        "config": config.model_dump(mode="json"),
    }
    return DesignResult(designs, meta)
