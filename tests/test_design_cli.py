"""``slabtrack design``: the JSON contract, bad input (exit 2, nothing written) and infeasible requests
(exit 4, with and without --json).  The 3D model is replaced by the surrogate of tests/test_design.py."""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main
from slabtrack.design import optimise
from slabtrack.design.evaluate import FunctionEvaluator
from test_design import surrogate

CONTRACT = {"concrete_class", "t1_m", "t2_m", "w1_m", "w2_m", "bar_diameter_m", "bar_spacing_m",
            "co2_concrete_kg_per_m", "co2_steel_kg_per_m", "co2_total_kg_per_m", "governing", "margins",
            "static_optimum_co2_kg_per_m", "n_evaluations"}

FAST = """
[dynamic_design]
realisations = 2
concrete_classes = ["C25/30"]
speeds_kmh = [250.0]
t2_values = [0.26]
verify = false
"""


@pytest.fixture
def surrogate_model(monkeypatch):
    monkeypatch.setattr(optimise, "StudyEvaluator", lambda config, out, quick, progress=None: FunctionEvaluator(surrogate))


def _write(tmp_path, text: str):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_json_contract_and_outputs(tmp_path, capsys, surrogate_model):
    cfg = _write(tmp_path, FAST)
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "--quick", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, list) and len(data) == 1
    assert CONTRACT <= set(data[0])
    assert all(v >= 0 for v in data[0]["margins"].values())
    for f in ("design.json", "design.csv", "design.html", "design.md", "figures/design_region.png"):
        assert (out / f).is_file(), f
    assert "CO2-optimal" in (out / "design.md").read_text()


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_infeasible_exit_4(tmp_path, capsys, surrogate_model, json_flag):
    """An RC crack-width limit no mesh can meet: exit code 4, one stderr line naming the least-violated
    constraint, with or without --json (then stdout is still the JSON list)."""
    cfg = _write(tmp_path, FAST.replace('realisations = 2', 'realisations = 2\nconstraints = ["dynamic_rc"]')
                 + "\n[rc]\ncrack_width_limit = 1e-6\n")
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "--out", str(out), *json_flag]) == 4
    cap = capsys.readouterr()
    assert "infeasible" in cap.err and "least-violated constraint dynamic_rc" in cap.err
    # one line names it (beside the progress line and the warning of the unusual 1e-6 m limit)
    assert len([ln for ln in cap.err.splitlines() if "least-violated" in ln]) == 1 and "Traceback" not in cap.err
    if json_flag:
        data = json.loads(cap.out)
        assert data[0]["t1_m"] is None and data[0]["least_violated"]["constraint"] == "dynamic_rc"
    assert (out / "design.json").is_file()


def test_statically_infeasible_without_dynamic_runs(tmp_path, capsys):
    """Static constraint alone with a panel thinner than the detailing minimum everywhere: exit 4 (no 3D run)."""
    cfg = _write(tmp_path, FAST.replace('realisations = 2', 'realisations = 2\nconstraints = ["static"]\n'
                                                         't1_min = 0.06\nt1_max = 0.10'))
    assert main(["design", "--config", str(cfg), "--out", str(tmp_path / "o"), "--json"]) == 4
    assert "least-violated constraint" in capsys.readouterr().err


@pytest.mark.parametrize("snippet,field", [
    ('constraints = ["dynamic_cracked"]', "dynamic_design.constraints"),
    ("concrete_classes = []", "dynamic_design.concrete_classes"),
    ('concrete_classes = ["C99/99"]', "dynamic_design.concrete_classes"),
    ('concrete_classes = ["C30/37"]', "dynamic_design.concrete_classes"),  # no cement content known
    ("fractile_factor = -1.0", "dynamic_design.fractile_factor"),
    ("realisations = 1", "dynamic_design"),  # N = 1 needs k = 0
    ("realisations = 0", "dynamic_design.realisations"),
    ("bed_moduli = [-1e8]", "dynamic_design.bed_moduli"),
    ("bar_diameters = []", "dynamic_design.bar_diameters"),
])
def test_bad_input_exit_2_nothing_written(tmp_path, capsys, snippet, field):
    cfg = _write(tmp_path, "[dynamic_design]\n" + snippet + "\n")
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {field}") and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_negative_crack_width_limit_exit_2(tmp_path, capsys):
    cfg = _write(tmp_path, '[dynamic_design]\nconstraints = ["dynamic_rc"]\n[rc]\ncrack_width_limit = -0.3e-3\n')
    out = tmp_path / "out"
    assert main(["design", "--config", str(cfg), "--out", str(out)]) == 2
    assert "rc.crack_width_limit" in capsys.readouterr().err
    assert not out.exists()


def test_n1_with_k0_is_accepted(tmp_path, capsys, surrogate_model):
    cfg = _write(tmp_path, FAST.replace("realisations = 2", "realisations = 1\nfractile_factor = 0.0"))
    assert main(["design", "--config", str(cfg), "--out", str(tmp_path / "o"), "--json"]) == 0


def test_reproduce_design_section(tmp_path, surrogate_model):
    """The reproduction's "beyond the paper" section builds from the design of the configured class."""
    from slabtrack.config import load_config
    from slabtrack.report import design as rdesign
    from slabtrack.report.build import SECTION_MODULES, plan_context

    cfg = load_config(None, {"study": {"report": {"sections": ["design"]}},
                             "dynamic_design": {"realisations": 2, "speeds_kmh": [250.0], "t2_values": [0.26]}})
    assert SECTION_MODULES["design"] is rdesign
    ctx = plan_context(cfg, tmp_path, quick=True)
    assert rdesign.plan(ctx) == []
    sec = rdesign.build(ctx, None)
    assert sec.available and sec.figures and sec.figures[0].png.startswith(b"\x89PNG")
    first = sec.tables[0]
    assert first.rows[0][0] == cfg.design.panel_class and first.rows[0][1] == "yes"
