"""CLI contract of ``slabtrack simulate`` and ``slabtrack contact-study`` (issue 5), on a short 2D
track (24 seats) so that the modal basis is small."""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main
from slabtrack.io.results import read_netcdf

KEYS = {"max_contact_force_ratio", "min_contact_force_ratio", "std_contact_force_ratio",
        "static_wheel_load_N", "n_modes", "wall_time_s"}


@pytest.fixture(scope="module")
def small_config(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    p = d / "small.toml"
    p.write_text(
        "[track.layout]\nn_seats = 24\nshell_panels = 1\n"
        f"[modal]\ncache_dir = \"{d / 'cache'}\"\n"
        "[simulation]\nmodel = \"2d\"\nrun_in = 3.0\n"
    )
    return p


def _json(capsys):
    out = capsys.readouterr().out.strip().splitlines()[-1]
    return json.loads(out)


def test_simulate_json_and_netcdf(small_config, tmp_path, capsys):
    """JSON keys of the contract; P_0 = 83.876 kN (V2); the netCDF carries the seed and the inputs."""
    out = tmp_path / "run"
    code = main(["simulate", "--config", str(small_config), "--track-class", "B", "--speed", "250", "--seed", "3",
                 "--model", "2d", "--out", str(out), "--json"])
    assert code == 0
    res = _json(capsys)
    assert KEYS <= set(res)
    assert res["static_wheel_load_N"] == pytest.approx(83.876e3, rel=1e-4)
    assert res["min_contact_force_ratio"] < 1.0 < res["max_contact_force_ratio"] < 2.0
    assert res["std_contact_force_ratio"] > 0 and res["n_modes"] > 10
    ds = read_netcdf(out / "passage.nc")
    assert ds.attrs["seed"] == 3
    assert json.loads(ds.attrs["inputs_json"])["track_class"] == "B"


def test_same_seed_same_result(small_config, capsys):
    """Reproducibility: the same seed gives the same maximum; another seed a different one."""
    args = ["simulate", "--config", str(small_config), "--json", "--track-class", "C"]
    main([*args, "--seed", "5"])
    a = _json(capsys)
    main([*args, "--seed", "5"])
    b = _json(capsys)
    main([*args, "--seed", "6"])
    c = _json(capsys)
    assert a["max_contact_force_ratio"] == b["max_contact_force_ratio"] != c["max_contact_force_ratio"]


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--speed", "0"], "--speed"),
        (["--speed", "-10"], "--speed"),
        (["--track-class", "F"], "--track-class"),
        (["--seed", "1.5"], "--seed"),
        (["--time-step", "1e-3"], "--time-step"),
    ],
)
def test_bad_input_one_line_exit_2(small_config, tmp_path, capsys, args, field):
    """Bad input: one line naming the field, exit 2, no traceback, no output files."""
    out = tmp_path / "never"
    code = main(["simulate", "--config", str(small_config), "--out", str(out), "--json", *args])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and field in err and "Traceback" not in err
    assert not out.exists()


def test_contact_study_writes_csv_and_png(small_config, tmp_path, capsys):
    """The Fig. 8 / Tables 6–7 command writes the per-run and summary CSV and the PNG."""
    out = tmp_path / "study"
    code = main(["contact-study", "--config", str(small_config), "--out", str(out), "--realisations", "2",
                 "--speeds", "250", "--classes", "AE", "--panel-states", "uncracked", "--json"])
    assert code == 0
    res = _json(capsys)
    assert res["n_passages"] == 4
    for name in ("contact_study_runs.csv", "contact_study_summary.csv", "fig8_contact_force.png"):
        assert (out / name).stat().st_size > 0
    g = {r["track_class"]: r for r in res["groups"]}
    # the same two phase sets, scaled to a larger SD, give a larger mean maximum (trend of Fig. 8)
    assert g["E"]["mean_max_ratio"] > g["A"]["mean_max_ratio"]
    assert g["A"]["paper_std_over_mean"] == 0.027


def test_panel_states_use_rc_equivalent_thickness():
    """Cracked panels enter the dynamic model with the RC model's equivalent thickness (verification
    R32, C25/30: 0.1404 m short term with E_c, 0.1852 m long term with E_c,eff; 1e-3)."""
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import panel_properties

    cfg = load_config()
    E_s, t_s, _ = panel_properties(cfg, "cracked_short")
    E_l, t_l, _ = panel_properties(cfg, "cracked_long")
    assert t_s == pytest.approx(0.1404, rel=1e-3) and E_s == pytest.approx(31e9)
    assert t_l == pytest.approx(0.1852, rel=1e-3) and E_l < E_s
    assert panel_properties(cfg, "uncracked") == (None, None, None)


def test_study_aggregation_definition():
    """Tables 6–7 definition: std of the maxima (sample std, ddof 1) over their mean, per group;
    Fig. 8: the mean of the maxima (hand computation)."""
    from slabtrack.dynamics.contact_study import aggregate_contact_study

    rows = [{"model": "2d", "panel_state": "uncracked", "speed_kmh": 250.0, "track_class": "C",
             "max_ratio": m} for m in (1.2, 1.3, 1.4)]
    g = aggregate_contact_study(rows).groups()[0]
    assert g["mean_max_ratio"] == pytest.approx(1.3)
    assert g["std_over_mean"] == pytest.approx(0.1 / 1.3)
    assert g["paper_std_over_mean"] == 0.050
