"""Dynamic CO2 design (docs/design.md): search against a brute-force grid, re-evaluation of optima,
monotonicity fallback, infeasible requests, the cracked-panel fixed point and the evaluation store.

The dynamic model is replaced by closed-form surrogates (plate bending σ = 6 M/t1², a moment that falls
with the roadbed thickness): the search logic is what is verified here, against an exhaustive grid over
the same constraint functions.  The 3D model's agreement with the thickness study is checked through
the identity of the request's configuration with ``stress.thickness.study_config``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.design import constraints as cons
from slabtrack.design.evaluate import FunctionEvaluator, PassageRequest, request_config
from slabtrack.design.optimise import run_design
from slabtrack.design.point import Problem, evaluate_point
from slabtrack.design.search import boundary_search, drive


def surrogate(r: PassageRequest) -> dict[str, float]:
    """σ_I ∝ t1^−1.25 scaled to the thickness study's 3.6 MPa at 10 cm (×1.4), falling with t2, rising with
    speed, seeds scattering ±4 %; moments M = σ t1²/6; the roadbed stress falls with t2² (governs thin t2)."""
    sig = 1.4 * 3.6e6 * (0.10 / r.t1) ** 1.25 * (0.26 / (r.t2 + 0.1)) ** 0.5 * (r.speed_kmh / 250.0) ** 0.5
    sig *= (1.0 + 0.04 * ((r.seed % 3) - 1)) * (r.bed_modulus / 100e6) ** -0.1
    if r.panel_state != "uncracked":
        sig *= 0.8
    M = sig * r.t1**2 / 6.0
    return {"max_principal_stress_Pa": sig, "max_moment_longitudinal_Nm_per_m": M,
            "max_moment_lateral_Nm_per_m": 1.1 * M,
            "roadbed_max_principal_stress_Pa": 1.6e6 * (0.2 / r.t2) ** 2 * (0.12 / r.t1) ** 0.5}


def config(**dd):
    base = {"realisations": 3, "concrete_classes": ["C25/30"], "speeds_kmh": [250.0], "t2_values": [0.20, 0.32],
            "t2_step": 0.02, "t1_step": 0.005, "sensitivity_speeds_kmh": [], "dynamic_only": False}
    base.update(dd)
    return load_config(None, {"dynamic_design": base})


def brute_force(cfg, t2_grid) -> tuple[float, tuple[float, float]]:
    """Every (t1, t2) of the grids through the same constraint functions (no search)."""
    prob = Problem.from_config(cfg)
    ev = FunctionEvaluator(surrogate)
    best = (math.inf, (math.nan, math.nan))
    for t2 in t2_grid:
        for t1 in prob.t1_grid:
            p = drive(evaluate_point(prob, "C25/30", float(t1), float(t2)), ev)
            if p.feasible and p.co2_total < best[0]:
                best = (p.co2_total, (float(t1), float(t2)))
    return best


@pytest.mark.parametrize("constraints", [["dynamic_uncracked", "roadbed"], ["static", "dynamic_uncracked", "roadbed"]])
def test_optimum_within_one_grid_step_of_brute_force(constraints):
    """Reference: exhaustive grid over (t1, t2) (t1 step 5 mm, t2 step 2 cm) of the same constraints."""
    cfg = config(constraints=constraints, t1_step=0.01, t1_min=0.06, t1_max=0.30)
    ev = FunctionEvaluator(surrogate)
    res = run_design(cfg, evaluator=ev)
    best = res.classes[0].best
    t2_grid = np.round(np.arange(0.20, 0.32 + 1e-9, 0.02), 10)
    co2_bf, (t1_bf, t2_bf) = brute_force(cfg, t2_grid)
    # one grid step of CO2: a t1 step or a t2 step at the optimum
    step = max(cons.co2_concrete(cfg, "C25/30", best.t1 + 0.01, best.t2, 2.6, 3.2) - cons.co2_concrete(cfg, "C25/30", best.t1, best.t2, 2.6, 3.2),
               cons.co2_concrete(cfg, "C25/30", best.t1, best.t2 + 0.02, 2.6, 3.2) - cons.co2_concrete(cfg, "C25/30", best.t1, best.t2, 2.6, 3.2))
    assert best.co2_total <= co2_bf + step + 1e-9
    assert best.co2_total >= co2_bf - step - 1e-9  # cannot beat the grid by more than the static kink
    # and it is frugal: far fewer design points than the grid
    assert len(ev.stats.points_computed) < 0.3 * prob_points(cfg, t2_grid)


def prob_points(cfg, t2_grid) -> int:
    return Problem.from_config(cfg).t1_grid.size * len(t2_grid)


def test_returned_optimum_satisfies_constraints_when_re_evaluated():
    """Reference: a fresh evaluator (no cache) at the returned design gives the same, non-negative margins."""
    cfg = config(constraints=["static", "dynamic_uncracked", "roadbed"], dynamic_only=True,
                 speeds_kmh=[250.0, 300.0])
    res = run_design(cfg, evaluator=FunctionEvaluator(surrogate))
    for c in res.classes:
        for best, constraints in ((c.best, cfg.dynamic_design.constraints),
                                  (c.dynamic_only.best, ("dynamic_uncracked", "roadbed"))):
            prob = Problem.from_config(cfg, constraints)
            again = drive(evaluate_point(prob, c.panel_class, best.t1, best.t2, screen=False), FunctionEvaluator(surrogate))
            assert again.feasible
            assert again.margins == pytest.approx(best.margins)
            assert min(again.margins.values()) >= 0
            # one t1 step thinner violates a constraint (the optimum is on the boundary or the lower limit)
            thinner = drive(evaluate_point(prob, c.panel_class, best.t1 - cfg.dynamic_design.t1_step, best.t2,
                                           screen=False), FunctionEvaluator(surrogate))
            assert not thinner.feasible


def test_full_design_refines_the_quick_optimum_on_the_reference_model():
    """The full design (no ``quick``): the search runs on the quick model, then the boundary at each quick
    optimum's t2 is bracketed again on the reference model.  Reference model here: the surrogate with 6 %
    more panel stress, so the quick optimum is infeasible there.  Reference check: a fresh evaluator on
    that model at the returned design (feasible) and one t1 step thinner (infeasible)."""
    def stiffer(r):
        out = surrogate(r)
        out["max_principal_stress_Pa"] *= 1.06
        return out

    cfg = config(constraints=["dynamic_uncracked", "roadbed"], concrete_classes=["C25/30", "C40/50"])
    quick_ev, ref_ev = FunctionEvaluator(surrogate), FunctionEvaluator(stiffer)
    res = run_design(cfg, evaluator=quick_ev, reference_evaluator=ref_ev)
    assert res.meta["refined_on_reference_model"]
    prob = Problem.from_config(cfg)
    step = cfg.dynamic_design.t1_step
    for c in res.classes:
        q, best = c.quick_best, c.best
        assert q is not None and best is not None and best.t2 == q.t2
        assert c.verification is not None and c.verification.t1 == q.t1 and not c.verification.feasible
        assert best.t1 > q.t1
        again = drive(evaluate_point(prob, c.panel_class, best.t1, best.t2, screen=False), FunctionEvaluator(stiffer))
        thinner = drive(evaluate_point(prob, c.panel_class, best.t1 - step, best.t2, screen=False),
                        FunctionEvaluator(stiffer))
        assert again.feasible and not thinner.feasible
        assert c.summary()["quick_optimum"]["t1_m"] == q.t1
    # the reference model saw only the refinement: a few designs per class, listed as such in design.csv
    assert len(ref_ev.stats.points_computed) <= 4 * len(res.classes)
    ref_rows = [r for r in res.rows() if r["constraint_set"] == "chosen_reference_model"]
    assert len(ref_rows) == sum(len(c.reference.trials) for c in res.classes) > 0


def test_response_model_recovers_a_power_law():
    """Reference: demands D = a_cls t1^−1.6 t2^−0.4 written into the problem's memo (two classes, three t1,
    two t2, a balanced design): the penalised least squares has the closed form
    b = (S_t1 · (−1.6) + λ · (−1.25)) / (S_t1 + λ), c = S_t2 · (−0.4) / (S_t2 + λ), with S the sum of squared
    deviations of log t1 (log t2) within the classes and λ the prior weight; an unseen design is predicted
    within 1 %; with one design only, the slope is the default of the panel stress."""
    from slabtrack.design.predict import DEFAULT_SLOPE, PRIOR_WEIGHT, response_model

    lam = PRIOR_WEIGHT

    prob = Problem.from_config(config())
    law = {"C25/30": 3.0e5, "C40/50": 3.3e5}
    for cls, a in law.items():
        for t1 in (0.10, 0.14, 0.20):
            for t2 in (0.20, 0.30):
                prob.demands()[(cls, t1, t2)] = {"dynamic_uncracked": a * t1 ** -1.6 * t2 ** -0.4}
    m = response_model(prob, "dynamic_uncracked")
    lt1, lt2 = np.log([0.10, 0.14, 0.20]), np.log([0.20, 0.30])
    s_t1 = 2 * 2 * np.sum((lt1 - lt1.mean()) ** 2)  # 2 classes × 2 t2 per t1 deviation
    s_t2 = 2 * 3 * np.sum((lt2 - lt2.mean()) ** 2)
    assert m.b == pytest.approx((s_t1 * -1.6 + lam * -1.25) / (s_t1 + lam), rel=1e-9)
    assert m.c == pytest.approx(s_t2 * -0.4 / (s_t2 + lam), rel=1e-9)
    assert m("C40/50", 0.17, 0.25) == pytest.approx(3.3e5 * 0.17 ** -1.6 * 0.25 ** -0.4, rel=0.01)
    one = Problem.from_config(config())
    one.demands()[("C25/30", 0.12, 0.26)] = {"dynamic_uncracked": 4.0e6}
    assert response_model(one, "dynamic_uncracked").slope_t1() == pytest.approx(DEFAULT_SLOPE["dynamic_uncracked"])


def test_characteristic_value_and_interval():
    """Reference: hand computation, values 1, 2, 3: mean 2, s = 1, k = 2.33 → 4.33; t(0.975, 2) = 4.303."""
    c = cons.characteristic([1.0, 2.0, 3.0], 2.33)
    assert c.mean == pytest.approx(2.0) and c.std == pytest.approx(1.0) and c.value == pytest.approx(4.33)
    assert c.mean_interval == pytest.approx((2 - 4.3027 / math.sqrt(3), 2 + 4.3027 / math.sqrt(3)), rel=1e-4)
    one = cons.characteristic([5.0], 0.0)
    assert one.value == 5.0 and one.std == 0.0


def test_default_k_is_en1990_for_five_realisations():
    """Reference: EN 1990 Table D1, n = 5, V_X unknown: 2.33."""
    assert load_config().dynamic_design.k() == pytest.approx(2.33, abs=0.006)


def bumpy(r: PassageRequest) -> dict[str, float]:
    """The surrogate with a resonance-like bump: stress × 1.4 for 11.5 cm ≤ t1 ≤ 12.5 cm, just above its
    11 cm boundary at t2 = 0.26 m (N = 1, k = 0, no curling stress)."""
    out = surrogate(r)
    if 0.115 - 1e-9 <= r.t1 <= 0.125 + 1e-9:
        out["max_principal_stress_Pa"] *= 1.4
    return out


def bumpy_config(**dd):
    return config(constraints=["dynamic_uncracked"], t2_values=[0.26], realisations=1, fractile_factor=0.0,
                  temperature=False, **dd)


def smallest_t1_above_which_all_feasible(prob: Problem, t2: float) -> float:
    """The reference of the fallback: every grid t1 of ``bumpy`` evaluated, the smallest above which all are
    feasible."""
    ev = FunctionEvaluator(bumpy)
    feas = [drive(evaluate_point(prob, "C25/30", float(t), t2), ev).feasible for t in prob.t1_grid]
    i = len(feas) - 1
    while i > 0 and feas[i - 1]:
        i -= 1
    return float(prob.t1_grid[i])


def test_non_monotone_response_falls_back_to_a_scan():
    """``bumpy``: the check trial above the boundary sees the bump, the search scans and returns the
    smallest t1 above which every grid point is feasible (reference: that definition on the whole grid)."""
    prob = Problem.from_config(bumpy_config())
    b = drive(boundary_search(prob, "C25/30", 0.26), FunctionEvaluator(bumpy))
    assert not b.monotone and b.fallback
    assert b.t1 == pytest.approx(smallest_t1_above_which_all_feasible(prob, 0.26))


def test_optimum_boundary_is_checked_for_monotonicity():
    """The class search runs the check trial only at the boundary holding the optimum: the same bump is
    seen by ``run_design`` there (fallback), and the optimum is the scan's answer (same reference)."""
    cfg = bumpy_config(t2_step=0.2)
    res = run_design(cfg, evaluator=FunctionEvaluator(bumpy))
    b = res.classes[0].search.boundaries[0.26]
    assert not b.monotone and b.fallback
    assert res.classes[0].best.t1 == pytest.approx(smallest_t1_above_which_all_feasible(Problem.from_config(cfg), 0.26))


def test_consistent_with_thickness_study_crossing():
    """With N = 1, k = 0, no curling stress, t2 fixed, one class/speed/bed modulus, the optimum is the
    smallest grid t1 above the crossing σ_I(t1) = f_ctm,fl(t1) — the thickness study's
    ``crack_initiation`` on the same σ_I(t1) — so within one t1 step (5 mm) of it."""
    from slabtrack.codes.ec2 import f_ctm_fl
    from slabtrack.stress.thickness import crack_initiation

    cfg = config(constraints=["dynamic_uncracked"], t2_values=[0.26], realisations=1, fractile_factor=0.0,
                 temperature=False, track_classes=["C"], speeds_kmh=[250.0], bed_moduli=[100e6])
    res = run_design(cfg, evaluator=FunctionEvaluator(surrogate))
    ts = np.round(np.arange(0.06, 0.30 + 1e-9, 0.02), 10)
    f = cfg.materials.concrete_class("C25/30")
    sig = np.array([surrogate(PassageRequest("C25/30", t, 0.26, 2.6, 3.2, 100e6, "C", 250.0, 1))["max_principal_stress_Pa"]
                    for t in ts])
    _, t_init = crack_initiation(ts, sig - f_ctm_fl(f.f_ctm, ts))
    t1 = res.classes[0].best.t1
    assert res.classes[0].best.governing in ("dynamic_uncracked", "reinforcement")
    assert abs(t1 - t_init) <= 0.005 + 1e-9


def test_quick_request_is_the_thickness_study_model():
    """Reference: ``stress.thickness.study_config`` (the Fig. 12 model): with ``quick_overrides = {}`` a quick
    design request for the same t1, t2, bed modulus and class is the same configuration (so the same basis,
    seed and passage); with the default overrides it is the thickness study run with the same 48 seats,
    2 shell panels and 400 Hz cut-off (what docs/design.md tells a user to run for the comparison).  The
    one difference: a design passage takes its maxima by ``stress.maxima_method = "headline"``, which
    gives the thickness study's ("refine") panel and roadbed maxima (tests/test_stress_refine.py)."""
    from slabtrack.stress.thickness import study_config

    base = load_config(None, {"dynamic_design": {"quick_overrides": {}}})
    req = PassageRequest("C25/30", 0.11, base.design.t2, base.design.w1, base.design.w2, 100e6, "C", 250.0, 1)
    got = request_config(base, req, quick=True)
    assert got.stress.maxima_method == "headline" and base.stress.maxima_method == "refine"
    assert got.updated({"stress": {"maxima_method": "refine"}}) == study_config(base, 0.11, 100e6)
    full = request_config(base, req, quick=False)
    assert full.track.mesh.element_size == base.track.mesh.element_size

    default = load_config()
    quick = request_config(default, req, quick=True)
    ts = study_config(default.updated({"stress": {"study_n_seats": 48, "study_shell_panels": 2},
                                       "modal": {"fmax": 400.0, "real_mode_factor": 1.25}}), 0.11, 100e6)
    for section in ("design", "track", "modal", "simulation", "irregularity", "vehicle", "materials"):
        assert getattr(quick, section) == getattr(ts, section), section


def test_infeasible_request_reports_least_violated_constraint():
    """w_max = 0.001 mm cannot be met by any mesh under the surrogate's moments: the run ends infeasible
    with exit code 4 and names the least-violated constraint."""
    cfg = config(constraints=["dynamic_rc"], t2_values=[0.26]).updated({"rc": {"crack_width_limit": 1e-6}})
    res = run_design(cfg, evaluator=FunctionEvaluator(surrogate))
    assert not res.feasible and res.exit_code == 4
    lv = res.least_violated()
    assert lv["constraint"] == "dynamic_rc" and lv["margin"] < 0
    s = res.summary()[0]
    assert s["t1_m"] is None and s["least_violated"]["constraint"] == "dynamic_rc"


def test_cracked_panel_fixed_point_converges_and_is_reported():
    """dynamic_rc alone: the mesh is chosen by the minimum-steel search under the cracked-panel moments
    and iterated until it no longer changes."""
    cfg = config(constraints=["dynamic_rc"], t2_values=[0.26])
    res = run_design(cfg, evaluator=FunctionEvaluator(surrogate))
    b = res.classes[0].best
    assert b is not None and b.feasible
    assert b.info["rc_converged"] and 1 <= len(b.info["rc_iterations"]) <= cfg.dynamic_design.rc_max_iterations
    assert b.margins["dynamic_rc"] >= 0 and b.reinforcement.qualified
    from slabtrack.report.design import design_section

    table = [t for t in design_section(res).tables if t.title.startswith("Cracked panel")]
    assert len(table) == 1 and len(table[0].rows) == len(b.info["rc_iterations"])
    assert table[0].rows[-1][-1] == "yes"


def test_minimum_reinforcement_meets_ec2_and_fits():
    """Reference: EC2 Eq. 7.1 / 9.2.1.1 by hand for C25/30, t1 = 0.19 m: k_c 0.4, k 1.0, f_ctm 2.6 MPa,
    A_ct 0.095 m²/m, f_yk 500 MPa → 1.976 cm²/m; 9.2.1.1: 0.26·2.6/500·d, d = 0.19 − 0.02 − 0.015."""
    cfg = load_config()
    a = cons.minimum_area(cfg, "C25/30", 0.19, 0.010)
    assert a == pytest.approx(max(0.4 * 1.0 * 2.6e6 * 0.095 / 500e6, 0.26 * 2.6 / 500 * 0.155), rel=1e-9)
    r = cons.minimum_reinforcement(cfg, "C25/30", 0.19, 2.6, (0.010, 0.012, 0.016))
    assert r.qualified and r.area_per_layer_m2_per_m >= r.area_min_m2_per_m and r.spacing_m <= 0.25
    thin = cons.minimum_reinforcement(cfg, "C25/30", 0.08, 2.6, (0.010,))
    assert not thin.fits and thin.margin < 0  # 20 mm cover + 2 × 10 mm reaches mid-depth of 8 cm


def test_reinforcement_margin_includes_the_depth_of_the_two_layers():
    """By hand, 20 mm cover and φ10 bars: two layers need 40 mm of each half of the panel, so at t1 = 8.5 cm
    the depth margin is 1 − 0.040/0.0425 = 0.0588, below the area margin 1 − A_s,min/A_s, and the mesh's
    margin is that depth margin; at t1 = 19 cm the area margin is the smaller (the EC2 minimum governs)."""
    cfg = load_config()
    thin = cons.minimum_reinforcement(cfg, "C25/30", 0.085, 2.6, (0.010,))
    assert thin.fits and thin.depth_margin == pytest.approx(1.0 - 0.040 / 0.0425, rel=1e-12)
    assert thin.margin == pytest.approx(thin.depth_margin, rel=1e-12)
    assert 1.0 - thin.area_min_m2_per_m / thin.area_per_layer_m2_per_m > thin.depth_margin
    ref = cons.minimum_reinforcement(cfg, "C25/30", 0.19, 2.6, (0.010,))
    assert ref.margin == pytest.approx(1.0 - ref.area_min_m2_per_m / ref.area_per_layer_m2_per_m, rel=1e-12)
    assert ref.depth_margin == pytest.approx(1.0 - 0.040 / 0.095, rel=1e-12) and ref.depth_margin > ref.margin


def test_evaluation_store_is_resumable(tmp_path, monkeypatch):
    """Every evaluation is a run in the study store: a second run computes nothing."""
    from slabtrack.design import evaluate
    from slabtrack.design.evaluate import StudyEvaluator
    from slabtrack.study.tasks import Task

    def fake_passage(config, track_class, speed_kmh, seed, panel_state="uncracked"):
        d = config.design
        return surrogate(PassageRequest(d.panel_class, d.t1, d.t2, d.w1, d.w2, config.track.foundation.stiffness,
                                        track_class, speed_kmh, seed, panel_state))

    monkeypatch.setattr(evaluate, "passage_task", Task(run=fake_passage))
    cfg = config(constraints=["dynamic_uncracked"], t2_values=[0.26], realisations=2).updated(
        {"study": {"executor": "serial"}})
    ev1 = StudyEvaluator(cfg, tmp_path / "evaluations", quick=True)
    r1 = run_design(cfg, evaluator=ev1)
    ev2 = StudyEvaluator(cfg, tmp_path / "evaluations", quick=True)
    r2 = run_design(cfg, evaluator=ev2)
    assert ev1.stats.passages_computed > 0 and ev2.stats.passages_computed == 0
    assert r1.classes[0].best.t1 == r2.classes[0].best.t1
    assert len(list((tmp_path / "evaluations" / "runs").glob("*.nc"))) == ev1.stats.passages_computed
