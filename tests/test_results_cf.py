"""Self-describing results files (CF conventions, docs/user_guide.md "Results files"): every variable and
coordinate of every file kind the package writes — a passage (with and without modal coordinates and
receivers), a stress field, the study run files of the built-in tasks and of the report's tasks — has a
``long_name`` and, unless it is a string or a flag, ``units``; flags carry ``flag_values`` and
``flag_meanings``, read back with cf-xarray (an independent CF reader, used only here); every ``units``
string parses with cf-xarray's UDUNITS registry (pint) and has the dimension of its quantity; the summary
scalars are variables; files get the user's umask, not the temporary file's 0600.
"""

from __future__ import annotations

import os
import stat

import cf_xarray  # noqa: F401 — registers the .cf accessor
import cf_xarray.units
import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.dynamics.passage import run_passage
from slabtrack.io.atomic import FILE_MODE
from slabtrack.io.results import read_netcdf, undescribed, write_netcdf
from slabtrack.study.executor import as_dataset, run_study
from slabtrack.study.spec import expand_study

QUICK = {"track": {"layout": {"n_seats": 48, "shell_panels": 2}}}
TINY_3D = {"track": {"layout": {"n_seats": 24, "shell_panels": 1}, "mesh": {"element_size": 0.3}},
           "modal": {"fmax": 200.0, "real_mode_factor": 1.25}, "simulation": {"time_step": 2e-4}}
SLOW = {"track": {"layout": {"n_seats": 24, "shell_panels": 1}},
        "vehicle": {"type": "moving_load", "moving_load": 1.0e5}, "irregularity": {"random": False},
        "simulation": {"speed": 2.0, "duration": 0.3, "time_step": 1e-4, "run_in": 0.3, "eta_stride": 50,
                       "evaluation": "whole", "model": "2d"},
        "output": {"receivers": [{"x": 5.7, "name": "a", "quantities": ["rail_displacement", "panel_moment_x"]}]}}


def _check(path) -> None:
    ds = read_netcdf(path)
    assert ds.attrs["Conventions"].startswith("CF-")
    assert not undescribed(ds), (path.name, undescribed(ds))
    for name in ds.variables:
        var = ds[name]
        if "flag_values" in var.attrs:
            meanings = var.attrs["flag_meanings"].split()
            assert len(meanings) == np.size(var.attrs["flag_values"]) and var.cf.is_flag_variable
            assert "units" not in var.attrs
            present = np.zeros(var.shape, dtype=bool)
            for m in meanings:
                present |= np.asarray(var.cf == m)
            assert present.all(), (name, "a value outside flag_values")
        if var.dtype.kind in "OUS":
            assert "units" not in var.attrs, name
        if "units" in var.attrs:
            unit = cf_xarray.units.units.parse_units(var.attrs["units"])  # raises on a non-UDUNITS string
            want = DIMENSIONS.get(str(name))
            assert want is None or unit.dimensionality == cf_xarray.units.units.parse_units(want).dimensionality, name
    assert (os.stat(path).st_mode & 0o777) == FILE_MODE


#: The dimension some variables must have (SI base units of the quantity).
DIMENSIONS = {"time": "s", "contact_force": "N", "contact_x": "m", "max_Mxx": "N", "max_sigma1": "Pa",
              "mode_frequency": "Hz", "lam_imag": "s-1", "co2_kg_per_m": "kg m-1", "static_wheel_load_N": "N",
              "t1": "m", "axle_load_t": "kg", "receiver_panel_moment_x": "N", "min_sf": "1"}


def test_file_mode_is_the_umask_one():
    mask = os.umask(0)
    os.umask(mask)
    assert FILE_MODE == 0o666 & ~mask
    if mask & 0o044 == 0:  # a umask that lets others read: not the temporary file's 0600
        assert FILE_MODE != stat.S_IRUSR | stat.S_IWUSR


@pytest.fixture(scope="module")
def quick_passage():
    cfg = load_config(overrides=QUICK)
    return run_passage(cfg, "C", 250 / 3.6, 1, "uncracked", "2d")


def test_passage_file(quick_passage, tmp_path):
    p = quick_passage
    small = p.save(tmp_path / "passage.nc")
    big = p.save(tmp_path / "passage_modal.nc", modal_coordinates=True)
    for f in (small, big):
        _check(f)
    ds, dm = read_netcdf(small), read_netcdf(big)
    assert "eta_real" not in ds and "eta_real" in dm
    assert os.path.getsize(small) < os.path.getsize(big) / 3
    # the mode frequency coordinate: Im(λ)/2π, below modal.fmax (docs/modal.md)
    f = dm["mode_frequency"]
    assert f.attrs["units"] == "Hz" and float(f.max()) < 1000.0
    np.testing.assert_allclose(f.values, dm["lam_imag"].values / (2 * np.pi))
    # the summary as variables, equal to Passage.summary()
    s = p.summary()
    assert float(ds["max_contact_force_ratio"]) == s["max_contact_force_ratio"]
    assert ds["static_wheel_load_N"].attrs["units"] == "N"
    np.testing.assert_allclose(ds["max_contact_force_ratio_per_wheel"].values, s["max_contact_force_ratio_per_wheel"])
    assert ds["time"].attrs["units"] == "s" and ds["eval_mask"].attrs["flag_meanings"]


def test_passage_file_with_receivers(tmp_path):
    cfg = load_config(overrides=SLOW | {"modal": {"cache_dir": str(tmp_path / "cache")}})
    p = run_passage(cfg, "C", 2.0, 1, "uncracked", "2d")
    _check(p.save(tmp_path / "passage.nc"))
    ds = read_netcdf(tmp_path / "passage.nc")
    assert ds["receiver_panel_moment_x"].attrs["units"] == "N*m/m" and ds["receiver_x"].attrs["units"] == "m"


def test_stress_field_file(tmp_path):
    from slabtrack.stress.analysis import stress_analysis

    cfg = load_config(overrides=TINY_3D)
    f = stress_analysis(cfg, track_class="C", speed=250 / 3.6, seed=1, frames=2)
    path = f.to_netcdf(tmp_path / "stress_field.nc")
    _check(path)
    ds = read_netcdf(path)
    assert float(ds["max_principal_stress_Pa"]) == pytest.approx(f.summary()["max_principal_stress_Pa"])
    assert ds["face_sigma1"].attrs["flag_meanings"] == "top_face bottom_face"


def test_study_run_files(tmp_path, quick_passage):
    cfg = load_config(overrides=QUICK | {"simulation": {"model": "2d"}, "study": {"sweeps": [
        {"name": "co2", "task": "co2", "parameters": {"design.t1": [0.1, 0.2]}},
        {"name": "chk", "task": "static_check", "parameters": {"design.t1": [0.19]}},
        {"name": "sim", "task": "simulate", "parameters": {"irregularity.track_class": ["C"]}, "seeds": [1]},
    ]}})
    res = run_study(expand_study(cfg), tmp_path / "study", executor="serial")
    assert not res.failed
    files = sorted((tmp_path / "study" / "runs").glob("*.nc"))
    assert len(files) == 4
    for f in files:
        _check(f)
    chk = read_netcdf(next(f for f in files if "chk" in f.name))
    assert chk["passed"].attrs["flag_meanings"] == "failed passed" and chk["co2_kg_per_m"].attrs["units"] == "kg m-1"


def test_report_task_files(tmp_path):
    from slabtrack.report import dynamics as rdyn
    from slabtrack.report import static as rstat

    cfg = load_config(overrides=QUICK)
    _check(write_netcdf(rstat.task_optimum(cfg, 17.0), tmp_path / "opt.nc"))
    _check(write_netcdf(rstat.task_map(cfg, 17.0, 5), tmp_path / "map.nc"))
    m = read_netcdf(tmp_path / "map.nc")
    assert m["t1"].attrs["units"] == "m"
    assert len(m["limiting_index"].attrs["flag_meanings"].split()) == len(m.attrs["check_names"].split(","))
    out = rdyn.task_passage(cfg, track_class="C", speed=250 / 3.6, seed=1, panel_state="uncracked", model="2d")
    _check(write_netcdf(as_dataset(out), tmp_path / "contact.nc"))


@pytest.mark.slow
def test_thickness_task_file(tmp_path):
    """The report's thickness point (Fig. 12) on the tiny 3D model (its own basis per thickness: slow)."""
    from slabtrack.report import thickness as rthick

    cfg = load_config(overrides=TINY_3D)
    _check(write_netcdf(as_dataset(rthick.task_point(cfg, t1=0.19, k_f=100e6)), tmp_path / "thickness.nc"))


def test_save_modal_coordinates_is_key_neutral():
    """``output.save_modal_coordinates`` at its default (off) leaves the dumped config — and so every run
    and modal-cache key — as before; set, it is dumped."""
    from slabtrack.config import SlabtrackConfig

    assert "output" not in load_config().model_dump(mode="json")
    rec = {"receivers": [{"x": 5.0}]}
    assert "save_modal_coordinates" not in load_config(overrides={"output": rec}).model_dump(mode="json")["output"]
    on = load_config(overrides={"output": {"save_modal_coordinates": True}})
    assert on.model_dump(mode="json")["output"]["save_modal_coordinates"] is True
    assert SlabtrackConfig().output.save_modal_coordinates is False
