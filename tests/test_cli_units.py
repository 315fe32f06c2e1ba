"""Units at the command line (docs/user_guide.md, Units): options in a non-SI unit carry it in their
name, the earlier spellings are aliases, every range error names its unit, and a number plausible only
in a neighbouring unit gets "did you mean …?" — as an error where it is out of range, as a held-back
warning where it is in range (dropped when the input is then refused).

References: the conversions are the definitions (1 km/h = 1/3.6 m/s, 1 t = 1000 kg, a tonne weighs
9.80665 kN with the standard gravity of ISO 80000-3, 1 kNm = 1000 N·m, 1 cm = 0.01 m); the RC values
are the paper's lateral moment 9.72 kNm/m and its T6 case (σ_s = 125.81 MPa at full restraint, also
checked in tests/test_cli_rc.py).
"""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main
from slabtrack.cli.unit_hints import explain
from slabtrack.errors import SlabtrackInputError
from slabtrack.units import g_n, kmh_to_ms, plausible_in


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plausible_in_takes_the_first_neighbour_that_fits():
    assert plausible_in(250.0, {"km/h": 1 / 3.6}, lambda v: v <= 200) == ("km/h", pytest.approx(69.4444, rel=1e-5))
    assert plausible_in(5000.0, {"km/h": 1 / 3.6}, lambda v: v <= 200) is None
    assert plausible_in(170.0, {"kg": 1e-3, "kN": 1 / g_n}, lambda t: 5 <= t <= 40)[0] == "kN"


# ----------------------------------------------------------------------------- rc moment
def test_moment_in_knm_equals_moment_in_si(capsys):
    a = run(capsys, "rc", "check", "--moment", "9720", "--restraint", "full", "--json")
    b = run(capsys, "rc", "check", "--moment-kNm", "9.72", "--restraint", "full", "--json")
    assert a[0] == b[0] == 0 and a[2] == b[2] == ""  # no warning for the paper's moment in either unit
    da, db = json.loads(a[1]), json.loads(b[1])
    assert da["moment_Nm_per_m"] == db["moment_Nm_per_m"] == 9720.0
    assert db["steel_stress_Pa"] == pytest.approx(125.81e6, rel=1e-3)  # T6


def test_moment_plausible_only_in_knm_warns_with_the_meant_option(capsys):
    code, out, err = run(capsys, "rc", "check", "--moment", "9.72", "--json")
    assert code == 0 and json.loads(out)["moment_Nm_per_m"] == 9.72  # SI as documented, not reinterpreted
    assert err.count("\n") == 1 and err.startswith("warning: --moment:")
    assert "N·m/m" in err and "did you mean --moment-kNm 9.72" in err


def test_moment_knm_plausible_only_in_si(capsys):
    code, _, err = run(capsys, "rc", "check", "--moment-kNm", "9720", "--json")
    assert code == 1 and "warning: --moment-kNm:" in err and "did you mean --moment 9720" in err  # 9.72 MNm/m fails
    code, out, err = run(capsys, "rc", "check", "--moment-kNm", "50000")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("error: --moment-kNm: must be within ±10000 kNm/m") and "did you mean --moment 50000" in err


def test_moment_range_error_states_the_unit(capsys):
    code, _, err = run(capsys, "rc", "check", "--moment", "1e15")
    assert code == 2 and "N·m/m" in err and "did you mean" not in err  # plausible in no unit


def test_moment_given_twice_in_two_units_is_refused(capsys):
    code, _, err = run(capsys, "rc", "check", "--moment", "9720", "--moment-kNm", "9.72")
    assert code == 2 and err.startswith("error: --moment: cannot be combined with --moment-kNm")


def test_moment_warning_dropped_when_the_input_is_then_refused(capsys):
    code, _, err = run(capsys, "rc", "check", "--moment", "9.72", "--cover", "-1")
    assert code == 2 and err.count("\n") == 1 and err.startswith("error:") and "warning" not in err


def test_config_moment_in_knm_warns(capsys, tmp_path):
    cfg = tmp_path / "m.toml"
    cfg.write_text("[rc]\nmoment_per_m = 9.72\n")
    code, _, err = run(capsys, "rc", "check", "--config", str(cfg), "--json")
    assert code == 0 and "warning: rc.moment_per_m:" in err and "did you mean rc.moment_per_m = 9720" in err


# ----------------------------------------------------------------------------- speed
def test_speed_kmh_and_its_alias_are_one_option(capsys):
    from slabtrack.cli.common import passage_overrides

    assert passage_overrides(speed=250.0)["simulation"]["speed"] == kmh_to_ms(250.0)
    code, _, err = run(capsys, "simulate", "--speed-kmh", "250", "--speed", "300", "--t1", "-1")
    assert code == 2 and "given more than once" in err  # the two spellings are one option


def test_low_speed_warns_that_m_s_may_be_meant(capsys):
    from slabtrack.cli.common import check_speed_kmh, note_args
    from slabtrack.config.base import buffer_warnings, flush_warnings

    note_args(["simulate", "--speed-kmh", "20"])
    buffer_warnings(True)
    try:
        assert check_speed_kmh(20.0) == pytest.approx(20 / 3.6)
    finally:
        flush_warnings()
        buffer_warnings(False)
    err = capsys.readouterr().err
    assert "warning: --speed-kmh: 20 km/h is below 30 km/h; did you mean 72 km/h (20 m/s)?" in err


def test_the_unitless_alias_names_its_unit_where_m_s_is_plausible(capsys):
    """``--speed 69.44`` (69.44 m/s meant) runs at 69.44 km/h as always, but no longer silently; with the
    unit in the name, or at the paper's 250 km/h (not a usual speed in m/s), nothing is said."""
    from slabtrack.cli.common import check_speed_kmh, note_args
    from slabtrack.config.base import buffer_warnings, flush_warnings

    buffer_warnings(True)
    try:
        note_args(["simulate", "--speed", "69.44"])
        assert check_speed_kmh(69.44) == pytest.approx(69.44 / 3.6)
        note_args(["simulate", "--speed", "250"])
        check_speed_kmh(250.0)
        note_args(["simulate", "--speed-kmh", "69.44"])
        check_speed_kmh(69.44)
    finally:
        flush_warnings()
        buffer_warnings(False)
        note_args([])
    err = capsys.readouterr().err.splitlines()
    assert err == ["warning: --speed: 69.44 is read as km/h (19.29 m/s); if m/s was meant, that is --speed-kmh 249.984 "
                   "(write --speed-kmh to name the unit)"]


def test_errors_name_the_spelling_typed(capsys, tmp_path):
    code, _, err = run(capsys, "simulate", "--speed", "0")
    assert code == 2 and err.startswith("error: --speed: must be a finite speed > 0 km/h")
    code, _, err = run(capsys, "simulate", "--speed-kmh", "0")
    assert code == 2 and err.startswith("error: --speed-kmh:")
    code, _, err = run(capsys, "check", "--axle-load", "0")
    assert code == 2 and err.startswith("error: --axle-load:")
    code, _, err = run(capsys, "axle-load-study", "--min", "20", "--max", "15", "--out", str(tmp_path / "o"))
    assert code == 2 and err.startswith("error: --max: must not be below --min")


def test_low_speed_warning_dropped_with_bad_input(capsys):
    code, _, err = run(capsys, "simulate", "--speed", "20", "--t1", "-1")
    assert code == 2 and err.count("\n") == 1 and "warning" not in err


@pytest.mark.parametrize("args", [["simulate", "--speed-kmh", "2000"], ["stress", "--speed", "2000"],
                                  ["contact-study", "--out", "OUT", "--speeds-kmh", "250,2000"]])
def test_speed_range_error_states_km_h(capsys, tmp_path, args):
    code, _, err = run(capsys, *[str(tmp_path / "o") if a == "OUT" else a for a in args])
    assert code == 2 and err.count("\n") == 1 and "km/h" in err and "--speed" in err
    assert not (tmp_path / "o").exists()


def test_config_speed_in_km_h_says_m_s_and_did_you_mean(capsys, tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[simulation]\nspeed = 250\n")
    code, _, err = run(capsys, "simulate", "--config", str(cfg))
    assert code == 2 and err.count("\n") == 1
    assert err.strip() == "error: simulation.speed: must be ≤ 200 m/s, got 250 m/s; did you mean 69.4444 m/s (250 km/h)?"


# ----------------------------------------------------------------------------- lengths and axle loads
def test_thickness_in_cm_gets_did_you_mean_m(capsys):
    code, _, err = run(capsys, "check", "--t1", "19", "--t2", "0.26")
    assert code == 2 and err.strip() == "error: --t1: must be ≤ 1 m, got 19 m; did you mean 0.19 m (19 cm)?"
    code, _, err = run(capsys, "check", "--t1", "0.19", "--t2", "260")
    assert code == 2 and "m, got 260 m; did you mean 0.26 m (260 mm)?" in err


def test_sweep_parameter_is_explained_by_its_end():
    err = explain(SlabtrackInputError("study.sweeps.s.design.t1", "Input should be less than or equal to 2 (got 19.0)"))
    assert err.field == "study.sweeps.s.design.t1" and err.message == "must be ≤ 2 m, got 19; did you mean 0.19 m (19 cm)?"
    fmax = explain(SlabtrackInputError("modal.fmax", "Input should be greater than 0 (got -1)"))
    assert fmax.message == "must be > 0 Hz, got -1"  # the unit of the schema's description, no neighbours
    count = SlabtrackInputError("modal.modes_per_slice", "Input should be greater than or equal to 1 (got 0)")
    assert explain(count) is count  # a number without a unit keeps its message


def test_config_range_errors_name_the_unit(capsys, tmp_path):
    cfg = tmp_path / "t.toml"
    cfg.write_text("[simulation]\ntime_step = 1.0\n")
    code, _, err = run(capsys, "simulate", "--config", str(cfg))
    assert code == 2 and err.strip() == "error: simulation.time_step: must be ≤ 0.01 s, got 1 s"


@pytest.mark.parametrize(("given", "meant"), [("17000", "--axle-load 17 (17000 kg)"),
                                              ("170", "--axle-load 17.34 (170 kN)")])
def test_axle_load_in_kg_or_kn(capsys, given, meant):
    code, out, err = run(capsys, "check", "--axle-load", given, "--json")
    assert code == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("error: --axle-load: axle load must be between 0.1 and 100 t") and f"did you mean {meant}?" in err


def test_axle_load_t_and_alias_agree(capsys):
    a = json.loads(run(capsys, "check", "--axle-load-t", "25", "--json")[1])
    b = json.loads(run(capsys, "check", "--axle-load", "25", "--json")[1])
    assert a == b and a["axle_load_kg"] == 25000.0


def test_axle_load_study_options_in_tonnes(capsys, tmp_path):
    code, _, err = run(capsys, "axle-load-study", "--min-t", "20", "--max", "15", "--out", str(tmp_path / "o"))
    assert code == 2 and err.startswith("error: --max: must not be below --min-t")  # each as typed
    code, _, err = run(capsys, "axle-load-study", "--step-t", "-1", "--out", str(tmp_path / "o"))
    assert code == 2 and "> 0 t" in err


@pytest.mark.parametrize("toml, line", [
    ("[design]\nt_1 = 0.2\n", "error: design.t_1: unknown key; did you mean 't1'?"),
    ("[modal]\nfmx = 500\n", "error: modal.fmx: unknown key; did you mean 'fmax'?"),
    ("[desgn]\nt1 = 0.2\n", "error: desgn: unknown key; did you mean 'design'?"),
    ("[track.layout]\nn_seat = 20\n", "error: track.layout.n_seat: unknown key; did you mean 'n_seats'?"),
    ("[design]\nthickness = 0.2\n", "error: design.thickness: unknown key"),  # nothing close: no guess
])
def test_config_key_typo_is_checked_against_the_known_keys(capsys, tmp_path, toml, line):
    """A misspelt key names the closest key of its table (the schema's field names), one line, exit 2."""
    cfg = tmp_path / "typo.toml"
    cfg.write_text(toml)
    code, out, err = run(capsys, "check", "--config", str(cfg))
    assert code == 2 and out == "" and err == line + "\n"


def test_config_key_typo_in_a_list_of_tables(capsys, tmp_path):
    cfg = tmp_path / "typo.toml"
    cfg.write_text("[[study.sweeps]]\nname = 'a'\ntask = 'co2'\nparameter = {}\n")
    code, _, err = run(capsys, "study", "--config", str(cfg), "--serial")
    assert code == 2 and err == "error: study.sweeps.0.parameter: unknown key; did you mean 'parameters'?\n"


def test_python_callers_get_the_neighbouring_unit_too():
    """The hint lives in the schema's messages (slabtrack.config.messages), not only at the CLI edge: a
    speed given in km/h to ``load_config`` is answered as on the command line (250 km/h = 69.4444 m/s,
    the definition of the km/h)."""
    from slabtrack.config import load_config
    from slabtrack.errors import SlabtrackInputError

    with pytest.raises(SlabtrackInputError) as err:
        load_config(overrides={"simulation": {"speed": 250}})
    assert err.value.field == "simulation.speed"
    assert err.value.message == "must be ≤ 200 m/s, got 250 m/s; did you mean 69.4444 m/s (250 km/h)?"
