"""Study machinery: sweep expansion, run naming, the results store, resumption after a kill, the Dask
path on a LocalCluster, and one basis per track design.

References: the co2 task is checked against verification.md S5 (paper Eq. 1 at the Table 5 dimensions:
137.7 / 147.2 / 150.5 kg/m); everything else is a property of the machinery (counts of files, inodes,
mtimes), checked with stand-in tasks defined here.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import uuid
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.errors import SlabtrackInputError
from slabtrack.io.results import read_netcdf
from slabtrack.study import (
    RUNS_FOLDER,
    basis_key,
    expand_study,
    list_runs,
    make_run,
    run_study,
    write_summary_csv,
)

TESTS_DIR = Path(__file__).parent


# ------------------------------------------------------------------ stand-in tasks (module level)
def standin_task(config, delay: float = 0.0, factor: float = 1.0):
    """A trivial task: returns t1·factor (and sleeps ``delay`` s to make a study slow enough to kill)."""
    if delay:
        time.sleep(delay)
    return {"value": config.design.t1 * factor, "seed_echo": config.simulation.seed}


def standin_basis(config):
    """Stands in for a modal basis: records one file per call in modal.cache_dir."""
    folder = Path(config.modal.cache_dir)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"basis-t1-{config.design.t1:.3f}-{uuid.uuid4().hex}").write_text("x")
    return f"t1={config.design.t1}"


def standin_basis_fails_thin(config):
    """A basis that fails for thin panels (t1 < 0.12 m) and records the others like standin_basis."""
    if config.design.t1 < 0.12:
        raise RuntimeError("deliberate basis failure")
    return standin_basis(config)


def standin_fragile(config):
    return {"value": config.design.t1}


standin_fragile.basis_task = "test_study:standin_basis_fails_thin"


def standin_needs_basis(config):
    return {"value": config.design.t1 + config.irregularity.n_components}


standin_needs_basis.basis_task = "test_study:standin_basis"
standin_needs_basis.uses_seed = True


def failing_task(config):
    if config.design.t1 > 0.185:
        raise RuntimeError("deliberate failure")
    return {"value": 1.0}


# --------------------------------------------------------------------------------------- helpers
def _config(sweeps, **study):
    return load_config(None, {"study": {"sweeps": sweeps, **study}})


def test_expand_product_zip_and_seeds():
    """Property: product gives ∏ len, zip gives len, seeds multiply; every run is a validated config."""
    cfg = _config([
        {"name": "p", "task": "co2", "parameters": {"design.t1": [0.15, 0.19], "design.panel_class": ["C25/30", "C40/50", "C50/60"]}},
        {"name": "z", "task": "co2", "combine": "zip", "parameters": {"design.t1": [0.15, 0.19], "design.t2": [0.2, 0.3]}},
        {"name": "s", "task": "test_study:standin_task", "seeds": [1, 2, 3],
         "parameters": {"irregularity.track_class": ["A", "C"]}},
    ])
    runs = expand_study(cfg)
    by = {s: [r for r in runs if r.sweep == s] for s in "pzs"}
    assert len(by["p"]) == 6 and len(by["z"]) == 2 and len(by["s"]) == 6
    assert {(r.config["design"]["t1"], r.config["design"]["t2"]) for r in by["z"]} == {(0.15, 0.2), (0.19, 0.3)}
    assert sorted(r.config["simulation"]["seed"] for r in by["s"]) == [1, 1, 2, 2, 3, 3]
    names = [r.name for r in runs]
    assert len(set(names)) == len(names)
    for n in names:  # filesystem-safe and readable
        assert all(c.isalnum() or c in "._+-" for c in n), n
    assert any("panel-class-C40-50" in n for n in names)
    assert all("study" not in r.config for r in runs)


def test_run_name_stable_and_hash_tracks_whole_config():
    """Property: same inputs → same name; a changed base config → a different hash (no stale reuse)."""
    base = load_config(None)
    a = make_run(base, "s", "co2", {"design.t1": 0.18})
    b = make_run(base, "s", "co2", {"design.t1": 0.18})
    c = make_run(base.updated({"track": {"foundation": {"stiffness": 5e7}}}), "s", "co2", {"design.t1": 0.18})
    d = make_run(base.updated({"modal": {"cache_dir": "/elsewhere"}}), "s", "co2", {"design.t1": 0.18})
    assert a.name == b.name
    assert a.name.startswith("s__t1-0.18__")
    assert c.key != a.key
    assert d.key == a.key  # where the cache lives does not change a result


@pytest.mark.parametrize(
    "sweep, field",
    [
        ({"name": "x", "task": "co2", "parameters": {"design.t9": [1]}}, "study.sweeps.x.design.t9"),
        ({"name": "x", "task": "co2", "parameters": {"design.t1": [-0.1]}}, "study.sweeps.x.design.t1"),
        ({"name": "x", "task": "no_such_task", "parameters": {"design.t1": [0.1]}}, "study.sweeps.x.task"),
    ],
)
def test_bad_sweeps_name_the_field(sweep, field):
    with pytest.raises(SlabtrackInputError) as err:
        expand_study(_config([sweep]))
    assert err.value.field == field


@pytest.mark.parametrize(
    "study, field",
    [
        ({"sweeps": [{"name": "a/b", "task": "co2"}]}, "study.sweeps.0.name"),
        ({"sweeps": [{"name": "a", "task": "co2", "parameters": {"nosection.x": [1]}}]}, "study.sweeps.0.parameters"),
        ({"sweeps": [{"name": "a", "task": "co2", "combine": "zip", "parameters": {"design.t1": [0.1, 0.2], "design.t2": [0.1]}}]}, "study.sweeps.0"),
        ({"n_workers": 0}, "study.n_workers"),
        ({"reproduce": {"speeds_kmh": [-250.0]}}, "study.reproduce.speeds_kmh"),
        ({"bogus": 1}, "study.bogus"),
    ],
)
def test_study_config_validation(study, field):
    with pytest.raises(SlabtrackInputError) as err:
        load_config(None, {"study": study})
    assert err.value.field == field


def test_serial_study_results_store_and_resume(tmp_path):
    """Eq. 1 values of verification.md S5 stored with provenance; a second run recomputes nothing."""
    cfg = _config([{"name": "t5", "task": "co2", "combine": "zip", "parameters": {
        "design.panel_class": ["C25/30", "C40/50", "C50/60"], "design.t1": [0.19, 0.18, 0.18],
        "design.t2": [0.26, 0.15, 0.09]}}])
    runs = expand_study(cfg)
    res = run_study(runs, tmp_path, executor="serial")
    assert res.ok and len(res.computed) == 3 and not res.skipped
    co2 = {r.config["design"]["panel_class"]: float(read_netcdf(res.path(r))["co2_kg_per_m"]) for r in runs}
    np.testing.assert_allclose([co2["C25/30"], co2["C40/50"], co2["C50/60"]], [137.7, 147.2, 150.5], atol=0.06)
    attrs = read_netcdf(res.path(runs[0])).attrs
    assert attrs["slabtrack_version"] and "inputs_json" in attrs and attrs["task"] == "co2"
    again = run_study(runs, tmp_path, executor="serial")
    assert again.computed == [] and sorted(again.skipped) == sorted(r.name for r in runs)
    rows = list_runs(tmp_path)
    assert len(rows) == 3 and {"co2_kg_per_m", "design.t1", "wall_time_s"} <= set(rows[0])
    csv = write_summary_csv(rows, tmp_path / "summary.csv").read_text().splitlines()
    assert len(csv) == 4 and "co2_kg_per_m" in csv[0]


def test_failures_are_collected_and_others_complete(tmp_path):
    cfg = _config([{"name": "f", "task": "test_study:failing_task", "parameters": {"design.t1": [0.15, 0.19]}}])
    res = run_study(expand_study(cfg), tmp_path, executor="serial")
    assert len(res.computed) == 1 and len(res.failed) == 1
    assert "deliberate failure" in next(iter(res.failed.values()))


def test_one_basis_per_design_serial(tmp_path):
    """2 designs × 3 runs each → exactly 2 basis computations; runs of one design share its key."""
    cache = tmp_path / "cache"
    base = load_config(None, {"modal": {"cache_dir": str(cache)}})
    runs = [make_run(base, "b", "test_study:standin_needs_basis", {"design.t1": t1, "irregularity.n_components": n})
            for t1 in (0.15, 0.19) for n in (100, 200, 300)]
    assert len({basis_key(r.config) for r in runs}) == 2
    res = run_study(runs, tmp_path / "out", executor="serial")
    assert res.ok and res.bases_computed == 2
    assert len(list(cache.glob("basis-*"))) == 2
    assert read_netcdf(res.path(runs[0])).attrs["seed"] == 1


def test_dask_local_cluster_path(tmp_path):
    """The Dask path on a 2-worker LocalCluster: Eq. 1 values (S5) as serially, one basis per design even
    on two workers, and with bases limited to one at a time (chained), a failing basis fails only the
    runs of its own design."""
    cache = tmp_path / "cache"
    base = load_config(None, {"modal": {"cache_dir": str(cache)}})
    runs = [make_run(base, "b", "test_study:standin_needs_basis", {"design.t1": t1, "irregularity.n_components": n})
            for t1 in (0.15, 0.19) for n in (100, 200)]
    runs += [make_run(base, "c", "co2", {"design.panel_class": "C40/50", "design.t1": 0.18, "design.t2": 0.15})]
    fragile = [make_run(base, "f", "test_study:standin_fragile", {"design.t1": t1, "simulation.seed": s})
               for t1 in (0.10, 0.16) for s in (1, 2)]
    res = run_study(runs + fragile, tmp_path / "out", executor="dask", n_workers=2, max_parallel_bases=1)
    assert res.executor.startswith("dask LocalCluster")
    assert sorted(res.failed) == sorted(r.name for r in fragile if r.config["design"]["t1"] == 0.10)
    assert all("deliberate basis failure" in m for m in res.failed.values())
    assert len(res.computed) == 7 and res.bases_computed == 3
    assert len(list(cache.glob("basis-t1-0.150-*"))) == 1 and len(list(cache.glob("basis-t1-0.190-*"))) == 1
    assert len(list(cache.glob("basis-t1-0.160-*"))) == 1
    assert float(read_netcdf(res.path(runs[4]))["co2_kg_per_m"]) == pytest.approx(147.2, abs=0.06)
    for r in runs[:4]:
        want = r.config["design"]["t1"] + r.config["irregularity"]["n_components"]
        assert float(read_netcdf(res.path(r))["value"]) == pytest.approx(want)


def test_killed_study_resumes_without_recomputing(tmp_path):
    """Kill `slabtrack study` (SIGKILL) after k ≥ 2 runs are stored, restart it: all runs exist, and the
    first k files are untouched (same inode and mtime), i.e. nothing finished was recomputed."""
    n = 6
    cfg_file = tmp_path / "study.toml"
    cfg_file.write_text(
        "[[study.sweeps]]\nname = 'slow'\ntask = 'test_study:standin_task'\n"
        f"parameters = {{ 'design.t1' = [{', '.join(f'{0.10 + 0.01 * i:.2f}' for i in range(n))}] }}\n"
        "options = { delay = 0.3 }\n"
    )
    out = tmp_path / "out"
    exe = Path(sys.executable).with_name("slabtrack")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS_DIR), os.environ.get("PYTHONPATH", "")])}
    cmd = [str(exe), "study", "--config", str(cfg_file), "--out", str(out), "--serial", "--json"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs_dir = out / RUNS_FOLDER
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            if runs_dir.is_dir() and len(list(runs_dir.glob("*.nc"))) >= 2:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=10)
    first = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in runs_dir.glob("*.nc")}
    k = len(first)
    assert 2 <= k < n, f"kill came too late or too early: {k} of {n} runs stored"

    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    import json

    summary = json.loads(res.stdout)
    assert summary["n_runs"] == n and summary["n_skipped"] == k and summary["n_computed"] == n - k
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in runs_dir.glob("*.nc")}
    assert len(after) == n
    for name, stat in first.items():
        assert after[name] == stat, f"{name} was rewritten"
    assert not list(runs_dir.glob(".*.tmp"))


def test_examples_are_valid_and_quick_toml_is_the_quick_plan():
    """examples/paper.toml is the built-in paper plan, examples/quick.toml the built-in --quick plan,
    examples/sweep.toml expands to its 12 + 6 runs (2 classes × 2 speeds × 3 seeds; 3 classes × 2 t1)."""
    root = TESTS_DIR.parent / "examples"
    default = load_config(None)
    assert load_config(root / "paper.toml").study.reproduce == default.study.reproduce
    assert load_config(root / "quick.toml").study.reproduce == default.study.quick
    runs = expand_study(load_config(root / "sweep.toml"))
    assert sorted(Counter(r.sweep for r in runs).items()) == [("classes", 12), ("co2", 6)]
