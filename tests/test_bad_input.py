"""A corpus of bad inputs across every command and every config section.

The contract (README, docs/user_guide.md "Errors"): bad input gives exactly one line
``error: <field>: <message>`` on stderr, exit code 2 (3 for a failed numerical self-check), no
traceback, nothing written (the file system is unchanged), and the error raised before the first
expensive stage of work (no :func:`slabtrack.errors.enter_stage` mark: no track model built, no
study folder made).  The CLI runs in-process through
``slabtrack.cli.main`` (fast); a few cases run the console script in a subprocess for the traceback
check of a real process.

The config cases are generated from the schema itself (every numeric, boolean and choice field of
every section gets non-finite, wrong-type and out-of-range values), so a field added later is covered
without editing this file.
"""

from __future__ import annotations

import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from slabtrack.cli import main
from slabtrack.config import SlabtrackConfig
from slabtrack.errors import STAGE_LOG_ENV, reset_stages, stages_entered

# ----------------------------------------------------------------------------------- the harness


def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture
def sandbox(tmp_path, monkeypatch):
    """cwd = an empty folder; the modal cache inside it (so a cache write would show as a new file)."""
    work = tmp_path / "work"
    work.mkdir()
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("SLABTRACK_CACHE_DIR", str(work / "cache"))
    return work, inputs


def check_rejected(capsys, work: Path, argv: list[str], field: str | None = None, codes=(2,)) -> str:
    before = _tree(work.parent)
    reset_stages()
    code = main(argv)
    out, err = capsys.readouterr()
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert code in codes, (argv, code, err)
    assert len(errors) == 1, (argv, err)
    assert "Traceback" not in err and "Error:" not in err.replace("error:", ""), (argv, err)
    assert out == "", (argv, out)
    assert _tree(work.parent) == before, (argv, _tree(work.parent) - before)
    # the user's terms: never the validator's wording, never a cut-off dump of the input
    assert not any(w in errors[0] for w in ("Input should", "Value error", "validation error", "...")), errors[0]
    if code == 2:  # an input error comes before any work (a numerical check, exit 3, comes after it)
        assert stages_entered() == [], (argv, stages_entered(), errors[0])
    if field is not None:
        assert errors[0].startswith(f"error: {field}"), (argv, errors[0], field)
    return errors[0]


def _sub(argv: list[str], work: Path, inputs: Path) -> list[str]:
    return [a.replace("OUT", str(work / "out")).replace("IN/", str(inputs) + "/") for a in argv]


# ----------------------------------------------------------------------------------- CLI options
NONFINITE = ["nan", "inf", "-inf"]
NOT_A_NUMBER = ["abc", "1,5", ""]

#: command prefix → (float option, its bad values, expected field prefix)
FLOAT_OPTIONS: list[tuple[list[str], str, list[str], str | None]] = [
    (["check", "--t2", "0.26"], "--t1", NONFINITE + NOT_A_NUMBER + ["0", "-0.19"], "--t1"),
    (["check", "--t1", "0.19"], "--t2", NONFINITE + ["-0.1"], "--t2"),
    (["check"], "--w1", NONFINITE + ["0", "-2"], "--w1"),
    (["check"], "--w2", NONFINITE + ["0"], "--w2"),
    (["check"], "--axle-load", NONFINITE + ["0", "-1", "1e12", "1e-12"], "--axle-load"),
    (["optimise"], "--axle-load", NONFINITE + ["1e9", "-17"], "--axle-load"),
    (["feasibility-map", "--out", "OUT"], "--axle-load", NONFINITE + ["0", "1e6"], "--axle-load"),
    (["axle-load-study", "--out", "OUT"], "--min", NONFINITE + ["0", "-5"], "--min"),
    (["axle-load-study", "--out", "OUT"], "--max", NONFINITE + ["0", "1e9"], "--max"),
    (["axle-load-study", "--out", "OUT"], "--step", NONFINITE + ["0", "-1", "1e-9"], "--step"),
    (["rc", "stiffness"], "--t1", NONFINITE + ["0", "-1"], "--t1"),
    (["rc", "stiffness"], "--cover", NONFINITE + ["-0.02", "1"], "--cover"),
    (["rc", "stiffness"], "--bar-diameter", NONFINITE + ["0", "1"], "--bar-diameter"),
    (["rc", "stiffness"], "--spacing", NONFINITE + ["0", "5"], "--spacing"),
    (["rc", "check"], "--moment", NONFINITE + ["1e15", "-1e15"], "--moment"),
    (["rc", "min-steel"], "--moment", NONFINITE + ["1e15"], "--moment"),
    (["rc", "studies", "--out", "OUT"], "--moment", NONFINITE + ["1e15"], "--moment"),
    (["rc", "equivalent"], "--t1", NONFINITE + ["0"], "--t1"),
    (["modes"], "--fmax", NONFINITE + ["0", "-5"], None),
    (["modes"], "--element-size", NONFINITE + ["0", "-0.1", "100"], "--element-size"),
    (["modes"], "--t1", NONFINITE + ["0", "1e-300"], "--t1"),
    (["receptance", "--out", "OUT"], "--f-max", NONFINITE + ["5"], "--f-max"),
    (["receptance", "--out", "OUT"], "--f-min", NONFINITE + ["0", "-1"], "--f-min"),
    (["receptance", "--out", "OUT"], "--fmax", NONFINITE, "--fmax"),
    (["receptance", "--out", "OUT"], "--x", NONFINITE + ["-1000"], "--x"),
    (["receptance", "--out", "OUT"], "--x-force", NONFINITE, "--x-force"),
    (["simulate", "--model", "2d"], "--speed", NONFINITE + ["0", "-10", "2000"], "--speed"),
    (["simulate", "--model", "2d"], "--time-step", NONFINITE + ["0", "-1e-5", "1e-3"], "--time-step"),
    (["simulate", "--model", "2d"], "--t1", NONFINITE + ["0", "1e-300"], "--t1"),
    (["simulate", "--model", "2d"], "--t2", NONFINITE + ["-1"], "--t2"),
    (["stress"], "--speed", NONFINITE + ["0", "-5", "2000"], "--speed"),
    (["stress"], "--t1", NONFINITE, "--t1"),
    (["stress"], "--element-size", NONFINITE + ["0"], "--element-size"),
    (["thickness-study"], "--element-size", NONFINITE + ["-1", "0"], "--element-size"),
    (["export-vtk", "--out", "OUT"], "--element-size", NONFINITE + ["0", "-1"], "--element-size"),
    (["export-vtk", "--out", "OUT"], "--t1", NONFINITE + ["0"], "--t1"),
]

OTHER_OPTIONS: list[tuple[list[str], str | None]] = [
    # integers, choices, lists
    (["simulate", "--seed", "-1"], "--seed"),
    (["simulate", "--seed", "1.5"], "--seed"),
    (["simulate", "--seed", "99999999999"], "--seed"),
    (["simulate", "--track-class", "F"], "--track-class"),
    (["simulate", "--track-class", ""], "--track-class"),
    (["simulate", "--model", "4d"], "--model"),
    (["simulate", "--panel-state", "broken"], "--panel-state"),
    (["simulate", "--panel-class", "C99/99"], "--panel-class"),
    (["contact-study", "--out", "OUT", "--realisations", "1"], "--realisations"),
    (["contact-study", "--out", "OUT", "--realisations", "1000000"], "--realisations"),
    (["contact-study", "--out", "OUT", "--realisations", "x"], "--realisations"),
    (["contact-study", "--out", "OUT", "--speeds", "fast"], "--speeds"),
    (["contact-study", "--out", "OUT", "--speeds", "nan"], "--speeds"),
    (["contact-study", "--out", "OUT", "--speeds", "inf"], "--speeds"),
    (["contact-study", "--out", "OUT", "--speeds", "-250"], "--speeds"),
    (["contact-study", "--out", "OUT", "--speeds", ","], "--speeds"),
    (["contact-study", "--out", "OUT", "--speeds", "250,250"], "--speeds"),
    (["contact-study", "--out", "OUT", "--classes", "XYZ"], "--classes"),  # the option as typed
    (["contact-study", "--out", "OUT", "--classes", ","], "--classes"),
    (["contact-study", "--out", "OUT", "--panel-states", "broken"], "--panel-state"),
    (["contact-study", "--out", "OUT", "--panel-states", ","], "--panel-states"),
    (["contact-study", "--out", "OUT", "--seed", "-3"], "--seed"),
    (["contact-study", "--out", "OUT", "--model", "1d"], "--model"),
    (["contact-study"], "--out"),
    (["stress", "--track-class", "Z"], "--track-class"),
    (["stress", "--seed", "-1"], "--seed"),
    (["stress", "--panel-state", "x"], "--panel-state"),
    (["stress", "--panel-class", "C99/999"], "--panel-class"),
    (["modes", "--model", "4d"], "--model"),
    (["modes", "--panel-class", "C99/99"], "--panel-class"),
    (["modes", "--regression", "--model", "3d"], "--regression"),
    (["modes", "--regression", "--element-size", "0.05"], "--regression"),
    (["modes", "--regression", "--t1", "0.2"], "--regression"),
    (["receptance", "--out", "OUT", "--regression", "--model", "3d"], "--regression"),
    (["receptance", "--out", "OUT", "--regression", "--element-size", "0.1"], "--regression"),
    (["receptance", "--out", "OUT", "--n-freq", "1"], "--n-freq"),
    (["receptance", "--out", "OUT", "--n-freq", "100000000"], "--n-freq"),
    (["receptance", "--out", "OUT", "--model", "x"], "--model"),
    (["receptance"], "--out"),
    (["export-vtk", "--out", "OUT", "--modes", "0"], "--modes"),
    (["export-vtk", "--out", "OUT", "--modes", "a,b"], "--modes"),
    (["export-vtk", "--out", "OUT", "--modes", "1000"], "--modes"),
    (["export-vtk", "--out", "OUT", "--panel-class", "C1/2"], "--panel-class"),
    (["export-vtk"], "--out"),
    (["check", "--single-layer", "--t2", "0.2"], "--single-layer"),
    (["check", "--panel-class", "C99/99"], "--panel-class"),
    (["check", "--t1", "0.19", "--t1", "0.2"], "--t1"),
    (["check", "--nonsense"], None),
    (["feasibility-map", "--out", "OUT", "--points", "1"], "--points"),
    (["feasibility-map", "--out", "OUT", "--points", "100000"], "--points"),
    (["feasibility-map"], "--out"),
    (["axle-load-study", "--out", "OUT", "--min", "20", "--max", "15"], "--max"),
    (["axle-load-study"], "--out"),
    (["rc", "check", "--restraint", "half"], "--restraint"),
    (["rc", "check", "--term", "medium"], "--term"),
    (["rc", "check", "--state", "III"], "--state"),
    (["rc", "check", "--panel-class", "C99/1"], "--panel-class"),
    (["rc", "check", "--spacing", "0.015"], "--spacing"),
    (["rc", "stiffness", "--t1", "0.19", "--cover", "0.1"], "--cover"),
    (["rc", "min-steel", "--restraint", "x"], "--restraint"),
    (["rc", "nosuch"], None),
    (["nosuch"], None),
    (["study", "--out", "OUT"], "--config"),
    (["study", "--config", "IN/sweep.toml", "--config", "IN/sweep.toml", "--out", "OUT"], "--config"),
    (["study", "--config", "IN/sweep.toml", "--out", "OUT", "--serial", "--scheduler", "tcp://127.0.0.1:1"], "--serial"),
    (["study", "--config", "IN/sweep.toml", "--out", "OUT", "--scheduler", "not a url"], "--scheduler"),
    (["study", "--config", "IN/sweep.toml", "--out", "OUT", "--scheduler", "tcp://host:99999"], "--scheduler"),
    (["study", "--config", "IN/plugin.toml", "--out", "OUT"], "study.sweeps.p.task"),
    (["study", "--config", "IN/system.toml", "--out", "OUT"], "study.sweeps.s.task"),
    (["study", "--config", "IN/own_function.toml", "--out", "OUT"], "study.sweeps.o.task"),
    (["study", "--config", "IN/huge.toml", "--out", "OUT"], "study.sweeps"),
    (["study", "--config", "IN/nosweep.toml", "--out", "OUT"], "study.sweeps"),
    (["study", "--config", "IN/badvalue.toml", "--out", "OUT"], "study.sweeps.b.design.t1"),
    (["study", "--config", "IN/nanoption.toml", "--out", "OUT"], "study.sweeps.0.options"),
    (["study", "--config", "IN/sweep.toml", "--out", "/proc/slabtrack-x"], "--out"),
    (["study", "--config", "IN/sweep.toml", "--out", "IN/sweep.toml"], "--out"),
    (["study", "--config", "IN/sweep.toml", "--out", "IN/sweep.toml/sub"], "--out"),
    (["reproduce"], "--out"),
    (["reproduce", "--out", "/proc/slabtrack-x", "--quick"], "--out"),
    (["reproduce", "--out", "IN/sweep.toml", "--quick"], "--out"),
    (["reproduce", "--out", "OUT", "--serial", "--scheduler", "tcp://127.0.0.1:1"], "--serial"),
    (["reproduce", "--out", "OUT", "--scheduler", "::::"], "--scheduler"),
    (["results", "/nonexistent/folder"], "DIR"),
    (["results"], "DIR"),
    (["results", "IN/", "--csv", "IN/"], "--csv"),
    (["results", "IN/", "--csv", "/proc/slabtrack-x/s.csv"], "--csv"),
    (["results", "IN/", "--csv", "IN/sweep.toml/s.csv"], "--csv"),
    (["feasibility-map", "--out", "/proc/slabtrack-x"], "--out"),
    (["feasibility-map", "--out", "IN/sweep.toml"], "--out"),
    (["axle-load-study", "--out", "IN/sweep.toml/x"], "--out"),
    (["rc", "studies", "--out", "/proc/slabtrack-x"], "--out"),
    (["rc", "studies", "--out", "IN/sweep.toml"], "--out"),
    (["export-vtk", "--out", "/proc/slabtrack-x", "--element-size", "0.5"], "--out"),
    (["receptance", "--out", "/proc/slabtrack-x", "--regression"], "--out"),
    (["receptance", "--out", "IN/sweep.toml", "--regression"], "--out"),
    (["simulate", "--model", "2d", "--out", "/proc/slabtrack-x"], "--out"),
    (["simulate", "--model", "2d", "--out", "IN/sweep.toml"], "--out"),
    (["contact-study", "--out", "/proc/slabtrack-x"], "--out"),
    (["stress", "--out", "/proc/slabtrack-x"], "--out"),
    (["thickness-study", "--out", "IN/sweep.toml"], "--out"),
    (["simulate", "--model", "2d", "--config", "IN/cache_is_file.toml"], "modal.cache_dir"),
    (["modes", "--regression", "--config", "IN/cache_is_file.toml"], "modal.cache_dir"),
    # cross-field rules and plan checks, each found before any track model is built or folder made
    (["check", "--config", "IN/class_sd_z.toml"], "irregularity.class_sd.Z"),
    (["simulate", "--model", "2d", "--config", "IN/class_sd_z.toml"], "irregularity.class_sd.Z"),
    (["simulate", "--model", "2d", "--config", "IN/class_sd_no_c.toml"], "irregularity.class_sd"),
    (["simulate", "--model", "2d", "--config", "IN/class_sd_no_c.toml", "--track-class", "B"], "irregularity.class_sd"),
    (["simulate", "--model", "2d", "--config", "IN/wavelengths.toml"], "irregularity.wavelength_min"),
    (["stress", "--config", "IN/wavelengths.toml"], "irregularity.wavelength_min"),
    (["simulate", "--model", "2d", "--config", "IN/cache_entry_dir.toml"], "modal.cache_dir"),
    (["modes", "--regression", "--config", "IN/cache_entry_dir.toml"], "modal.cache_dir"),
    (["study", "--config", "IN/bogus_option.toml", "--out", "OUT"], "study.sweeps.a.options.bogus"),
    (["study", "--config", "IN/bad_panel_state.toml", "--out", "OUT"], "study.sweeps.a.options.panel_state"),
    (["study", "--config", "IN/unknown_concrete.toml", "--out", "OUT"], "study.sweeps.a.design.panel_class"),
    (["study", "--config", "IN/study_class_sd.toml", "--out", "OUT"], "study.sweeps.a.irregularity.class_sd"),
    (["study", "--config", "IN/study_time_step.toml", "--out", "OUT"], "study.sweeps.a.simulation.time_step"),
    (["study", "--config", "IN/class_sd_z.toml", "--out", "OUT"], "irregularity.class_sd.Z"),
    (["study", "--config", "IN/study_receiver.toml", "--out", "OUT"], "study.sweeps.a.output.receivers.0.x"),
    (["contact-study", "--out", "OUT", "--model", "2d", "--config", "IN/class_sd_c.toml", "--classes", "A,C"], "--classes"),
    (["reproduce", "--out", "OUT", "--quick", "--config", "IN/class_sd_c.toml"], "study.quick.track_classes"),
    # a folder holding another study's runs: refused before anything is written
    (["study", "--config", "IN/sweep.toml", "--out", "IN/done_study"], "--out"),
    (["reproduce", "--out", "IN/done_study", "--quick", "--overwrite", "--append"], "--overwrite"),
    (["simulate", "--model", "2d", "--out", "IN/done_study"], "--out"),
    (["receptance", "--out", "IN/done_study", "--regression"], "--out"),
]

CLI_CASES = [(prefix + [flag, v], field) for prefix, flag, values, field in FLOAT_OPTIONS for v in values]
CLI_CASES += OTHER_OPTIONS


def _write_inputs(inputs: Path) -> None:
    sweep = "[[study.sweeps]]\nname = 'a'\ntask = 'co2'\nparameters = { 'design.t1' = [0.18, 0.19] }\n"
    (inputs / "sweep.toml").write_text(sweep)
    (inputs / "plugin.toml").write_text("[[study.sweeps]]\nname = 'p'\ntask = 'json:dumps'\n")
    (inputs / "system.toml").write_text("[[study.sweeps]]\nname = 's'\ntask = 'os:system'\n"
                                        "options = { command = 'touch pwned' }\n")
    (inputs / "own_function.toml").write_text("[[study.sweeps]]\nname = 'o'\ntask = 'slabtrack.config:load_config'\n")
    (inputs / "huge.toml").write_text("[[study.sweeps]]\nname = 'h'\ntask = 'co2'\nparameters = { 'design.t1' = ["
                                      + ", ".join(f"{0.1 + i * 1e-5:.5f}" for i in range(60)) + "], "
                                      "'design.t2' = [" + ", ".join(f"{0.1 + i * 1e-4:.4f}" for i in range(100)) + "] }\n")
    (inputs / "nosweep.toml").write_text("[study]\nexecutor = 'serial'\n")
    (inputs / "badvalue.toml").write_text("[[study.sweeps]]\nname = 'b'\ntask = 'co2'\nparameters = { 'design.t1' = [0.18, inf] }\n")
    (inputs / "nanoption.toml").write_text("[[study.sweeps]]\nname = 'n'\ntask = 'co2'\noptions = { x = nan }\n")
    (inputs / "cache_is_file.toml").write_text(f"[modal]\ncache_dir = '{inputs / 'sweep.toml'}'\n")
    (inputs / "cache" / "modal-0123456789abcdef.npz").mkdir(parents=True, exist_ok=True)
    (inputs / "done_study").mkdir(exist_ok=True)
    (inputs / "done_study" / "study.json").write_text(
        '{"status": "complete", "plans": ["0000000000000000"], "runs": [{"name": "x__0123456789"}]}')
    (inputs / "cache_entry_dir.toml").write_text(f"[modal]\ncache_dir = '{inputs / 'cache'}'\n")
    (inputs / "class_sd_z.toml").write_text("[irregularity]\nclass_sd = { Z = 0.001 }\n" + sweep)
    (inputs / "class_sd_c.toml").write_text("[irregularity]\nclass_sd = { C = 0.001 }\n")
    (inputs / "class_sd_no_c.toml").write_text("[irregularity]\nclass_sd = { A = 0.001 }\n")
    (inputs / "wavelengths.toml").write_text("[irregularity]\nwavelength_min = 30.0\nwavelength_max = 25.0\n")
    one = "[[study.sweeps]]\nname = 'a'\ntask = '{task}'\nparameters = {{ {params} }}\n{extra}"
    (inputs / "bogus_option.toml").write_text(one.format(task="co2", params="'design.t1' = [0.18, 0.19]",
                                                         extra="options = { bogus = 1 }\n"))
    (inputs / "bad_panel_state.toml").write_text(one.format(task="simulate", params="'design.t1' = [0.18]",
                                                            extra="options = { panel_state = 'broken' }\n"))
    (inputs / "unknown_concrete.toml").write_text(one.format(task="co2", params="'design.panel_class' = ['C25/30', 'C99/99']",
                                                             extra=""))
    (inputs / "study_class_sd.toml").write_text("[irregularity]\nclass_sd = { C = 0.001 }\n" + one.format(
        task="simulate", params="'irregularity.track_class' = ['C', 'D']", extra=""))
    (inputs / "study_receiver.toml").write_text(_SMALL_2D + "[[output.receivers]]\nx = 500.0\n" + one.format(
        task="simulate", params="'simulation.seed' = [1, 2]", extra=""))
    (inputs / "study_time_step.toml").write_text(one.format(task="simulate", params="'simulation.time_step' = [2e-5, 1e-3]",
                                                            extra=""))


@pytest.mark.parametrize("argv, field", CLI_CASES, ids=[" ".join(a) for a, _ in CLI_CASES])
def test_bad_cli_option(capsys, sandbox, argv, field):
    work, inputs = sandbox
    _write_inputs(inputs)
    line = check_rejected(capsys, work, _sub(argv, work, inputs), field)
    assert not (work / "pwned").exists() and "pwned" not in line


# ----------------------------------------------------------------------------- config files
def _unwrap(annotation: typing.Any) -> typing.Any:
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, __import__("types").UnionType) and len(args) == 1:
        return args[0]
    return annotation


def _toml(value: typing.Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, float):
        return {float("inf"): "inf", float("-inf"): "-inf"}.get(value, "nan" if value != value else repr(value))
    return repr(value)


def _bad_values(field: typing.Any, field_name: str) -> list[str]:
    """TOML texts that must be rejected for this field (non-finite, wrong type, out of range)."""
    ann = _unwrap(field.annotation)
    bounds = {type(m).__name__: m for m in field.metadata}
    out: list[str] = []
    # one non-finite and one wrong-type value per field, in rotation (all kinds over the schema)
    k = sum(map(ord, field_name))
    if ann is float:
        out += [["nan", "inf", "-inf"][k % 3], ["'1.0'", "true", "[1.0]"][k % 3]]
    elif ann is int:
        out += [["1.5", "nan"][k % 2], ["'3'", "true"][k % 2]]
    elif ann is bool:
        out += ["'yes'", "2", "1.5"]
    elif typing.get_origin(ann) is typing.Literal:
        out += ["'no-such-choice'", "7"]
    else:
        return []
    if ann in (float, int):
        if "Gt" in bounds:
            out.append(_toml(bounds["Gt"].gt if ann is int else float(bounds["Gt"].gt)))
        if "Ge" in bounds:
            out.append(_toml(bounds["Ge"].ge - 1 if ann is int else float(bounds["Ge"].ge) - abs(bounds["Ge"].ge) - 1.0))
        if "Le" in bounds:
            out.append(_toml(bounds["Le"].le + 1 if ann is int else float(bounds["Le"].le) * 10 + 1.0))
        if "Lt" in bounds:
            out.append(_toml(bounds["Lt"].lt if ann is int else float(bounds["Lt"].lt)))
    return out


def _schema_cases() -> list[tuple[str, str, str]]:
    """(section path, key, bad TOML value) for every scalar field of every config section."""
    cases: list[tuple[str, str, str]] = []

    def walk(model: type[BaseModel], path: str) -> None:
        for name, field in model.model_fields.items():
            ann = _unwrap(field.annotation)
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                walk(ann, f"{path}.{name}")
                continue
            for v in _bad_values(field, f"{path}.{name}"):
                cases.append((path, name, v))

    for name, field in SlabtrackConfig.model_fields.items():
        walk(field.annotation, name)
    return cases


SCHEMA_CASES = _schema_cases()
#: Commands the config corpus is spread over (each loads the config before any work).
CONFIG_COMMANDS = [["check"], ["optimise"], ["rc", "stiffness"], ["rc", "equivalent"], ["modes"],
                   ["simulate", "--model", "2d"], ["stress"], ["thickness-study"], ["export-vtk", "--out", "OUT"],
                   ["feasibility-map", "--out", "OUT"], ["receptance", "--out", "OUT"],
                   ["contact-study", "--out", "OUT"], ["study", "--out", "OUT"], ["reproduce", "--out", "OUT"]]


@pytest.mark.parametrize("i", range(len(SCHEMA_CASES)),
                         ids=[f"{s}.{k}={v}" for s, k, v in SCHEMA_CASES])
def test_bad_config_value(capsys, sandbox, i):
    work, inputs = sandbox
    section, key, value = SCHEMA_CASES[i]
    cfg = inputs / "bad.toml"
    cfg.write_text(f"[{section}]\n{key} = {value}\n", encoding="utf-8")
    cmd = CONFIG_COMMANDS[i % len(CONFIG_COMMANDS)]
    if key == "model":  # the command's own --model would replace the bad value
        cmd = [c for c in cmd if c not in ("--model", "2d")]
    check_rejected(capsys, work, _sub(cmd, work, inputs) + ["--config", str(cfg)], f"{section}.{key}")


# ------------------------------------------------------------------------- malformed config files
def _deep(n: int) -> bytes:
    return b"x = " + b"[" * n + b"]" * n + b"\n"


FILE_CASES: list[tuple[str, bytes | None]] = [
    ("random bytes", bytes(range(256)) * 4),
    ("invalid utf-8", b"[design]\nt1 = 0.19 # \xff\xfe\n"),
    ("latin-1 text", "[design]\npanel_class = 'C25/30' # Beton für\n".encode("latin-1")),
    ("utf-16", "[design]\nt1 = 0.19\n".encode("utf-16")),
    ("nul bytes", b"[design]\x00\nt1 = 0.19\n"),
    ("deep arrays", _deep(5000)),
    ("deep tables", b"x = " + b"{a = " * 40 + b"1" + b"}" * 40 + b"\n"),
    ("deep 33", _deep(33)),
    ("malformed", b"[design\nt1 = 0.19\n"),
    ("duplicate key", b"[design]\nt1 = 0.19\nt1 = 0.2\n"),
    ("duplicate table", b"[design]\nt1 = 0.19\n[design]\nt2 = 0.2\n"),
    ("unknown section", b"[nosuch]\nx = 1\n"),
    ("unknown key", b"[design]\nthickness = 0.2\n"),
    ("wrong table type", b"design = 3\n"),
    ("array of tables", b"[[design]]\nt1 = 0.2\n"),
    ("bom then garbage", b"\xef\xbb\xbf[design\n"),
    ("bom then bad value", b"\xef\xbb\xbf[design]\nt1 = nan\n"),
    ("too large", None),
]


@pytest.mark.parametrize("name, content", FILE_CASES, ids=[n for n, _ in FILE_CASES])
@pytest.mark.parametrize("cmd", [["check"], ["study", "--out", "OUT"]])
def test_bad_config_file(capsys, sandbox, name, content, cmd):
    work, inputs = sandbox
    p = inputs / "bad.toml"
    if content is None:  # a file over the size limit: rejected from its size, without reading it
        with open(p, "wb") as fh:
            fh.truncate(11 * 2**20)
    else:
        p.write_bytes(content)
    line = check_rejected(capsys, work, _sub(cmd, work, inputs) + ["--config", str(p)])
    assert len(line) < 400


@pytest.mark.parametrize("target", ["/dev/null", "FOLDER", "/nonexistent/x.toml", "", "MISSING"])
@pytest.mark.parametrize("cmd", [["check"], ["rc", "stiffness"], ["study", "--out", "OUT"]])
def test_config_that_is_not_a_file(capsys, sandbox, target, cmd):
    work, inputs = sandbox
    path = {"FOLDER": str(inputs), "MISSING": str(inputs / "missing.toml")}.get(target, target)
    line = check_rejected(capsys, work, _sub(cmd, work, inputs) + ["--config", path], "config")
    assert "file not found" not in line or not Path(path).exists()


def test_bom_config_is_accepted(capsys, sandbox):
    """A UTF-8 byte-order mark (Windows editors write one) is not an error."""
    work, inputs = sandbox
    p = inputs / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf[design]\nt1 = 0.19\nt2 = 0.26\n")
    assert main(["check", "--config", str(p), "--json"]) == 0


def test_unusual_value_warns_once_and_quiet_silences(capsys, sandbox):
    """A value outside a field's typical range: one warning line naming it, then the result; --quiet
    silences it (docs/config_reference.md lists the ranges)."""
    work, inputs = sandbox
    p = inputs / "w.toml"
    p.write_text("[design]\nt1 = 0.7\n")
    assert main(["rc", "stiffness", "--config", str(p), "--json"]) == 0
    err = capsys.readouterr().err
    assert [ln for ln in err.splitlines() if ln.startswith("warning:")] == [
        ln for ln in err.splitlines() if "design.t1" in ln] and err.count("warning: design.t1") == 1
    assert main(["--quiet", "rc", "stiffness", "--config", str(p), "--json"]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(["rc", "stiffness", "--config", str(p), "--json", "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


# ------------------------------------------------------------- hard limits, texts, messages
#: (config text, command, expected start of the error line, a piece the message must hold)
MESSAGE_CASES = [
    ("[design]\nt2 = 5.0\n", ["check"], "error: design.t2: must be ≤ 1 m, got 5 m", "≤ 1 m"),
    ("[design]\nt1 = 1.5\n", ["rc", "stiffness"], "error: design.t1: must be ≤ 1 m", "got 1.5 m"),
    ("[static.load]\ng = 1e-300\n", ["check"], "error: static.load.g: must be ≥ 9.7", "got 1e-300"),
    ("[static.load]\ng = 98.1\n", ["optimise"], "error: static.load.g: must be ≤ 10", "got 98.1"),
    ("[vehicle]\ngravity = 1.0\n", ["simulate", "--model", "2d"], "error: vehicle.gravity: must be ≥ 9.7", "m/s²"),
    ("[simulation]\nspeed = 0.0\n", ["simulate", "--model", "2d"], "error: simulation.speed: must be > 0", "m/s"),
    ("[design]\nt11 = 0.2\n", ["check"], "error: design.t11: unknown key", "did you mean 't1'?"),
    ("[track.pad]\nstifness = 1e6\n", ["modes"], "error: track.pad.stifness: unknown key", "'stiffness'"),
    ("[desgin]\nt1 = 0.2\n", ["check"], "error: desgin: unknown key", "'design'"),
    ("[[study.sweeps]]\nname = 'a'\ntask = 'co2'\nparametrs = {}\n", ["study", "--out", "OUT"],
     "error: study.sweeps.0.parametrs: unknown key", "'parameters'"),
    ("[simulation]\nmodel = '4d'\n", ["simulate"], "error: simulation.model: must be one of", "got '4d'"),
    # --model of contact-study is not simulation.model: the file's value keeps its dotted name
    ("[simulation]\nmodel = '4d'\n", ["contact-study", "--out", "OUT", "--model", "2d"], "error: simulation.model:",
     "got '4d'"),
    ("[design]\npanel_class = 3\n", ["check"], "error: design.panel_class: must be a string", "got 3"),
    ("[study]\noutput_dir = \"a\\u0000b\"\n", ["study", "--out", "OUT"], "error: study.output_dir:", "U+0000"),
    ("[study.report]\ntitle = \"x\\u001b[31m\"\n", ["reproduce", "--out", "OUT"], "error: study.report.title:",
     "control characters"),
    ("[[study.sweeps]]\nname = 'a'\ntask = 'co2'\nparameters = { 'design.panel_class' = [\"C25/30\\n\"] }\n",
     ["study", "--out", "OUT"], "error: study.sweeps.0.parameters.design.panel_class.0:", "U+000A"),
    ("[[study.sweeps]]\nname = 'a'\ntask = 'co2'\ncombine = 'zip'\nparameters = { 'design.t1' = [0.18, 0.19], "
     "'design.t2' = [0.2] }\n", ["study", "--out", "OUT"], "error: study.sweeps.0:", "design.t1: 2, design.t2: 1"),
]


@pytest.mark.parametrize("text, cmd, start, piece", MESSAGE_CASES, ids=[c[2][7:50] for c in MESSAGE_CASES])
def test_message_names_the_field_and_the_limit(capsys, sandbox, text, cmd, start, piece):
    """Hard limits bound what is physically possible (a roadbed of at most 1 m, g within 9.7–10 m/s²,
    speeds above 0); an unknown key names the closest known one; a text refuses control characters;
    the message says what was expected and what was got, with the unit."""
    work, inputs = sandbox
    cfg = inputs / "m.toml"
    cfg.write_text(text, encoding="utf-8")
    line = check_rejected(capsys, work, _sub(cmd, work, inputs) + ["--config", str(cfg)])
    assert line.startswith(start) and piece in line, line


#: (command line, expected error start): an option is named as typed, whichever check finds it.
OPTION_NAME_CASES = [
    (["check", "--t1", "5.5"], "error: --t1: must be ≤ 1 m, got 5.5 m"),
    (["check", "--t1", "0"], "error: --t1:"),
    (["thickness-study", "--element-size", "0"], "error: --element-size:"),
    (["rc", "stiffness", "--cover", "1"], "error: --cover:"),
    (["simulate", "--model", "2d", "--panel-class", "C99/99"], "error: --panel-class:"),
]


@pytest.mark.parametrize("argv, start", OPTION_NAME_CASES, ids=[" ".join(a) for a, _ in OPTION_NAME_CASES])
def test_option_named_as_typed(capsys, sandbox, argv, start):
    work, _ = sandbox
    assert check_rejected(capsys, work, argv).startswith(start)


def test_config_value_named_by_its_path_when_no_option_set_it(capsys, sandbox):
    """The same field set in a config file is named by its dotted path (the option was not typed)."""
    work, inputs = sandbox
    cfg = inputs / "t.toml"
    cfg.write_text("[design]\nt1 = 5.5\n")
    assert check_rejected(capsys, work, ["check", "--config", str(cfg)]).startswith("error: design.t1: must be ≤ 1 m")


# --------------------------------------------------------------------------------- receivers
_SMALL_2D = "[track.layout]\nn_seats = 24\nshell_panels = 1\n[simulation]\nmodel = '2d'\n"
_TINY_3D = ("[track.layout]\nn_seats = 12\nseats_per_panel = 4\nshell_panels = 1\n"
            "[track.mesh]\nelement_size = 1.3\nrail_elements_per_bay = 1\n[simulation]\nmodel = '3d'\n")
#: (config text, expected field): a receiver off the track, off the shell zone or the panel width, an
#: unknown or unavailable quantity, the earlier spelling — each found before any modal work.
RECEIVER_CASES = [
    (_SMALL_2D + "[[output.receivers]]\nx = 500.0\n", "output.receivers.0.x"),
    (_SMALL_2D + "[[output.receivers]]\nx = -3.0\nquantities = ['panel_moment_x']\n", "output.receivers.0.x"),
    (_SMALL_2D + "[[output.receivers]]\nx = 5.0\nquantities = ['panel_moment_y']\n", "output.receivers.0.quantities"),
    (_SMALL_2D + "[[output.receivers]]\nx = 5.0\nquantities = ['stress']\n", "output.receivers.0.quantities.0"),
    (_SMALL_2D + "[[output.receivers]]\nx = 5.0\nquantities = []\n", "output.receivers.0.quantities"),
    (_SMALL_2D + "[[output.receivers]]\nx = 5.0\nsensor = 'a'\n", "output.receivers.0.sensor"),
    (_SMALL_2D + "[[output.receivers]]\nx = 5.0\nname = 'a'\n[[output.receivers]]\nx = 6.0\nname = 'a'\n",
     "output.receivers"),
    (_SMALL_2D + "[[simulation.receivers]]\nx = 5.0\n", "simulation.receivers"),
    (_TINY_3D + "[[output.receivers]]\nx = 3.9\ny = 1.45\nquantities = ['panel_moment_x']\n", "output.receivers.0.y"),
    (_TINY_3D + "[[output.receivers]]\nx = 1.0\ny = 0.75\nquantities = ['roadbed_displacement']\n",
     "output.receivers.0.x"),
    (_TINY_3D + "[[output.receivers]]\nx = 3.9\ny = 12.0\n", "output.receivers.0.y"),
    (_TINY_3D + "[[output.receivers]]\nx = 3.9\ny = 0.0\n", "output.receivers.0.y"),
]


@pytest.mark.parametrize("text, field", RECEIVER_CASES, ids=[f for _, f in RECEIVER_CASES])
def test_bad_receiver(capsys, sandbox, text, field):
    """``[[output.receivers]]``: one error line naming the receiver's field, exit 2, nothing written."""
    work, inputs = sandbox
    cfg = inputs / "rec.toml"
    cfg.write_text(text, encoding="utf-8")
    check_rejected(capsys, work, ["simulate", "--config", str(cfg), "--json"], field)


def test_json_output_is_valid_json_even_for_non_finite_results(capsys):
    """emit_json: NaN/inf never reach stdout (JSON has no such literals); a null with a reason instead."""
    import json

    from slabtrack.cli.common import emit_json
    from slabtrack.errors import NumericalCheckError

    emit_json({"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": -float("inf")}, "e": 1.5})
    out = capsys.readouterr().out
    d = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert d["a"] is None and d["a_reason"].startswith("not finite") and d["b"] == [1.0, None]
    assert d["c"]["d"] is None and d["e"] == 1.5
    with pytest.raises(NumericalCheckError):
        emit_json(float("nan"))


def test_corpus_size():
    """The corpus covers at least 300 distinct bad inputs (the README's error contract)."""
    n = (len(CLI_CASES) + len(SCHEMA_CASES) + 2 * len(FILE_CASES) + len(RECEIVER_CASES) + len(MESSAGE_CASES)
         + len(OPTION_NAME_CASES) + 15)
    assert n >= 300, n


def test_stage_marks_are_observed(capsys, sandbox):
    """The marks the corpus relies on are made by real work: a study's runs ("study") and a modal
    basis ("modal basis"), so an empty list after a rejected input means the error came first."""
    work, inputs = sandbox
    _write_inputs(inputs)
    reset_stages()
    assert main(["study", "--config", str(inputs / "sweep.toml"), "--out", str(work / "s"), "--serial", "--json"]) == 0
    assert stages_entered() == ["study"]
    reset_stages()
    assert main(["modes", "--regression", "--json"]) == 0
    assert stages_entered() == ["modal basis"]
    capsys.readouterr()


# ------------------------------------------------------------------------- real processes
@pytest.mark.parametrize("args", [
    ["check", "--t1", "inf"],
    ["study", "--out", "sout"],
    ["simulate", "--speed", "nan", "--model", "2d"],
    ["contact-study", "--out", "OUT", "--seed", "-1"],
    ["results", "IN/", "--csv", "IN/"],
])
def test_subprocess_one_line_no_traceback(sandbox, args):
    work, inputs = sandbox
    exe = Path(sys.executable).with_name("slabtrack")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "slabtrack.cli"]
    before = _tree(work.parent)
    stages = work.parent / "stages.log"  # a stage entered by the process would show as this new file
    p = subprocess.run(cmd + _sub(args, work, inputs), capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), STAGE_LOG_ENV: str(stages)})
    assert p.returncode == 2, p.stderr
    assert [ln for ln in p.stderr.splitlines() if ln.startswith("error:")] == p.stderr.strip().splitlines()
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr and p.stdout == ""
    assert _tree(work.parent) == before
