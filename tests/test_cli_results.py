"""``slabtrack results`` filters and parameter columns, and run names in one unit (km/h) with a study
stored by the previous release still resuming without recomputation.

References: the stored folder tests/data/store_head_names was written by the release before km/h in
run names (its run file is ``v__speed-69.4444__d793123796.nc``: simulation.speed = 69.444444444 m/s =
250 km/h, the definition 1 m/s = 3.6 km/h); the run key (the hash after the last ``__``) is pinned by
tests/test_stable_keys.py and must not move with the name.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from slabtrack.cli import main
from slabtrack.config import load_config
from slabtrack.study import expand_study

HEAD_STORE = Path(__file__).parent / "data" / "store_head_names"


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def co2_study(tmp_path_factory):
    """Four co2 runs (2 classes × 2 thicknesses): milliseconds each."""
    d = tmp_path_factory.mktemp("results")
    cfg = d / "s.toml"
    cfg.write_text('[[study.sweeps]]\nname = "co2"\ntask = "co2"\n'
                   'parameters = { "design.panel_class" = ["C25/30", "C40/50"], "design.t1" = [0.10, 0.19] }\n')
    assert main(["-q", "study", "--config", str(cfg), "--out", str(d / "out"), "--serial"]) == 0
    return d / "out"


def test_where_filters_list_json_and_csv(capsys, co2_study, tmp_path):
    code, out, _ = run(capsys, "results", str(co2_study), "--json")
    assert code == 0 and len(json.loads(out)) == 4
    code, out, _ = run(capsys, "results", str(co2_study), "--where", "design.t1=0.190", "--json")
    rows = json.loads(out)
    assert code == 0 and len(rows) == 2 and {r["design.t1"] for r in rows} == {0.19}
    csv = tmp_path / "s.csv"
    code, out, _ = run(capsys, "results", str(co2_study), "--where", "design.t1=0.19",
                       "--where", "design.panel_class=C40/50", "--csv", str(csv), "--json")
    assert code == 0 and [r["design.panel_class"] for r in json.loads(out)] == ["C40/50"]
    assert len(csv.read_text().strip().splitlines()) == 2  # header + the one run


def test_table_shows_parameter_columns(capsys, co2_study, monkeypatch):
    from slabtrack.cli.common import console

    monkeypatch.setattr(console, "width", 250)
    main(["results", str(co2_study)])
    out = capsys.readouterr().out
    assert "design.panel_class" in out and "design.t1" in out and "C40/50" in out


@pytest.mark.parametrize(("where", "message"), [("design.t1", "KEY=VALUE"), ("=0.19", "KEY=VALUE"),
                                                ("design.t9=0.19", "no run has the key 'design.t9'")])
def test_bad_where_one_line_exit_2(capsys, co2_study, where, message):
    code, out, err = run(capsys, "results", str(co2_study), "--where", where)
    assert code == 2 and out == "" and err.count("\n") == 1 and err.startswith("error: --where:") and message in err


def test_run_names_carry_km_h():
    cfg = load_config(HEAD_STORE / "sweep.toml")
    (r,) = expand_study(cfg)
    assert r.name == "v__speed-kmh-250__d793123796"
    assert r.legacy_name == "v__speed-69.4444__d793123796"


def test_speed_option_of_a_task_reads_in_km_h_too():
    """The report's passages take ``speed`` in m/s as an option: their names read km/h as well, and the
    hash (the run key) does not depend on the name."""
    from slabtrack.config import SlabtrackConfig
    from slabtrack.study import make_run

    r = make_run(SlabtrackConfig(), "contact", "slabtrack.report.dynamics:task_passage", {},
                 {"track_class": "C", "speed": 300 / 3.6, "seed": 1})
    assert "__speed-kmh-300__" in r.name and "__speed-83.3333__" in r.legacy_name
    assert r.name.rsplit("__", 1)[1] == r.legacy_name.rsplit("__", 1)[1] == r.key


def test_store_of_the_previous_release_resumes_without_recomputation(capsys, tmp_path):
    out = tmp_path / "store"
    shutil.copytree(HEAD_STORE, out)
    code, res, _ = run(capsys, "study", "--config", str(out / "sweep.toml"), "--out", str(out), "--serial", "--json")
    d = json.loads(res)
    assert code == 0 and d["n_computed"] == 0 and d["n_skipped"] == 1 and d["recomputed_corrupt"] == {}
    assert [p.name for p in (out / "runs").glob("*.nc")] == ["v__speed-kmh-250__d793123796.nc"]
    manifest = json.loads((out / "study.json").read_text())
    assert [r["name"] for r in manifest["runs"]] == ["v__speed-kmh-250__d793123796"]
    code, res, _ = run(capsys, "results", str(out), "--json")
    assert code == 0 and [r["name"] for r in json.loads(res)] == ["v__speed-kmh-250__d793123796"]
