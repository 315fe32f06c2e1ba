"""Named design load cases (``[[dynamic_design.load_cases]]``, docs/design.md "Load cases"): added to the plain
cases, merged onto the design's config, refused when they touch the design, and the design holding in every
case (surrogate response of tests/test_design.py; the reference is a brute-force check of the same constraints)."""

from __future__ import annotations

import pytest
from test_design import config, surrogate

from slabtrack.config import load_config
from slabtrack.design.evaluate import FunctionEvaluator, PassageRequest, request_config
from slabtrack.design.optimise import run_design, validate_request
from slabtrack.design.point import Problem, evaluate_point
from slabtrack.design.search import drive
from slabtrack.errors import SlabtrackInputError

FLAT = {"vehicle": {"wheel_defects": [{"type": "flat", "length": 0.05, "shape": "rounded"}]},
        "simulation": {"speed": 250 / 3.6}}


def flat_case(**kw):
    return {"name": "flat", "overrides": FLAT, **kw}


def test_named_cases_are_added_not_multiplied():
    """2 speeds × 1 class × 1 bed × 3 seeds plain, plus 2 seeds of the named case = 8 passages."""
    cfg = config(speeds_kmh=[250.0, 300.0], load_cases=[flat_case(realisations=2)])
    prob = Problem.from_config(cfg)
    reqs = prob.requests("C25/30", 0.10, 0.26)
    assert len(reqs) == 8
    named = [r for r in reqs if r.load_case == "flat"]
    assert len(named) == 2 and [r.speed_kmh for r in named] == pytest.approx([250.0, 250.0])
    assert {r.seed for r in named} == {1, 2}
    # the request's config carries the case's overrides, merged onto the design's
    rc = request_config(cfg, named[0], quick=False)
    assert rc.vehicle.wheel_defects[0].length == 0.05 and rc.design.panel_class == "C25/30"
    assert not request_config(cfg, reqs[0], quick=False).vehicle.wheel_defects


@pytest.mark.parametrize(("case", "field", "match"), [
    ({"name": "x", "overrides": {"design": {"t1": 0.1}}}, "dynamic_design.load_cases.0.overrides", "may not override design"),
    ({"name": "x", "overrides": {"dynamic_design": {"realisations": 2}}}, "dynamic_design.load_cases.0.overrides",
     "may not override dynamic_design"),
    ({"name": "x", "overrides": {"nonsense": {}}}, "dynamic_design.load_cases.0.overrides", "unknown config section"),
    ({"name": "", "overrides": {}}, "dynamic_design.load_cases.0.name", ""),
    ({"name": "x", "realisations": 0}, "dynamic_design.load_cases.0.realisations", "must be ≥"),
])
def test_bad_load_cases_are_refused(case, field, match):
    with pytest.raises(SlabtrackInputError, match=match or None) as err:
        config(load_cases=[case])
    assert err.value.field == field


def test_bad_overrides_are_refused_before_any_work():
    cfg = config(load_cases=[{"name": "x", "overrides": {"vehicle": {"wheel_defects": [{"type": "flat", "length": 2.0}]}}}])
    with pytest.raises(SlabtrackInputError, match="diameter") as err:
        validate_request(cfg)
    assert err.value.field == "dynamic_design.load_cases.0.overrides.vehicle.wheel_defects.0.length"
    with pytest.raises(SlabtrackInputError, match="distinct"):
        config(load_cases=[flat_case(), flat_case()])


def with_flat(r: PassageRequest) -> dict[str, float]:
    """The surrogate with 25 % more panel stress in the flat case (the impact governs the panel)."""
    out = surrogate(r)
    if r.load_case == "flat":
        out["max_principal_stress_Pa"] *= 1.25
    return out


def test_design_holds_in_every_case_and_names_the_governing_one():
    """With the flat case the optimum is thicker than without, every per-case margin in the design JSON is
    ≥ 0 at the optimum, one t1 step thinner fails the flat case, and the governing case of the panel
    constraint is the flat one (roadbed: a plain case, the flat does not change the roadbed stress here)."""
    plain_cfg = config(constraints=["dynamic_uncracked", "roadbed"])
    cfg = config(constraints=["dynamic_uncracked", "roadbed"], load_cases=[flat_case()])
    plain = run_design(plain_cfg, evaluator=FunctionEvaluator(surrogate)).classes[0].best
    res = run_design(cfg, evaluator=FunctionEvaluator(with_flat))
    best = res.classes[0].best
    assert best.t1 > plain.t1 or best.t2 != plain.t2
    gov = best.info["governing_load_case"]
    assert gov["dynamic_uncracked"] == "flat" and gov["roadbed"].startswith("plain")
    assert res.classes[0].summary()["governing_load_case"] == gov
    rows = best.statistics
    assert {r["load_case"] for r in rows} == {"plain", "flat"}
    assert all(m >= 0 for r in rows for m in r["margins"].values())
    prob = Problem.from_config(cfg)
    thinner = drive(evaluate_point(prob, "C25/30", best.t1 - cfg.dynamic_design.t1_step, best.t2, screen=False),
                    FunctionEvaluator(with_flat))
    flat_row = next(r for r in thinner.statistics if r["load_case"] == "flat")
    assert not thinner.feasible and flat_row["margins"]["dynamic_uncracked"] < 0


def test_example_config_loads():
    cfg = load_config("examples/design_wheel_flat.toml")
    validate_request(cfg)
    prob = Problem.from_config(cfg)
    assert [c.name for c in prob.load_cases] == ["rounded 50 mm flat"]
    assert len(prob.requests("C40/50", 0.10, 0.26)) == 2 * 5 + 5


def test_quick_model_of_a_flat_case_gets_the_automatic_settings():
    """``--quick`` lowers the cut-off to 400 Hz (quick_overrides); a case with a flat runs at the automatic
    5000 Hz all the same (what stress_setup and run_passage apply), a plain case keeps the quick 400 Hz."""
    from slabtrack.dynamics.passage import defect_settings

    cfg = config(load_cases=[flat_case()])
    reqs = Problem.from_config(cfg).requests("C25/30", 0.10, 0.26)
    named = next(r for r in reqs if r.load_case == "flat")
    quick_flat = request_config(cfg, named, quick=True)
    assert quick_flat.modal.fmax == 400.0 and defect_settings(quick_flat).modal.fmax == 5000.0
    assert defect_settings(request_config(cfg, reqs[0], quick=True)).modal.fmax == 400.0


def _flat_design():
    cfg = config(constraints=["dynamic_uncracked", "roadbed"], load_cases=[flat_case()])
    return run_design(cfg, evaluator=FunctionEvaluator(with_flat))


def test_report_tabulates_cases_and_names_the_governing_one(tmp_path):
    """The design report (markdown and HTML) has a per-class load-case table: the case names, the demand in MPa
    and the margin of each constraint per case, the governing case named per constraint.  References: the
    surrogate's construction (the flat case scales every panel stress by 1.25, so its characteristic value,
    mean + k·std, is exactly 1.25 × the plain one) and the design's own margin, the worst over the cases."""
    from slabtrack.report.design import design_section, write_design_report

    res = _flat_design()
    best = res.classes[0].best
    table = next(t for t in design_section(res).tables if "load cases at the optimum" in t.title)
    assert table.title.startswith("C25/30")
    assert table.column("load case") == ["plain", "flat"]
    demand = table.column("dynamic_uncracked demand [MPa]")
    assert demand[1] == pytest.approx(1.25 * demand[0], rel=1e-12)
    assert 1.0 < demand[0] < 10.0  # in MPa, not Pa
    margins = table.column("dynamic_uncracked margin [–]")
    assert min(margins) == pytest.approx(best.margins["dynamic_uncracked"], rel=1e-12) == margins[1]
    assert table.column("roadbed margin [–]")[0] == pytest.approx(best.margins["roadbed"], rel=1e-12)
    assert table.column("governs") == ["roadbed", "dynamic_uncracked"]
    assert "dynamic_uncracked: flat (margin" in table.notes
    write_design_report(res, tmp_path)
    for name in ("design.md", "design.html"):
        text = (tmp_path / name).read_text()
        assert "load cases at the optimum" in text and "dynamic_uncracked: flat (margin" in text
        assert "dynamic_uncracked margin [–]" in text and "roadbed demand [MPa]" in text


def test_report_without_named_cases_is_unchanged():
    """Without named load cases the report has exactly the tables and columns it had before the load-case
    tables existed (pinned here), and no load-case column or text."""
    from slabtrack.report.design import design_section
    from slabtrack.report.render import to_markdown

    res = run_design(config(constraints=["dynamic_uncracked", "roadbed"]), evaluator=FunctionEvaluator(surrogate))
    sec = design_section(res)
    assert [t.title for t in sec.tables] == [
        "Optimum per concrete class, beside the static-standard optimum and the dynamic-only optimum",
        "Margins of every constraint (1 − demand/capacity)",
        "Characteristic values at the optimum (per realisation: the maximum over the panel / roadbed)",
        "Evaluated designs (all margins in design.csv)"]
    assert sec.tables[2].columns == ["class", "k_f [MN/m³]", "track class", "speed [km/h]", "quantity (MPa or kNm/m)",
                                     "N", "mean", "std", "95 % interval of the mean", "k", "characteristic"]
    assert "load case" not in to_markdown("t", [sec], {}, "figures").lower()
