"""CLI contract of `slabtrack study`, `slabtrack results` and the error paths of `slabtrack reproduce`.

Reference for values: docs/verification.md S5 (paper Eq. 1 at the Table 5 dimensions)."""

from __future__ import annotations

import csv
import json

import pytest

from slabtrack.cli import main

SWEEP = """
[study]
executor = "serial"

[[study.sweeps]]
name = "table5"
task = "co2"
combine = "zip"
parameters = { "design.panel_class" = ["C25/30", "C40/50", "C50/60"], "design.t1" = [0.19, 0.18, 0.18], "design.t2" = [0.26, 0.15, 0.09] }
"""


def _json(capsys):
    return json.loads(capsys.readouterr().out)


def test_study_then_results(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text(SWEEP)
    out = tmp_path / "out"
    assert main(["study", "--config", str(cfg), "--out", str(out), "--json"]) == 0
    first = _json(capsys)
    assert first["n_runs"] == 3 and first["n_computed"] == 3 and first["n_failed"] == 0
    assert main(["study", "--config", str(cfg), "--out", str(out), "--json"]) == 0
    again = _json(capsys)
    assert again["n_skipped"] == 3 and again["n_computed"] == 0

    table = tmp_path / "summary.csv"
    assert main(["results", str(out), "--csv", str(table), "--json"]) == 0
    rows = _json(capsys)
    assert len(rows) == 3
    got = sorted(round(r["co2_kg_per_m"], 1) for r in rows)
    assert got == [137.7, 147.2, 150.5]  # S5
    with table.open() as fh:
        read = list(csv.DictReader(fh))
    assert len(read) == 3 and {"name", "task", "design.t1", "co2_kg_per_m", "wall_time_s"} <= set(read[0])

    assert main(["results", str(out)]) == 0  # readable table
    assert "3 runs" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, needle",
    [
        (["results", "/nonexistent/folder"], "DIR"),
        (["study", "--config", "/nonexistent.toml", "--out", "x"], "config"),
    ],
)
def test_bad_input_one_line_exit_2(args, needle, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and needle in err and len(err.strip().splitlines()) == 1


def test_study_bad_sweep_value(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(SWEEP.replace("0.26, 0.15, 0.09", "0.26, -0.15, 0.09"))
    assert main(["study", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "study.sweeps.table5.design.t2" in err
    assert not (tmp_path / "o").exists()  # nothing written


def test_study_without_sweeps(tmp_path, capsys):
    cfg = tmp_path / "empty.toml"
    cfg.write_text("[study]\nexecutor = 'serial'\n")
    assert main(["study", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    assert "study.sweeps" in capsys.readouterr().err


def test_reproduce_unknown_config_key(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[study.quick]\nspeedz_kmh = [250.0]\n")
    assert main(["reproduce", "--config", str(cfg), "--out", str(tmp_path / "r"), "--quick"]) == 2
    assert "study.quick.speedz_kmh" in capsys.readouterr().err
