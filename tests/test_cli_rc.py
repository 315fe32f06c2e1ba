"""``slabtrack rc`` commands: the CLI contract of docs/rc_model.md (Command line) and one-line errors (exit 2) for bad input.

References for values: RC case T5/T6 and Table 9 (the library is verified in tests/test_rc_*.py;
here only the wiring, keys and units are checked against those same independent values).
"""

import json

import pytest

from slabtrack.cli import main


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_stiffness_json(capsys):
    code, out, _ = run(capsys, "rc", "stiffness", "--panel-class", "C25/30", "--t1", "0.19", "--cover", "0.02",
                       "--bar-diameter", "0.02", "--spacing", "0.14", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("EI_state1_Nm2_per_m", "EI_state2_short_Nm2_per_m", "EI_state2_long_Nm2_per_m", "ratio_short",
                "ratio_long", "phi_creep", "eps_cs"):
        assert key in d
    assert d["EI_state1_Nm2_per_m"] == pytest.approx(21.113e6, rel=1e-4)  # R12
    assert d["ratio_short"] == pytest.approx(0.339, abs=0.0015)  # Table 9
    assert d["ratio_long"] == pytest.approx(0.274, abs=0.0015)
    assert d["phi_creep"] == pytest.approx(1.8413, rel=1e-4) and d["eps_cs"] == pytest.approx(2.5271e-4, rel=1e-4)


def test_stiffness_other_class_and_text(capsys):
    code, out, _ = run(capsys, "rc", "stiffness", "--panel-class", "C40/50", "--t1", "0.18", "--json")
    assert code == 0 and json.loads(out)["ratio_short"] == pytest.approx(0.318, abs=0.0015)
    code, out, _ = run(capsys, "rc", "stiffness")
    assert code == 0 and "State II short" in out


def test_check_json_full_restraint(capsys):
    """T6: full restraint, long term, paper's moment → State II, σ_s,tot 125.81 MPa, n_cr 1."""
    code, out, _ = run(capsys, "rc", "check", "--panel-class", "C25/30", "--t1", "0.19", "--moment", "9720",
                       "--restraint", "full", "--term", "long", "--json")
    assert code == 0
    d = json.loads(out)
    for key in ("state", "steel_stress_Pa", "crack_width_m", "n_cracks", "fatigue_equivalent_stress_Pa", "fatigue_limit_Pa", "passed"):
        assert key in d
    assert d["state"] == "II" and d["n_cracks"] == 1
    assert d["steel_stress_Pa"] == pytest.approx(125.81e6, rel=1e-3)
    assert d["fatigue_limit_Pa"] == pytest.approx(229.5e6) and d["passed"] is True


def test_check_default_state_and_forced_state(capsys):
    """Paper's moment, no restraint: the panel stays uncracked (State I); --state II gives T5's 29.99 MPa."""
    code, out, _ = run(capsys, "rc", "check", "--panel-class", "C25/30", "--t1", "0.19", "--moment", "9720", "--json")
    assert code == 0 and json.loads(out)["state"] == "I" and json.loads(out)["crack_width_m"] == 0.0
    code, out, _ = run(capsys, "rc", "check", "--moment", "9720", "--state", "II", "--json")
    d = json.loads(out)
    assert d["state"] == "II" and d["steel_stress_Pa"] == pytest.approx(29.990e6, rel=1e-3)
    code, out, _ = run(capsys, "rc", "check", "--moment", "9720", "--restraint", "full", "--term", "short")
    assert code == 0 and "State II" in out


def test_min_steel_json(capsys):
    code, out, _ = run(capsys, "rc", "min-steel", "--panel-class", "C25/30", "--t1", "0.19", "--moment", "9720",
                       "--restraint", "none", "--json")
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 6
    for r in rows:
        for key in ("bar_diameter_m", "max_spacing_m", "steel_kg_per_panel", "co2_kg_per_panel", "governing"):
            assert key in r
        assert r["co2_kg_per_panel"] == pytest.approx(0.548 * r["steel_kg_per_panel"])
    code, out, _ = run(capsys, "rc", "min-steel", "--restraint", "full")
    assert code == 0 and "φ20/140" in out


def test_equivalent_json(capsys):
    code, out, _ = run(capsys, "rc", "equivalent", "--json")
    d = json.loads(out)
    assert d["cracked_short"]["t_m"] == pytest.approx(0.1404, rel=1e-3)  # R32
    assert d["cracked_long"]["t_m"] == pytest.approx(0.1852, rel=1e-3)


def test_studies_command(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr("slabtrack.rc.parametric.write_studies", _fake_write)
    code, out, _ = run(capsys, "rc", "studies", "--out", str(tmp_path), "--json")
    assert code == 0 and json.loads(out)["files"] == [str(tmp_path / "x.csv")]


def _fake_write(cfg, out, moment, plots=True):
    # the real writer is exercised in tests/test_rc_studies.py; here only the CLI wiring
    assert moment == 9720.0 and plots
    return [out / "x.csv"]


@pytest.mark.parametrize(
    "args, field",
    [
        (["rc", "check", "--cover", "0.095"], "--cover"),  # cover ≥ t1/2
        (["rc", "stiffness", "--t1", "0.19", "--cover", "0.1"], "--cover"),
        (["rc", "stiffness", "--spacing", "0.02"], "--spacing"),  # spacing ≤ bar diameter
        (["rc", "check", "--spacing", "0.015"], "--spacing"),
        (["rc", "check", "--t1", "-0.19"], "--t1"),  # negative sizes
        (["rc", "stiffness", "--cover", "-0.02"], "--cover"),
        (["rc", "stiffness", "--bar-diameter", "-0.02"], "--bar-diameter"),
        (["rc", "stiffness", "--spacing", "-0.14"], "--spacing"),
        (["rc", "min-steel", "--t1", "0"], "--t1"),
        (["rc", "check", "--panel-class", "C99/1"], "--panel-class"),  # unknown class
        (["rc", "stiffness", "--panel-class", "B500"], "--panel-class"),
        (["rc", "min-steel", "--panel-class", "C26/31"], "--panel-class"),
        (["rc", "check", "--moment", "abc"], "--moment"),  # non-numeric
        (["rc", "check", "--moment", "nan"], "--moment"),  # the option as typed
        (["rc", "check", "--restraint", "half"], "--restraint"),
        (["rc", "check", "--term", "medium"], "--term"),
        (["rc", "stiffness", "--config", "/nonexistent.toml"], "config"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, args, field):
    code, out, err = run(capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}")
    assert "Traceback" not in err


def test_unknown_rc_config_key(capsys, tmp_path):
    p = tmp_path / "c.toml"
    p.write_text("[rc]\nRH = 80\nhumidity = 3\n")
    code, _, err = run(capsys, "rc", "stiffness", "--config", str(p))
    assert code == 2 and err.startswith("error: rc.humidity")


def test_rc_toml_options(capsys, tmp_path):
    """[rc] options from TOML reach the model: h0 = t1 gives the docs/verification.md, R15–R17 alternative 27.2 % long term."""
    p = tmp_path / "c.toml"
    p.write_text('[rc]\nh0_rule = "thickness"\ncover_range = [0.02, 0.04, 0.005]\n')
    code, out, _ = run(capsys, "rc", "stiffness", "--config", str(p), "--json")
    assert code == 0 and json.loads(out)["ratio_long"] == pytest.approx(0.272, abs=0.0015)
