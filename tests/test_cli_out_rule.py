"""The ``--out`` rule of every command (docs/user_guide.md, "A results folder belongs to one run"): a
folder holding another run's results is refused with one ``error:`` line (exit 2) before any work and
with nothing changed on disk, unless ``--overwrite``, which moves the old folder aside whole (never a
deletion); the same command with the same inputs writes the folder again.

The reference of "nothing changed" and "moved aside whole" is the folder's own content: every file's
bytes and modification time recorded before the command, compared after it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from slabtrack.cli import main
from slabtrack.cli.out_rule import OUTPUT_RECORD, begin_output, read_output_record
from slabtrack.errors import reset_stages, stages_entered


def _snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """relative path → (bytes, mtime in ns) of every file under ``folder``."""
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _aside(out: Path) -> list[Path]:
    return sorted(p for p in out.parent.iterdir() if p.name.startswith(out.name + ".replaced-"))


def _error_lines(capsys) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.strip()]


#: The cheapest commands, each with two inputs that differ in one option (a few seconds in all).
CHEAP = {
    "feasibility-map": (["feasibility-map", "--points", "3"], ["feasibility-map", "--points", "4"]),
    "axle-load-study": (["axle-load-study", "--min-t", "17", "--max-t", "17"],
                        ["axle-load-study", "--min-t", "17", "--max-t", "18"]),
    "rc studies": (["rc", "studies", "--no-plots"], ["rc", "studies", "--no-plots", "--moment-kNm", "9"]),
    "export-vtk": (["export-vtk", "--element-size", "0.5"], ["export-vtk", "--element-size", "0.5", "--t1", "0.25"]),
}


@pytest.mark.parametrize("command", list(CHEAP))
def test_cheap_command_full_matrix(command, tmp_path, capsys):
    """Same inputs accepted; other inputs refused, nothing changed; --overwrite moves the old folder aside."""
    args_a, args_b = CHEAP[command]
    out = tmp_path / "out"
    assert main([*args_a, "--out", str(out)]) == 0
    record = read_output_record(out)
    assert record is not None and record["command"] == command
    capsys.readouterr()
    # the same command with the same inputs: a rerun into its own folder
    assert main([*args_a, "--out", str(out)]) == 0
    assert read_output_record(out) == record
    capsys.readouterr()
    before = _snapshot(out)
    # other inputs: refused, one line, nothing changed, nothing moved
    reset_stages()
    assert main([*args_b, "--out", str(out)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("error: --out:") and "--overwrite" in err[0]
    assert "with other inputs" in err[0]
    assert _snapshot(out) == before and _aside(out) == [] and stages_entered() == []
    # --overwrite: the old folder moved aside whole, the new run in a fresh folder
    assert main([*args_b, "--out", str(out), "--overwrite"]) == 0
    assert "moved to" in capsys.readouterr().err
    aside = _aside(out)
    assert len(aside) == 1 and _snapshot(aside[0]) == before
    new = read_output_record(out)
    assert new["command"] == command and new["inputs"] != record["inputs"]
    # and then B's inputs are this folder's: a rerun is accepted, A's are refused
    assert main([*args_b, "--out", str(out)]) == 0
    assert main([*args_a, "--out", str(out)]) == 2


#: Every command with an --out, with inputs valid up to the work (the refusal comes before any of it).
EVERY = [
    ["simulate", "--model", "2d"],
    ["contact-study", "--realisations", "2", "--classes", "A", "--speeds-kmh", "250", "--panel-states", "uncracked"],
    ["stress"],
    ["thickness-study"],
    ["design", "--quick"],
    ["receptance", "--regression"],
    ["export-vtk"],
    ["rc", "studies"],
    ["feasibility-map"],
    ["axle-load-study"],
]


@pytest.mark.parametrize("args", EVERY, ids=lambda a: " ".join(a[:2]) if a[0] == "rc" else a[0])
def test_every_command_refuses_another_runs_folder(args, tmp_path, capsys):
    """A folder recorded by another command is refused before the first expensive stage; nothing changed."""
    out = tmp_path / "out"
    out.mkdir()
    (out / OUTPUT_RECORD).write_text(json.dumps({"command": "other", "inputs": "0" * 16}))
    (out / "result.csv").write_text("a,b\n1,2\n")
    before = _snapshot(out)
    reset_stages()
    assert main([*args, "--out", str(out)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("error: --out:") and "`other`" in err[0]
    assert _snapshot(out) == before and _aside(out) == [] and stages_entered() == []


def test_study_folder_refused_by_a_command_and_moved_aside(tmp_path, capsys):
    """A study's folder (study.json with runs) is another run's results for every command."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "study.json").write_text(json.dumps({"runs": [{"name": "r1"}], "plans": ["p"]}))
    before = _snapshot(out)
    assert main(["feasibility-map", "--points", "3", "--out", str(out)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and "holds the 1 runs of a study" in err[0] and _snapshot(out) == before
    assert main(["feasibility-map", "--points", "3", "--out", str(out), "--overwrite"]) == 0
    assert _snapshot(_aside(out)[0]) == before and not (out / "study.json").exists()


def test_a_study_refuses_a_command_folder(tmp_path):
    """The study side of the same rule: a command's folder is not a study to resume or append to;
    --overwrite moves it aside once the work starts (here: the pending claim acted on by hand)."""
    from slabtrack.cli.common import claim_output_dir
    from slabtrack.errors import SlabtrackInputError

    out = tmp_path / "out"
    assert main(["feasibility-map", "--points", "3", "--out", str(out)]) == 0
    before = _snapshot(out)
    for kw in ({}, {"append": True}):
        with pytest.raises(SlabtrackInputError, match="feasibility-map"):
            claim_output_dir(out, plan="p", **kw)
    assert _snapshot(out) == before
    assert claim_output_dir(out, plan="p", overwrite=True) == "overwrite"
    assert _snapshot(out) == before  # nothing moved before the work starts
    begin_output()
    assert not out.exists() and _snapshot(_aside(out)[0]) == before


def test_folder_without_record(tmp_path, capsys):
    """Written before the record existed: this command's own files there are an earlier run of unknown
    inputs (refused); files no command writes are the user's and are left as they are."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["feasibility-map", "--points", "3", "--out", str(out)]) == 0
    assert (out / "notes.txt").read_text() == "mine"
    capsys.readouterr()
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    (legacy / "fig7_axle_load_study.csv").write_text("old")
    before = _snapshot(legacy)
    assert main(["axle-load-study", "--min-t", "17", "--max-t", "17", "--out", str(legacy)]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and "inputs are not recorded" in err[0] and _snapshot(legacy) == before


def test_bad_input_with_overwrite_moves_nothing(tmp_path, capsys):
    """--overwrite acts only once the input is accepted: a bad option still changes nothing."""
    out = tmp_path / "out"
    assert main(["feasibility-map", "--points", "3", "--out", str(out)]) == 0
    before = _snapshot(out)
    capsys.readouterr()
    assert main(["axle-load-study", "--min-t", "17", "--max-t", "16", "--out", str(out), "--overwrite"]) == 2
    assert len(_error_lines(capsys)) == 1
    assert _snapshot(out) == before and _aside(out) == []


def test_unreadable_record_is_another_run(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / OUTPUT_RECORD).write_text("{not json")
    assert main(["feasibility-map", "--points", "3", "--out", str(out)]) == 2
    assert "unreadable" in _error_lines(capsys)[0]


@pytest.fixture(scope="module")
def small_config(tmp_path_factory):
    """A short 2D track (24 seats), as tests/test_cli_simulate.py, so the modal basis is small."""
    d = tmp_path_factory.mktemp("out-rule")
    p = d / "small.toml"
    p.write_text("[track.layout]\nn_seats = 24\nshell_panels = 1\n"
                 f"[modal]\ncache_dir = \"{d / 'cache'}\"\n[simulation]\nmodel = \"2d\"\nrun_in = 3.0\n")
    return p


@pytest.mark.slow  # ≈ 30 s: one basis and three 2D passages
def test_simulate_representative(small_config, tmp_path, capsys):
    """One expensive command through the whole matrix: simulate --out (2D, small track)."""
    out = tmp_path / "run"
    args = ["simulate", "--config", str(small_config), "--track-class", "B", "--out", str(out), "--json"]
    assert main([*args, "--seed", "3"]) == 0
    first = _snapshot(out)
    assert "passage.nc" in first and read_output_record(out)["command"] == "simulate"
    assert main([*args, "--seed", "3"]) == 0  # same inputs: rewritten
    capsys.readouterr()
    before = _snapshot(out)
    reset_stages()
    assert main([*args, "--seed", "4"]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("error: --out:") and "`simulate` run with other inputs" in err[0]
    assert _snapshot(out) == before and stages_entered() == []
    assert main([*args, "--seed", "4", "--overwrite"]) == 0
    aside = _aside(out)
    assert len(aside) == 1 and _snapshot(aside[0]) == before
    assert (out / "passage.nc").exists()
