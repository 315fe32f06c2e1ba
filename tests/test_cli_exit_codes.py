"""Exit codes of the ``slabtrack`` command (docs/user_guide.md, Exit codes), one test per code.

References: the verdicts come from the library (the static check of paper Table 5's C25/30 optimum,
t1 = 19 cm, t2 = 26 cm, passes; 10 cm on 10 cm fails every longitudinal check; an RC panel under
100 kNm/m with full restraint exceeds the fatigue limit of EN 1992-1-1 6.8); here only what the
command line makes of them is checked.  The codes themselves are those documented (BSD ``sysexits.h``
EX_SOFTWARE = 70 for an internal error).
"""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main
from slabtrack.cli.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_CHECK_FAILED,
    EXIT_INFEASIBLE_DESIGN,
    EXIT_INTERNAL,
    EXIT_NUMERICAL,
    EXIT_OK,
    EXIT_RUNS_FAILED,
)
from slabtrack.errors import NumericalCheckError


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_documented_values():
    assert (EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_NUMERICAL, EXIT_INFEASIBLE_DESIGN, EXIT_INTERNAL) == (
        0, 1, 2, 3, 4, 70)
    assert EXIT_RUNS_FAILED == 1


def test_check_passed_0_failed_1_with_the_verdict_in_json(capsys):
    code, out, _ = run(capsys, "check", "--t1", "0.19", "--t2", "0.26", "--json")
    assert code == EXIT_OK and json.loads(out)["passed"] is True
    code, out, err = run(capsys, "check", "--t1", "0.10", "--t2", "0.10", "--json")
    assert code == EXIT_CHECK_FAILED and json.loads(out)["passed"] is False and "error" not in err
    code, out, _ = run(capsys, "check", "--t1", "0.10", "--t2", "0.10")
    assert code == EXIT_CHECK_FAILED and "FAILED" in out


def test_rc_check_passed_0_failed_1(capsys):
    code, out, _ = run(capsys, "rc", "check", "--moment", "9720", "--json")
    assert code == EXIT_OK and json.loads(out)["passed"] is True
    code, out, _ = run(capsys, "rc", "check", "--moment-kNm", "100", "--restraint", "full", "--json")
    d = json.loads(out)
    assert code == EXIT_CHECK_FAILED and d["passed"] is False and d["fatigue_ok"] is False
    code, out, _ = run(capsys, "rc", "check", "--moment-kNm", "100", "--restraint", "full")
    assert code == EXIT_CHECK_FAILED and "failed" in out


def test_bad_input_2(capsys):
    code, out, err = run(capsys, "check", "--t1", "-1")
    assert code == EXIT_BAD_INPUT and out == "" and err.count("\n") == 1 and err.startswith("error: --t1")


def test_numerical_failure_3(capsys, monkeypatch):
    import slabtrack.static.check as static_check

    def broken(*_a, **_k):
        raise NumericalCheckError("equilibrium", "residual 1e-3 above 1e-9")

    monkeypatch.setattr(static_check, "check_design", broken)
    code, out, err = run(capsys, "check", "--t1", "0.19", "--t2", "0.26")
    assert code == EXIT_NUMERICAL and out == "" and err.count("\n") == 1 and "equilibrium" in err


def test_infeasible_design_4(capsys, tmp_path):
    """A search range that cannot carry 17 t (t1 ≤ 6 cm, t2 ≤ 5 cm): no class is feasible."""
    cfg = tmp_path / "narrow.toml"
    cfg.write_text("[static.optimise]\nt1_max = 0.06\nt2_max = 0.05\n")
    code, out, _ = run(capsys, "optimise", "--config", str(cfg), "--json")
    assert code == EXIT_INFEASIBLE_DESIGN and all(d["t1_m"] is None for d in json.loads(out))


def test_internal_error_70_one_line_traceback_with_debug(capsys, monkeypatch):
    import slabtrack.static.check as static_check

    def bug(*_a, **_k):
        raise ZeroDivisionError("division by zero")

    monkeypatch.delenv("SLABTRACK_DEBUG", raising=False)
    monkeypatch.setattr(static_check, "check_design", bug)
    code, out, err = run(capsys, "check", "--t1", "0.19", "--t2", "0.26")
    assert code == EXIT_INTERNAL and out == "" and err.count("\n") == 1
    assert err.startswith("error: internal error (ZeroDivisionError") and "--debug" in err
    code, _, err = run(capsys, "--debug", "check", "--t1", "0.19", "--t2", "0.26")
    assert code == EXIT_INTERNAL and "Traceback" in err and "ZeroDivisionError" in err
    code, _, err = run(capsys, "check", "--t1", "0.19", "--t2", "0.26", "--debug")  # after the command too
    assert code == EXIT_INTERNAL and "Traceback" in err


@pytest.mark.parametrize("flag", ["--debug", "--quiet"])
def test_global_flag_alone_shows_the_help(capsys, flag):
    code, out, err = run(capsys, flag)
    assert code == EXIT_OK and "Usage: slabtrack" in out and err == ""


def test_warnings_of_a_failed_check_are_kept(capsys):
    """Exit 1 is not bad input: the held-back warnings of the accepted input are printed."""
    code, out, err = run(capsys, "rc", "check", "--moment-kNm", "9720", "--json")  # 9.72 MNm/m: fails
    assert code == EXIT_CHECK_FAILED and json.loads(out)["passed"] is False
    assert err.startswith("warning: --moment-kNm:") and "did you mean --moment 9720" in err


@pytest.mark.parametrize("args", [["rc", "studies", "--no-plots", "--out", "OUT"]])
def test_studies_exit_0_whatever_the_verdicts(capsys, tmp_path, args):
    code, _, _ = run(capsys, *[str(tmp_path / "o") if a == "OUT" else a for a in args], "--json")
    assert code == EXIT_OK


# --------------------------------------------------------------------------- results, not verdicts
QUICK_2D = "[track.layout]\nn_seats = 24\nshell_panels = 1\n[simulation]\nmodel = \"2d\"\nrun_in = 3.0\n"


def test_simulate_exits_0_whatever_its_truncation_verdict(capsys, tmp_path, monkeypatch):
    """``simulate --check-truncation`` with every change "above tolerance" (a zero tolerance) still
    exits 0: the verdict is in the JSON (``exceeds_tolerance``), not in the exit code."""
    import slabtrack.dynamics.passage as passage

    cfg = tmp_path / "quick.toml"
    cfg.write_text(QUICK_2D + f"[modal]\ncache_dir = \"{(tmp_path / 'cache').as_posix()}\"\n")
    monkeypatch.setattr(passage, "TRUNCATION_TOLERANCE", 0.0)
    code, out, _ = run(capsys, "simulate", "--config", str(cfg), "--model", "2d", "--speed-kmh", "250",
                       "--seed", "1", "--check-truncation", "--json")
    res = json.loads(out.strip().splitlines()[-1])
    assert code == EXIT_OK and 1.0 < res["max_contact_force_ratio"] < 2.0
    assert all(v["exceeds_tolerance"] for v in res["truncation"]["variants"].values())


def test_stress_exits_0_when_the_concrete_cracks(capsys, tmp_path):
    """``stress`` on a tiny 3D track with a concrete of f_ctm = 0.01 MPa (its flexural strength, EN
    1992-1-1 Eq. 3.23, far below any passage's principal stress): ``crack_initiation`` is true and the
    command still exits 0 (a result, not a check)."""
    from test_cli_stress import TINY_TOML

    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_TOML.format(cache=(tmp_path / "cache").as_posix())
                   + '[materials.concrete."C25/30"]\nf_ctm = 1e4\n')
    code, out, _ = run(capsys, "stress", "--config", str(cfg), "--speed-kmh", "250", "--seed", "1", "--json")
    res = json.loads(out)
    assert code == EXIT_OK and res["crack_initiation"] is True
    assert res["max_principal_stress_Pa"] >= res["f_ctm_fl_Pa"]


def failing_task(config):
    """A study task whose value is the closed form t1 + t2, and that raises for t1 = 0.12 m."""
    if abs(config.design.t1 - 0.12) < 1e-12:
        raise RuntimeError("this run fails on purpose")
    return {"value": config.design.t1 + config.design.t2}


def test_study_with_failed_runs_exits_1_and_lists_them(capsys, tmp_path):
    """A run that raised is a missing result, not a verdict: ``study`` exits 1 with the failure in
    ``--json``; the other runs are stored with their values."""
    cfg = tmp_path / "study.toml"
    cfg.write_text("[[study.sweeps]]\nname = 'f'\ntask = 'test_cli_exit_codes:failing_task'\n"
                   "parameters = { 'design.t1' = [0.10, 0.12] }\n")
    code, out, _ = run(capsys, "study", "--config", str(cfg), "--out", str(tmp_path / "s"), "--serial", "--json",
                       "--allow-plugin-tasks")
    res = json.loads(out)
    assert code == EXIT_RUNS_FAILED and res["n_failed"] == 1 and res["n_computed"] == 1
    assert "fails on purpose" in next(iter(res["failed"].values()))
