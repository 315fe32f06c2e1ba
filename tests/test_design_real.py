"""The design search on the real 3D chain (a coarse model so that it stays a few minutes): consistency
with the thickness study of Fig. 12."""

from __future__ import annotations

import pytest

from slabtrack.config import load_config

#: coarse shells and a short track; a thin cover and φ6 bars so that the reinforcement fits down to
#: t1 = 4.5 cm and the dynamic stress, not the detailing, sets the thickness
TINY = {"stress": {"study_element_size": 0.52, "study_n_seats": 24, "study_shell_panels": 1},
        "design": {"reinforcement": {"cover": 0.010}}}


@pytest.mark.slow
def test_design_matches_thickness_study_crack_initiation(tmp_path):
    """Reference: ``thickness-study`` (``stress.thickness.thickness_study``) on the same model, seed and
    bed modulus, at the two grid thicknesses that bracket the design's optimum: its interpolated
    crack-initiation thickness lies within 0.5 cm of the optimum t1 (constraints = dynamic_uncracked,
    N = 1, k = 0, no curling stress, class C at 250 km/h, 100 MN/m³, C25/30, t2 = 0.26 m)."""
    from slabtrack.design.evaluate import StudyEvaluator
    from slabtrack.design.optimise import run_design
    from slabtrack.stress.thickness import thickness_study

    cfg = load_config(None, TINY | {
        "modal": {"cache_dir": str(tmp_path / "modal")}, "study": {"executor": "serial"},
        "simulation": {"seed": 1, "speed": 250 / 3.6},
        "dynamic_design": {"constraints": ["dynamic_uncracked"], "concrete_classes": ["C25/30"], "realisations": 1,
                           "fractile_factor": 0.0, "temperature": False, "track_classes": ["C"],
                           "speeds_kmh": [250.0], "bed_moduli": [100e6], "t2_values": [0.26], "dynamic_only": False,
                           "verify": False, "t1_min": 0.04, "t1_max": 0.20, "bar_diameters": [0.006],
                           "quick_overrides": {}}})
    ev = StudyEvaluator(cfg, tmp_path / "evaluations", quick=True)
    res = run_design(cfg, tmp_path, quick=True, evaluator=ev)
    best = res.classes[0].best
    assert best is not None and best.governing == "dynamic_uncracked"
    assert res.classes[0].search.boundaries[0.26].lower_bound_t1 < best.t1  # the dynamic check binds
    t1 = best.t1
    step = cfg.dynamic_design.t1_step
    study = thickness_study(cfg.updated({"stress": {"thicknesses": [round(t1 - step, 4), round(t1, 4)],
                                                    "bed_moduli": [100e6], "study_track_class": "C"}}))
    assert study.crack_initiation_t1_m is not None
    assert abs(t1 - study.crack_initiation_t1_m) <= 0.005
    # the design's stress at its optimum is the thickness study's (same model, seed, bed modulus)
    rec = [r for r in study.records if abs(r["t1_m"] - t1) < 1e-9][0]
    # (float32 superposition: equal to its rounding, whatever the BLAS threading)
    assert best.info["demand"]["panel_sigma1_Pa"] == pytest.approx(rec["max_principal_stress_Pa"], rel=1e-5)
