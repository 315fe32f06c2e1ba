"""CLI contract of ``slabtrack stress`` and ``slabtrack thickness-study`` (docs/stress.md, Commands).

The success path runs a tiny 3D track (dense, all modes) so that the JSON keys, the files and the
consistency with the library can be checked; bad input must give one line naming the field and exit 2.
"""

from __future__ import annotations

import json

import pytest

from slabtrack.cli import main

TINY_TOML = """
[track.layout]
n_seats = 12
seats_per_panel = 4
shell_panels = 1
[track.mesh]
element_size = 2.6
rail_elements_per_bay = 1
[modal]
method = "dense"
all_modes = true
dense_max_dofs = 5000
cache_dir = "{cache}"
[simulation]
backend = "numpy"
time_step = 1e-4
[stress]
vtk_frames = 2
"""


@pytest.fixture()
def tiny_config(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY_TOML.format(cache=(tmp_path / "cache").as_posix()))
    return p


def test_stress_json_and_files(tiny_config, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["stress", "--config", str(tiny_config), "--speed", "250", "--seed", "1", "--track-class", "C",
                 "--json", "--out", str(out)])
    assert code == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("max_moment_longitudinal_Nm_per_m", "max_moment_lateral_Nm_per_m", "max_principal_stress_Pa",
                "f_ctm_fl_Pa", "wall_time_s"):
        assert key in r
    # Eq. 24 for C25/30 at the default t1 = 0.19 m: 3.666 MPa (paper 3.67, docs/verification.md T5)
    assert r["f_ctm_fl_Pa"] == pytest.approx(3.666e6, rel=1e-3)
    assert r["max_principal_stress_Pa"] > 0 and r["max_moment_longitudinal_Nm_per_m"] > 0
    # the RC check got the largest moment through its moment input
    assert r["rc_check"]["moment_Nm_per_m"] == pytest.approx(
        max(r["max_moment_longitudinal_Nm_per_m"], r["max_moment_lateral_Nm_per_m"]))
    names = {p.rsplit("/", 1)[-1] for p in r["files"]}
    assert {"stress_field.nc", "fig9_max_Mxx.png", "fig10_max_Myy.png", "fig11_max_sigma1.png",
            "stress_maxima.vtu", "stress.pvd"} <= names
    import xarray as xr

    with xr.open_dataset(out / "stress_field.nc") as ds:
        assert float(ds["max_Mxx"].where(ds["panel_id"] >= 0).max()) == pytest.approx(
            r["max_moment_longitudinal_Nm_per_m"], rel=1e-6)
        assert "slabtrack_version" in ds.attrs and ds.attrs["seed"] == 1


@pytest.mark.parametrize(
    "args, field",
    [
        (["stress", "--track-class", "Z"], "track-class"),
        (["stress", "--speed", "-5"], "speed"),
        (["stress", "--speed", "fast"], "--speed"),
        (["stress", "--t1", "-0.1"], "--t1"),
        (["stress", "--panel-class", "C99/999"], "--panel-class"),
        (["stress", "--panel-state", "broken"], "panel-state"),
        (["stress", "--element-size", "0"], "--element-size"),
        (["thickness-study", "--element-size", "-1"], "--element-size"),
    ],
)
def test_bad_input_one_line_exit_2(args, field, capsys):
    code = main(args)
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("error:")
    assert field in err


def test_thickness_study_bad_config_key(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[stress]\nthicknesses = [0.1, 0.1]\n")
    assert main(["thickness-study", "--config", str(p), "--json"]) == 2
    assert "stress.thicknesses" in capsys.readouterr().err


def test_stress_setup_is_memoised(tiny_config):
    """The (track, recovery, basis) triple is built once per process and configuration (the
    reference basis is several GB; Table 8 re-enters the setup once per realisation)."""
    from slabtrack.config import load_config
    from slabtrack.stress.analysis import stress_setup

    cfg = load_config(tiny_config)
    first = stress_setup(cfg)
    assert stress_setup(cfg) is first
    assert first[2].meta["cache_hit"] is False
