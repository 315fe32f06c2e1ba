"""CLI contract of the static commands (docs/static_method.md, §7 Command line): JSON shapes, readable tables, files, and every bad input
(one line on stderr naming the field, exit code 2, no traceback, nothing written)."""

import json

import pytest

from slabtrack.cli import main


def run(capsys, args):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_check_json_contract(capsys):
    code, out, err = run(capsys, ["check", "--panel-class", "C25/30", "--t1", "0.19", "--t2", "0.26", "--json"])
    assert code == 0 and err == ""
    d = json.loads(out)
    assert isinstance(d["passed"], bool)
    assert isinstance(d["safety_factors"], dict) and all(isinstance(v, float) for v in d["safety_factors"].values())
    assert d["limiting"] == min(d["safety_factors"], key=d["safety_factors"].get)
    assert d["co2_kg_per_m"] == pytest.approx(137.745, abs=1e-3)  # Eq. 1 (docs/verification.md S5: 137.7)


def test_check_options_and_units(capsys):
    """--axle-load is in tonnes at the CLI edge; widths are forwarded."""
    _, out17, _ = run(capsys, ["check", "--t1", "0.2", "--t2", "0.3", "--w1", "2.8", "--w2", "3.4", "--json"])
    _, out25, _ = run(capsys, ["check", "--t1", "0.2", "--t2", "0.3", "--w1", "2.8", "--w2", "3.4",
                               "--axle-load", "25", "--json"])
    a, b = json.loads(out17), json.loads(out25)
    assert a["w1_m"] == 2.8 and a["w2_m"] == 3.4 and b["axle_load_kg"] == 25000.0
    assert b["safety_factors"]["roadbed_bottom_longitudinal"] < a["safety_factors"]["roadbed_bottom_longitudinal"]


def test_check_table(capsys):
    code, out, _ = run(capsys, ["check", "--panel-class", "C40/50", "--t1", "0.18", "--t2", "0.15"])
    assert "limiting" in out and "CO2" in out and ("PASSED" in out or "FAILED" in out)
    assert code == (0 if "PASSED" in out else 1)  # exit 1: the check ran and failed


def test_check_single_layer_flag(capsys):
    code, out, _ = run(capsys, ["check", "--t1", "0.3", "--single-layer", "--json"])
    d = json.loads(out)
    assert d["t2_m"] == 0.0 and code == (0 if d["passed"] else 1)


def test_optimise_json_contract(capsys):
    code, out, err = run(capsys, ["optimise", "--json"])
    assert code == 0
    d = json.loads(out)
    assert [x["concrete_class"] for x in d] == ["C25/30", "C40/50", "C50/60"]
    for x in d:
        for k in ("co2_kg_per_m", "t1_m", "w1_m", "t2_m", "w2_m"):
            assert isinstance(x[k], float)
        assert isinstance(x["limiting"], str)
        assert (x["w1_m"], x["w2_m"]) == (2.6, 3.2)


def test_optimise_table_shows_paper_values(capsys):
    code, out, _ = run(capsys, ["optimise"])
    assert code == 0 and "paper" in out and "137" in out and "152" in out and "f_opt" in out


def test_feasibility_map_and_study_write_files(capsys, tmp_path):
    code, out, _ = run(capsys, ["feasibility-map", "--axle-load", "25", "--points", "20", "--out",
                                str(tmp_path / "m"), "--json"])
    assert code == 0
    d = json.loads(out)
    names = sorted(p.name for p in (tmp_path / "m").iterdir())
    assert names == [".slabtrack-output.json",  # the --out record (docs/user_guide.md, one run per folder)
                     "fig6_feasibility_25t.csv", "fig6_feasibility_25t.json", "fig6_feasibility_25t.png"]
    assert set(d["kinks"]) == {"C25/30", "C40/50", "C50/60"}
    code, out, _ = run(capsys, ["axle-load-study", "--min", "15", "--max", "17", "--step", "2", "--out",
                                str(tmp_path / "s")])
    assert code == 0
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == [".slabtrack-output.json", "fig7_axle_load_study.csv",
                                                                   "fig7_axle_load_study.png"]
    rows = (tmp_path / "s" / "fig7_axle_load_study.csv").read_text().splitlines()
    assert len(rows) == 3 + 3 * 2  # 2 comment lines (title, provenance) + header + 3 classes × 2 loads
    assert rows[1].startswith("# provenance:") and "slabtrack_version" in rows[1]


BAD = [
    (["check", "--t1", "0", "--t2", "0.26"], "--t1"),
    (["check", "--t1", "-0.1", "--t2", "0.26"], "--t1"),
    (["check", "--t1", "abc", "--t2", "0.26"], "--t1"),
    (["check", "--t1", "0.19", "--t2", "0"], "--t2"),
    (["check", "--t1", "0.19", "--t2", "-0.2"], "--t2"),
    (["check", "--t1", "0.19", "--t2", "x1"], "--t2"),
    (["check", "--t1", "0.19", "--t2", "0.26", "--w1", "-2"], "--w1"),
    (["check", "--t1", "0.19", "--t2", "0.26", "--w1", "1.0"], "w1"),  # narrower than the seat-load spacing
    (["check", "--t1", "0.19", "--t2", "0.26", "--w2", "2.0"], "w2"),  # roadbed narrower than the panel
    (["check", "--panel-class", "C99/99", "--t1", "0.19", "--t2", "0.26"], "--panel-class"),
    (["check", "--t1", "0.19", "--t2", "0.26", "--axle-load", "0"], "--axle-load"),
    (["check", "--t1", "0.19", "--t2", "0.26", "--axle-load", "-17"], "--axle-load"),
    (["optimise", "--axle-load", "0"], "--axle-load"),
    (["optimise", "--axle-load", "-3"], "--axle-load"),
    (["optimise", "--axle-load", "heavy"], "--axle-load"),
    (["feasibility-map", "--axle-load", "0", "--out", "OUT"], "--axle-load"),
    (["feasibility-map", "--axle-load", "17", "--points", "1", "--out", "OUT"], "--points"),
    (["axle-load-study", "--min", "-15", "--out", "OUT"], "--min"),
    (["axle-load-study", "--max", "0", "--out", "OUT"], "--max"),
    (["axle-load-study", "--min", "20", "--max", "15", "--out", "OUT"], "--max"),
]


@pytest.mark.parametrize("args, field", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_one_line_exit_2_nothing_written(capsys, tmp_path, args, field):
    args = [str(tmp_path / "out") if a == "OUT" else a for a in args]
    code, out, err = run(capsys, args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and field in lines[0]
    assert "Traceback" not in err and out == ""
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "toml, field",
    [
        ("[static\nbond = 'full'\n", "config"),  # malformed
        ("[static]\nbond = 'full'\nfudge = 1.0\n", "static.fudge"),  # unknown key
        ("[static.temperature]\npositive_gradient = -5\n", "static.temperature.positive_gradient"),  # range
        ("[materials.roadbed]\nE = 0\n", "materials.roadbed.E"),
    ],
)
@pytest.mark.parametrize("cmd", [["check", "--t1", "0.19", "--t2", "0.26"], ["optimise"],
                                 ["feasibility-map", "--out", "OUT"], ["axle-load-study", "--out", "OUT"]])
def test_bad_config_one_line_exit_2(capsys, tmp_path, toml, field, cmd):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(toml)
    args = [str(tmp_path / "out") if a == "OUT" else a for a in cmd] + ["--config", str(cfg)]
    code, out, err = run(capsys, args)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and field in lines[0] and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_config_overrides_method(capsys, tmp_path):
    """A [static] override from TOML changes the check (constructive minimum switched off)."""
    cfg = tmp_path / "m.toml"
    cfg.write_text("[static]\npanel_min_thickness = 0.0\nmethod_name = 'no-min'\n")
    code, out, _ = run(capsys, ["check", "--t1", "0.19", "--t2", "0.26", "--config", str(cfg), "--json"])
    d = json.loads(out)
    assert code == 0 and "panel_min_thickness" not in d["safety_factors"] and d["method_name"] == "no-min"


def test_axle_load_default_comes_from_config(capsys, tmp_path):
    """Without --axle-load the method's [static.load] axle_load applies; --axle-load (tonnes) overrides it."""
    cfg = tmp_path / "a.toml"
    cfg.write_text("[static.load]\naxle_load = 25000.0\n")
    _, out, _ = run(capsys, ["check", "--t1", "0.19", "--t2", "0.26", "--config", str(cfg), "--json"])
    assert json.loads(out)["axle_load_kg"] == 25000.0
    _, out, _ = run(capsys, ["check", "--t1", "0.19", "--t2", "0.26", "--config", str(cfg), "--axle-load", "17",
                             "--json"])
    assert json.loads(out)["axle_load_kg"] == 17000.0
