"""Study machinery: sweep expansion, run naming, the results store, resumption after a kill, the Dask
path on a LocalCluster, and one basis per track design.

References: the co2 task is checked against docs/verification.md S5 (paper Eq. 1 at the Table 5 dimensions:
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
    Task,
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


standin_fragile = Task(run=lambda config: {"value": config.design.t1},
                       basis="test_study:standin_basis_fails_thin")
standin_needs_basis = Task(run=lambda config: {"value": config.design.t1 + config.irregularity.n_components},
                           basis="test_study:standin_basis", uses_seed=True)


def failing_task(config):
    if config.design.t1 > 0.185:
        raise RuntimeError("deliberate failure")
    return {"value": 1.0}


def install_load_counters():
    """Count, in this process, the track builds and modal-basis calls of the simulate task (idempotent;
    run in Dask workers with ``client.run``); returns the counts so far."""
    import slabtrack.dynamics.passage as dyn
    import slabtrack.modal.solve as solve

    if getattr(dyn, "_test_load_counts", None) is None:
        counts = {"build_track": 0, "modal_basis": 0}
        build, basis = dyn.build_track, solve.modal_basis

        def counted_build(*args, **kwargs):
            counts["build_track"] += 1
            return build(*args, **kwargs)

        def counted_basis(*args, **kwargs):
            counts["modal_basis"] += 1
            return basis(*args, **kwargs)

        dyn.build_track, solve.modal_basis = counted_build, counted_basis
        dyn._test_load_counts = counts
    return dict(dyn._test_load_counts)


def worker_settings():
    """Thread counts and monitoring settings seen by a worker of ``local_cluster``."""
    import dask
    import numba

    from slabtrack.modal.blas import _libraries

    return {
        "env": {v: os.environ.get(v) for v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                               "NUMBA_NUM_THREADS")},
        "malloc_trim": os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        "openblas": [int(getattr(lib, get)()) for lib, _, get in _libraries()],
        "numba": numba.config.NUMBA_NUM_THREADS,
        "profile": dask.config.get("distributed.worker.profile.enabled"),
    }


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
    runs = expand_study(cfg, allow_plugin_tasks=True)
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
    """Eq. 1 values of docs/verification.md S5 stored with provenance; a second run recomputes nothing."""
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
    res = run_study(expand_study(cfg, allow_plugin_tasks=True), tmp_path, executor="serial")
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


def test_dask_client_kept_by_the_caller(tmp_path):
    """A caller's client (the design search keeps one for all its batches): two studies run on the same
    two workers, each run is the Eq. 1 value (S5) as in the serial path, and the client stays open."""
    from distributed import Client

    from slabtrack.study.executor import local_cluster

    base = load_config()
    cluster = local_cluster(2, 1)
    client = Client(cluster, set_as_default=False)
    try:
        workers = set(client.scheduler_info()["workers"])
        for t2 in (0.15, 0.20):
            run = make_run(base, "c", "co2", {"design.panel_class": "C40/50", "design.t1": 0.18, "design.t2": t2})
            res = run_study([run], tmp_path / "out", executor="dask", client=client, existing="append")
            assert res.ok and res.executor == "dask (the caller's client)"
            serial = run_study([run], tmp_path / f"serial-{t2}", executor="serial")
            assert float(read_netcdf(res.path(run))["co2_kg_per_m"]) == float(read_netcdf(serial.path(run))["co2_kg_per_m"])
        assert client.status == "running" and set(client.scheduler_info()["workers"]) == workers
    finally:
        client.close()
        cluster.close()


def _small_2d(cache):
    """A 24-seat 2D track (small basis, quick passages) for tests of the simulate task."""
    return load_config(None, {"track": {"layout": {"n_seats": 24, "shell_panels": 1}},
                              "modal": {"cache_dir": str(cache)}, "simulation": {"model": "2d", "run_in": 3.0}})


def test_run_key_and_name_hash_the_config_once(monkeypatch):
    """RunSpec.key / .name (a hash of the whole config) are memoised per RunSpec: one hash however often
    the paths, manifest and task keys ask for them."""
    import slabtrack.study.spec as spec

    calls = []
    real = spec.content_hash
    monkeypatch.setattr(spec, "content_hash", lambda obj, n=10: calls.append(n) or real(obj, n))
    run = make_run(load_config(None), "s", "co2", {"design.t1": 0.18})
    assert len({run.name for _ in range(5)} | {run.key for _ in range(5)}) == 2
    assert len(calls) == 1
    assert run.name.endswith(run.key) and make_run(load_config(None), "s", "co2", {"design.t1": 0.18}).name == run.name


def test_results_are_written_with_local_locks_while_a_client_is_active():
    """With a distributed Client alive in the process xarray would take a *distributed* lock for every
    netCDF operation (a scheduler round trip each); the study writes its own files with local locks."""
    from distributed import Client
    from xarray.backends.locks import get_dask_scheduler

    from slabtrack.study.store import local_write_locks

    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None):
        assert get_dask_scheduler() == "distributed"
        with local_write_locks():
            assert get_dask_scheduler() != "distributed"
        assert get_dask_scheduler() == "distributed"


def test_track_and_basis_built_once_per_process_serial(tmp_path, monkeypatch):
    """Serial simulate study: one track build and one modal-basis call for the basis task and all runs
    (counted, not timed); a second study in the same process builds nothing."""
    import slabtrack.dynamics.passage as dyn
    import slabtrack.modal.solve as solve

    counts = Counter()
    build, basis = dyn.build_track, solve.modal_basis
    monkeypatch.setattr(dyn, "build_track", lambda *a, **k: counts.update(["build_track"]) or build(*a, **k))
    monkeypatch.setattr(solve, "modal_basis", lambda *a, **k: counts.update(["modal_basis"]) or basis(*a, **k))
    cfg = _small_2d(tmp_path / "cache")
    runs = [make_run(cfg, "s", "simulate", {"simulation.seed": s}) for s in (1, 2, 3)]
    res = run_study(runs, tmp_path / "a", executor="serial")
    assert res.ok and res.bases_computed == 1 and len(res.computed) == 3
    assert set(res.run_cpu_s) == set(res.computed) and all(v > 0 for v in res.run_cpu_s.values())
    assert counts == {"build_track": 1, "modal_basis": 1}
    more = [make_run(cfg, "s", "simulate", {"simulation.seed": s}) for s in (4, 5)]
    assert run_study(more, tmp_path / "b", executor="serial").ok
    assert counts == {"build_track": 1, "modal_basis": 1}


def test_dask_workers_single_threaded_and_load_the_basis_once(tmp_path):
    """local_cluster (the cluster run_study starts): one BLAS/OpenMP/numba thread per worker, profiler
    off, glibc's malloc thresholds.  A simulate study on it: every worker builds the track / loads the basis at most once, a second
    study on the now warm workers loads nothing, and the results equal the serial ones."""
    from distributed import Client

    from slabtrack.study import local_cluster

    cfg = _small_2d(tmp_path / "cache")
    runs = [make_run(cfg, "s", "simulate", {"simulation.seed": s, "irregularity.track_class": c})
            for s in (1, 2) for c in ("A", "E")]
    with local_cluster(2, 1) as cluster, Client(cluster, set_as_default=False) as client:
        # no per-worker memory limit (a 0.11 m cracked-panel basis needs ≈ 10 GiB in one worker)
        assert all(w["memory_limit"] in (0, None) for w in client.scheduler_info()["workers"].values())
        for w in client.run(worker_settings).values():
            want = {v: os.environ.get(v, "1") for v in w["env"]}  # a variable set by the user wins
            assert w["env"] == want, w
            assert set(w["openblas"]) <= {int(want["OPENBLAS_NUM_THREADS"])}, w
            assert w["numba"] == int(want["NUMBA_NUM_THREADS"]) and w["profile"] is False, w
            # glibc's own malloc thresholds: distributed's 64 KiB trim threshold is not passed on (it
            # switches off the dynamic mmap threshold; executor.local_cluster) unless the user set one
            assert w["malloc_trim"] == os.environ.get("MALLOC_TRIM_THRESHOLD_"), w
        client.run(install_load_counters)
        res = run_study(runs, tmp_path / "dask", executor="dask", scheduler_address=cluster.scheduler_address)
        assert res.ok and len(res.computed) == 4 and res.bases_computed == 1
        assert set(res.run_cpu_s) == set(res.computed)
        first = client.run(install_load_counters)
        assert all(c["build_track"] <= 1 and c["modal_basis"] <= 1 for c in first.values()), first
        assert sum(c["modal_basis"] for c in first.values()) >= 1
        more = [make_run(cfg, "s", "simulate", {"simulation.seed": s}) for s in (3, 4, 5)]
        again = run_study(more, tmp_path / "dask2", executor="dask", scheduler_address=cluster.scheduler_address)
        assert again.ok and len(again.computed) == 3
        second = client.run(install_load_counters)
        for w, c in second.items():
            if first[w]["modal_basis"]:  # a worker that had loaded the basis re-used it
                assert c == first[w], (w, first, second)
            assert c["build_track"] <= 1 and c["modal_basis"] <= 1, second
    serial = run_study(runs[:1], tmp_path / "serial", executor="serial")
    a, b = read_netcdf(serial.path(runs[0])), read_netcdf(res.path(runs[0]))
    assert float(a["max_contact_force_ratio"]) == float(b["max_contact_force_ratio"])
    assert a.attrs["run_name"] == b.attrs["run_name"] == runs[0].name and b.attrs["run_key"] == runs[0].key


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
    cmd = [str(exe), "study", "--config", str(cfg_file), "--out", str(out), "--serial", "--json", "--allow-plugin-tasks"]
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


def test_basis_groups_follow_the_sections_the_basis_depends_on():
    """A cracked panel's basis depends on the RC model (``rc``) and the stress basis also on
    ``stress`` (its recovery points enter the cached extras); an uncracked passage depends on
    neither.  Runs that differ there get their own basis task, the others share one."""
    from slabtrack.study.executor import basis_group_of

    base = load_config(None)

    def groups(task, state, changes):
        return {basis_group_of(make_run(base, "g", task, {**c, "simulation.seed": 1}, options={"panel_state": state}))
                for c in changes}

    rc = [{"rc.equivalent_mass": v} for v in ("follows_thickness", "keep_mass")]
    assert len(groups("simulate", "uncracked", rc)) == 1
    assert len(groups("simulate", "cracked_long", rc)) == 2
    assert len(groups("stress", "cracked_long", rc)) == 2
    pts = [{"stress.points": v} for v in ("gauss", "nodes")]
    assert len(groups("stress", "uncracked", pts)) == 2
    assert len(groups("simulate", "uncracked", pts)) == 1


def test_run_key_ignores_execution_only_modal_fields():
    """Where the modal cache lives and which complex solver runs do not change a result, so they
    must not rename (and so invalidate) completed runs; a result-changing modal field must."""
    base = load_config(None)
    key = make_run(base, "k", "co2").key
    assert make_run(base.updated({"modal": {"cache_dir": "/elsewhere"}}), "k", "co2").key == key
    assert make_run(base.updated({"modal": {"complex_dense_max_modes": 123}}), "k", "co2").key == key
    assert make_run(base.updated({"modal": {"fmax": 900.0}}), "k", "co2").key != key
