"""CLI contract of ``slabtrack simulate`` and ``slabtrack contact-study`` (docs/dynamics.md), on a short 2D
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
    for row in g.values():  # the 90 % intervals hold their point values
        lo, hi = row["std_over_mean_ci90"]
        assert lo < row["std_over_mean"] < hi
        lo, hi = row["mean_max_ratio_ci90"]
        assert lo < row["mean_max_ratio"] < hi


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


def test_simulate_measured_profile_and_scaling_fields(small_config, tmp_path, capsys):
    """``--irregularity FILE``: a CSV profile drives the run (JSON reports ``irregularity_scaling`` =
    file and ``realised_sd_m`` per rail, equal to the SD of the given profile over the model after the
    band-pass, which leaves a 6 m wave unchanged to < 1 %); the netCDF records them; a bad file is a
    one-line error naming the file, exit 2."""
    import numpy as np

    from slabtrack.dynamics.irregularity import write_profile_csv

    x = np.arange(-10.0, 40.0, 0.05)
    prof = 1e-3 * np.sin(2 * np.pi * x / 6.0)
    path = write_profile_csv(tmp_path / "level.csv", x, prof)
    out = tmp_path / "run"
    code = main(["simulate", "--config", str(small_config), "--irregularity", str(path), "--json", "--out", str(out)])
    assert code == 0
    res = _json(capsys)
    assert res["irregularity_scaling"] == "file"
    assert len(res["realised_sd_m"]) == 1
    assert res["realised_sd_m"][0] == pytest.approx(1e-3 / np.sqrt(2), rel=0.02)
    ds = read_netcdf(out / "passage.nc")
    assert ds.attrs["irregularity_scaling"] == "file"
    bad = tmp_path / "bad.csv"
    bad.write_text("x_m,left_m\n0,0\n1,0\n1,0\n3,0\n")
    code = main(["simulate", "--config", str(small_config), "--irregularity", str(bad), "--json"])
    err = capsys.readouterr().err
    assert code == 2 and "bad.csv" in err and "duplicate x" in err and len(err.strip().splitlines()) == 1


def test_simulate_reports_default_psd_scaling(small_config, capsys):
    """The default random irregularity is scaled by the PSD (``irregularity_scaling`` = psd)."""
    main(["simulate", "--config", str(small_config), "--json", "--seed", "2"])
    res = _json(capsys)
    assert res["irregularity_scaling"] == "psd" and len(res["realised_sd_m"]) == 1
    assert 0.3e-3 < res["realised_sd_m"][0] < 2e-3  # class C, 0.9 mm process SD, one short sample
    assert res["evaluation"] == "shell_zone"


def test_check_truncation_reports_changes(small_config, tmp_path, capsys):
    """``--check-truncation``: both variants are rerun with the same irregularity and their relative
    changes are consistent with the values they report.  With the static correction on (the default)
    the variants are the run without it and 1.5 × fmax; with it off, the run with it: the two
    settings are the same two runs seen from either side (equal to 10⁻⁹: the CLI run integrates in
    20 chunks, the rerun in one, which differ by rounding)."""
    main(["simulate", "--config", str(small_config), "--json", "--seed", "2", "--check-truncation"])
    res = _json(capsys)
    tr = res["truncation"]
    assert tr["static_correction"] is True
    assert set(tr["variants"]) == {"no_static_correction", "fmax_x1.5"}
    for var in tr["variants"].values():
        ch = var["relative_change"]["max_contact_force_ratio"]
        assert var["max_contact_force_ratio"] == pytest.approx(res["max_contact_force_ratio"] * (1 + ch), rel=1e-12)
    assert tr["variants"]["fmax_x1.5"]["n_modes"] > res["n_modes"]
    assert tr["variants"]["fmax_x1.5"]["static_correction"] is True
    off = tmp_path / "off.toml"
    off.write_text(small_config.read_text().replace("[modal]\n", "[modal]\nstatic_correction = false\n"))
    main(["simulate", "--config", str(off), "--json", "--seed", "2", "--check-truncation"])
    res_off = _json(capsys)
    tr_off = res_off["truncation"]
    assert set(tr_off["variants"]) == {"static_correction", "fmax_x1.5"}
    for k in ("max_contact_force_ratio", "min_contact_force_ratio", "std_contact_force_ratio"):
        assert tr["variants"]["no_static_correction"][k] == pytest.approx(res_off[k], rel=1e-9)
        assert tr_off["variants"]["static_correction"][k] == pytest.approx(res[k], rel=1e-9)


def test_receivers_saved_and_plotted(tmp_path, capsys):
    """``[[output.receivers]]``: the rail deflection history at a fixed x is saved in the netCDF and
    plotted; when the leading wheel passes the receiver, the receiver's deflection equals the rail
    deflection under that wheel (cross-check: the same modal field plus static correction, read once
    at the contact inside the passage and once at the fixed point; 1 % of it, the wheel is within
    half a step of the receiver)."""
    import numpy as np

    cfg = tmp_path / "rec.toml"
    cfg.write_text(
        "[track.layout]\nn_seats = 24\nshell_panels = 1\n"
        f"[modal]\ncache_dir = \"{tmp_path / 'cache'}\"\n"
        "[simulation]\nmodel = \"2d\"\nrun_in = 3.0\neta_stride = 1\n"
        "[[output.receivers]]\nx = 7.8\nname = \"mid\"\n"
    )
    out, png = tmp_path / "run", tmp_path / "run.png"
    assert main(["simulate", "--config", str(cfg), "--json", "--out", str(out), "--plot", str(png)]) == 0
    res = _json(capsys)
    assert png.stat().st_size > 0 and "mid" in res["receivers"]
    ds = read_netcdf(out / "passage.nc")
    w_rec = ds["receiver_rail_displacement"].values[:, 0]
    x_lead = ds["contact_x"].values[:, 0]
    k = int(np.argmin(np.abs(x_lead - 7.8)))
    assert w_rec[k] == pytest.approx(ds["rail_displacement"].values[k, 0], rel=0.01)
    assert w_rec.max() > 0.5e-3  # the wheels load the rail there
