"""Fault tests of the results store (docs/user_guide.md, "The results store"): a study killed with
SIGKILL during a run, during a netCDF write and during the manifest write resumes with 0 runs lost,
0 corrupt files accepted and the finished files untouched (same inode and mtime); a truncated finished
file is recomputed; a second study on the same folder refuses at once while the first completes.

Independent reference: the file system itself (inode/mtime of the files, the netCDF library's own
reading of every file), not our manifest.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slabtrack.cli import main
from slabtrack.io.results import verify_netcdf
from slabtrack.study import RUNS_FOLDER
from slabtrack.study.store import LOCK_FILE, MANIFEST, manifest_status

TESTS_DIR = Path(__file__).parent
N_RUNS = 5


def slow_task(config, delay: float = 0.0):
    """A run that takes ``delay`` s; its value is a closed form of the input (t1 + t2)."""
    time.sleep(delay)
    return {"value": config.design.t1 + config.design.t2}


def _install_fault() -> None:
    """In the study subprocess (``SLABTRACK_TEST_FAULT``): stop inside the chosen write, after
    writing half of it, and tell the test through a marker file, so that it kills us right there."""
    fault = os.environ.get("SLABTRACK_TEST_FAULT")
    marker = os.environ.get("SLABTRACK_TEST_MARKER")
    if not fault or not marker:
        return
    count = {"n": 0}

    def stall(path: Path) -> None:
        data = Path(path).read_bytes()
        Path(path).write_bytes(data[: len(data) // 2])  # a half-written temporary
        Path(marker).write_text(str(path))
        time.sleep(60)

    if fault == "netcdf":
        import xarray as xr

        original = xr.Dataset.to_netcdf

        def to_netcdf(self, path=None, *args, **kwargs):
            out = original(self, path, *args, **kwargs)
            count["n"] += 1
            if count["n"] == 3:  # the third run file
                stall(path)
            return out

        xr.Dataset.to_netcdf = to_netcdf
    elif fault == "manifest":
        import slabtrack.io.atomic as atomic
        import slabtrack.study.store as store

        original_write = atomic.write_atomic

        def write_text(target, text):
            def writer(p):
                p.write_text(text, encoding="utf-8")
                count["n"] += 1
                if count["n"] == 2 and Path(target).name == MANIFEST:  # the final manifest
                    stall(p)
            return original_write(target, writer)

        store.write_text_atomic = write_text


_install_fault()


def _config(tmp_path: Path, delay: float) -> Path:
    p = tmp_path / "study.toml"
    t1 = ", ".join(f"{0.10 + 0.01 * i:.2f}" for i in range(N_RUNS))
    p.write_text("[[study.sweeps]]\nname = 'f'\ntask = 'test_study_faults:slow_task'\n"
                 f"parameters = {{ 'design.t1' = [{t1}] }}\noptions = {{ delay = {delay} }}\n")
    return p


def _cmd(cfg: Path, out: Path) -> list[str]:
    exe = Path(sys.executable).with_name("slabtrack")
    return [str(exe), "study", "--config", str(cfg), "--out", str(out), "--serial", "--json",
            "--allow-plugin-tasks"]


def _env(**extra: str) -> dict[str, str]:
    path = os.pathsep.join([str(TESTS_DIR), *sys.path])
    return {**os.environ, "PYTHONPATH": path, **extra}


def _files(out: Path) -> dict[str, tuple[int, int]]:
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / RUNS_FOLDER).glob("*.nc")}


def _kill_when(proc: subprocess.Popen, ready, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if ready():
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the study ended before the fault"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()


def _resume_and_check(cfg: Path, out: Path, before: dict[str, tuple[int, int]], capsys) -> dict:
    assert manifest_status(out) in ("interrupted", None)  # the killed study left no "running"
    assert main(["study", "--config", str(cfg), "--out", str(out), "--serial", "--json",
                 "--allow-plugin-tasks"]) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    after = _files(out)
    assert len(after) == N_RUNS and summary["n_failed"] == 0                       # 0 runs lost
    assert all(verify_netcdf(out / RUNS_FOLDER / n) is None for n in after)          # 0 corrupt accepted
    assert {n: after[n] for n in before} == before                                   # finished untouched
    assert summary["n_skipped"] == len(before)
    assert not list((out / RUNS_FOLDER).glob(".*.tmp"))                               # no temporaries left
    doc = json.loads((out / MANIFEST).read_text())
    assert doc["status"] == "complete" and all(r["sha256"] for r in doc["runs"])
    return {"summary": summary, "stderr": cap.err}


def test_sigkill_during_a_run_resumes(tmp_path, capsys):
    cfg, out = _config(tmp_path, 0.4), tmp_path / "out"
    proc = subprocess.Popen(_cmd(cfg, out), env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _kill_when(proc, lambda: (out / RUNS_FOLDER).is_dir() and len(_files(out)) >= 2)
    before = _files(out)
    assert 2 <= len(before) < N_RUNS
    assert manifest_status(out) == "interrupted"
    res = _resume_and_check(cfg, out, before, capsys)
    assert "stale lock" in res["stderr"]  # the dead writer's lock was taken over, with a warning


@pytest.mark.parametrize("fault", ["netcdf", "manifest"])
def test_sigkill_during_a_write_resumes(tmp_path, capsys, fault):
    cfg, out = _config(tmp_path, 0.0), tmp_path / "out"
    marker = tmp_path / "marker"
    proc = subprocess.Popen(_cmd(cfg, out), env=_env(SLABTRACK_TEST_FAULT=fault, SLABTRACK_TEST_MARKER=str(marker)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _kill_when(proc, marker.exists)
    half_written = Path(marker.read_text())
    assert half_written.name.startswith(".") and half_written.name.endswith(".tmp")  # never the target
    before = _files(out)
    assert len(before) == (2 if fault == "netcdf" else N_RUNS)
    _resume_and_check(cfg, out, before, capsys)
    assert not half_written.exists()


def test_truncated_finished_file_is_listed_corrupt_and_recomputed(tmp_path, capsys):
    cfg, out = _config(tmp_path, 0.0), tmp_path / "out"
    args = ["study", "--config", str(cfg), "--out", str(out), "--serial", "--json", "--allow-plugin-tasks"]
    assert main(args) == 0
    capsys.readouterr()
    files = sorted((out / RUNS_FOLDER).glob("*.nc"))
    victim, garbage, empty = files[0], files[1], files[2]
    victim.write_bytes(victim.read_bytes()[:200])
    garbage.write_bytes(os.urandom(garbage.stat().st_size))
    empty.write_bytes(b"")
    before = {k: v for k, v in _files(out).items() if k not in {victim.name, garbage.name, empty.name}}
    # results: the corrupt runs are listed as such, one warning line, exit 0; --strict: exit 2
    assert main(["results", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    rows = json.loads(cap.out)
    assert sorted(r["name"] for r in rows if r["status"] == "corrupt") == sorted(
        p.stem for p in (victim, garbage, empty))
    assert [ln for ln in cap.err.splitlines() if ln.startswith("warning:")] == cap.err.strip().splitlines()
    assert len(cap.err.strip().splitlines()) == 1
    assert main(["results", str(out), "--strict"]) == 2
    assert capsys.readouterr().err.startswith("error: DIR")
    # study: the three are recomputed (and said so), the others untouched
    assert main(args) == 0
    cap = capsys.readouterr()
    summary = json.loads(cap.out)
    assert sorted(summary["recomputed_corrupt"]) == sorted(p.stem for p in (victim, garbage, empty))
    assert summary["n_computed"] == 3 and summary["n_skipped"] == N_RUNS - 3
    assert {k: v for k, v in _files(out).items() if k in before} == before
    assert all(verify_netcdf(p) is None for p in files)


def test_damaged_attributes_are_corrupt(tmp_path, capsys):
    """A run file whose params_json attribute is damaged: listed as corrupt, not a crash."""
    import xarray as xr

    cfg, out = _config(tmp_path, 0.0), tmp_path / "out"
    assert main(["study", "--config", str(cfg), "--out", str(out), "--serial", "--json", "--allow-plugin-tasks"]) == 0
    capsys.readouterr()
    f = sorted((out / RUNS_FOLDER).glob("*.nc"))[0]
    with xr.open_dataset(f) as ds:
        ds = ds.load()
    ds.attrs["params_json"] = "{not json"
    ds.to_netcdf(f)
    assert main(["results", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["status"] for r in rows].count("corrupt") == 1


def test_second_study_on_the_same_folder_refuses_and_the_first_completes(tmp_path, capsys):
    cfg, out = _config(tmp_path, 0.3), tmp_path / "out"
    proc = subprocess.Popen(_cmd(cfg, out), env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not ((out / LOCK_FILE).exists() and (out / LOCK_FILE).read_text()):
            time.sleep(0.02)
        t0 = time.monotonic()
        code = main(["study", "--config", str(cfg), "--out", str(out), "--serial", "--allow-plugin-tasks"])
        err = capsys.readouterr().err
        assert code == 2 and time.monotonic() - t0 < 5                     # refuses at once
        assert err.startswith("error: --out:") and f"PID {proc.pid}" in err and "--wait" in err
        stdout, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    first = json.loads(stdout)
    assert first["n_failed"] == 0 and first["n_computed"] == N_RUNS         # no run of the first failed
    assert manifest_status(out) == "complete"
    # --wait: a second study waits for the first instead, then finds everything done
    proc = subprocess.Popen(_cmd(cfg, tmp_path / "out2"), env=_env(), stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        lock = tmp_path / "out2" / LOCK_FILE
        while time.monotonic() < deadline and not (lock.exists() and lock.read_text()):
            time.sleep(0.02)
        assert main(["study", "--config", str(cfg), "--out", str(tmp_path / "out2"), "--serial", "--json",
                     "--allow-plugin-tasks", "--wait"]) == 0
        second = json.loads(capsys.readouterr().out)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert second["n_skipped"] == N_RUNS and second["n_computed"] == 0


# ------------------------------------------------------------------ a folder belongs to one study
def _study_args(cfg: Path, out: Path, *extra: str) -> list[str]:
    return ["study", "--config", str(cfg), "--out", str(out), "--serial", "--json", "--allow-plugin-tasks", *extra]


def _other_config(tmp_path: Path) -> Path:
    """Study B: the same sweep over other thicknesses (a different plan)."""
    p = tmp_path / "other.toml"
    p.write_text("[[study.sweeps]]\nname = 'g'\ntask = 'test_study_faults:slow_task'\n"
                 "parameters = { 'design.t1' = [0.30, 0.31] }\n")
    return p


def _manifest(out: Path) -> dict:
    return json.loads((out / MANIFEST).read_text())


def test_second_study_into_a_finished_folder_is_refused_append_and_overwrite(tmp_path, capsys):
    """Study A finishes in a folder; study B (another plan) is refused with one line and A's runs and
    manifest are untouched; --append keeps both (manifests merged, both resumable); --overwrite moves
    the folder aside in one rename (its runs and manifest intact there) and starts afresh.
    Reference: the file system (inodes, mtimes, the bytes of study.json), not our own bookkeeping."""
    cfg_a, cfg_b, out = _config(tmp_path, 0.0), _other_config(tmp_path), tmp_path / "out"
    assert main(_study_args(cfg_a, out)) == 0
    capsys.readouterr()
    files_a, manifest_a = _files(out), (out / MANIFEST).read_bytes()
    # refused: one error line, exit 2, nothing changed (A's files and manifest byte for byte)
    assert main(_study_args(cfg_b, out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --out:") and "--append" in err[0] and "--overwrite" in err[0]
    assert _files(out) == files_a and (out / MANIFEST).read_bytes() == manifest_a
    # --append: both kept, manifests merged; each study resumes from the merged folder
    assert main(_study_args(cfg_b, out, "--append")) == 0
    assert json.loads(capsys.readouterr().out)["n_computed"] == 2
    doc = _manifest(out)
    assert len(doc["plans"]) == 2 and len(doc["runs"]) == N_RUNS + 2 and all(r["sha256"] for r in doc["runs"])
    assert {k: v for k, v in _files(out).items() if k in files_a} == files_a and len(_files(out)) == N_RUNS + 2
    for cfg, n in ((cfg_a, N_RUNS), (cfg_b, 2)):
        assert main(_study_args(cfg, out)) == 0
        summary = json.loads(capsys.readouterr().out)
        assert summary["n_skipped"] == n and summary["n_computed"] == 0
        assert len(_manifest(out)["runs"]) == N_RUNS + 2  # 0 manifests lost
    merged = (out / MANIFEST).read_bytes()
    before = _files(out)
    # --overwrite: the folder moved aside whole, a fresh one for the new plan
    cfg_c = tmp_path / "c.toml"
    cfg_c.write_text(cfg_b.read_text().replace("[0.30, 0.31]", "[0.40]"))
    assert main(_study_args(cfg_c, out, "--overwrite")) == 0
    cap = capsys.readouterr()
    aside = [p for p in tmp_path.iterdir() if p.name.startswith("out.replaced-")]
    assert len(aside) == 1 and "moved to" in cap.err
    assert _files(aside[0]) == before and (aside[0] / MANIFEST).read_bytes() == merged
    assert len(_files(out)) == 1 and len(_manifest(out)["runs"]) == 1
    # another command's output is not written into a study's folder
    assert main(["export-vtk", "--out", str(out), "--element-size", "0.5"]) == 2
    assert "holds the 1 runs of a study" in capsys.readouterr().err
    assert main(_study_args(cfg_a, out, "--overwrite", "--append")) == 2
    assert capsys.readouterr().err.startswith("error: --overwrite:")


def test_library_refuses_another_plan(tmp_path):
    """run_study itself (not only the CLI) refuses a folder holding another plan's runs."""
    from slabtrack.config import load_config
    from slabtrack.errors import SlabtrackInputError
    from slabtrack.study import expand_study, run_study

    a = expand_study(load_config(_config(tmp_path, 0.0)), allow_plugin_tasks=True)
    b = expand_study(load_config(_other_config(tmp_path)), allow_plugin_tasks=True)
    assert run_study(a, tmp_path / "o", executor="serial").ok
    with pytest.raises(SlabtrackInputError, match="another study"):
        run_study(b, tmp_path / "o", executor="serial")
    assert run_study(b, tmp_path / "o", executor="serial", existing="append").ok
    assert len(_manifest(tmp_path / "o")["runs"]) == N_RUNS + 2


# ------------------------------------------------------------------------------- full disk
def big_task(config, n: int = 40000):
    """A run of ``n`` float64 values (320 kB by default), each t1 + t2 (a closed form of the input)."""
    import numpy as np

    return {"value": np.full(n, config.design.t1 + config.design.t2)}


def _full_disk_on(monkeypatch, nth: int) -> dict:
    """From the ``nth`` netCDF write on, the writer puts half its bytes in the temporary and fails as a
    full disk does (ENOSPC): the injected failure of a size-limited file system."""
    import errno

    import xarray as xr

    original = xr.Dataset.to_netcdf
    state = {"n": 0, "full": True}

    def to_netcdf(self, path=None, *args, **kwargs):
        state["n"] += 1
        if state["full"] and state["n"] >= nth:
            original(self, path, *args, **kwargs)
            Path(path).write_bytes(Path(path).read_bytes()[: Path(path).stat().st_size // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(self, path, *args, **kwargs)

    monkeypatch.setattr(xr.Dataset, "to_netcdf", to_netcdf)
    return state


def _check_full_disk_stop(code: int, err: str, out: Path, n_done: int) -> None:
    lines = err.strip().splitlines()
    errors = [ln for ln in lines if ln.startswith("error:")]
    assert code == 2 and len(errors) == 1 and "Traceback" not in err
    assert str(out / RUNS_FOLDER) in errors[0] and ".tmp" not in errors[0]          # names the run file
    assert "No space left on device" in errors[0] and "free space" in errors[0]
    assert len(_files(out)) == n_done                                                # the finished ones kept
    assert not list((out / RUNS_FOLDER).glob(".*.tmp"))                               # no partial file
    assert all(verify_netcdf(p) is None for p in (out / RUNS_FOLDER).glob("*.nc"))   # 0 corrupt accepted
    assert manifest_status(out) == "interrupted"


def test_full_disk_while_writing_a_run_stops_and_resumes(tmp_path, capsys, monkeypatch):
    """ENOSPC on the third run file: one line naming it, the two finished runs kept, no partial file;
    once space is free the resume computes the other three and leaves the two untouched."""
    cfg, out = _config(tmp_path, 0.0), tmp_path / "out"
    state = _full_disk_on(monkeypatch, 3)
    code = main(_study_args(cfg, out))
    cap = capsys.readouterr()
    _check_full_disk_stop(code, cap.err, out, 2)
    before = _files(out)
    state["full"] = False  # space freed
    _resume_and_check(cfg, out, before, capsys)


def test_full_disk_while_writing_a_cache_entry(tmp_path, capsys, monkeypatch):
    """ENOSPC while the modal basis is stored in the cache: one line naming the cache file (not a
    temporary), no entry left that a later run would load, and the rerun computes and stores it."""
    import errno

    import numpy as np

    cache = tmp_path / "cache"
    monkeypatch.setenv("SLABTRACK_CACHE_DIR", str(cache))
    original = np.savez

    def savez(fh, **arrays):
        original(fh, **arrays)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez", savez)
    assert main(["--quiet", "modes", "--regression", "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {cache}/modal-") and ".npz: No space left" in err[0]
    assert not list(cache.glob("modal-*.npz")) and not list(cache.glob(".*.tmp"))
    monkeypatch.setattr(np, "savez", original)
    assert main(["modes", "--regression", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cache_hit"] is False and len(list(cache.glob("modal-*.npz"))) == 1
    assert main(["modes", "--regression", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cache_hit"] is True


def test_full_disk_error_names_the_target():
    """The atomic writer reports a full disk against the file the user asked for, whatever the writing
    library raised (errno ENOSPC here)."""
    import errno

    from slabtrack.io.atomic import is_disk_full, write_atomic

    def writer(p):
        p.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")

    target = Path("/tmp") / f"slabtrack-full-{os.getpid()}" / "report.md"
    with pytest.raises(OSError) as info:
        write_atomic(target, writer)
    assert is_disk_full(info.value) and info.value.filename == str(target)
    assert not target.exists() and not list(target.parent.glob(".*.tmp"))
    target.mkdir()  # a folder where the file should go: the error names the file, not the temporary
    with pytest.raises(OSError) as info:
        write_atomic(target, lambda p: p.write_text("x"))
    assert info.value.filename == str(target) and not list(target.parent.glob(".*.tmp"))
    target.rmdir()
    target.parent.rmdir()


@pytest.fixture
def small_fs(tmp_path):
    """A 1 MiB tmpfs where the test may mount one (root in a container that allows it), else skip."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mnt)],
                                           capture_output=True).returncode != 0:
        pytest.skip("cannot mount a size-limited file system here (the injected failure tests the same path)")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_full_disk_on_a_real_small_file_system(tmp_path, small_fs, capsys):
    """A real ENOSPC (netCDF reports it as 'NetCDF: HDF error'): one line naming the run file, no
    partial file; after the file system is grown the resume completes with every run verified."""
    cfg = tmp_path / "big.toml"
    t1 = ", ".join(f"{0.10 + 0.01 * i:.2f}" for i in range(N_RUNS))
    cfg.write_text("[[study.sweeps]]\nname = 'b'\ntask = 'test_study_faults:big_task'\n"
                   f"parameters = {{ 'design.t1' = [{t1}] }}\n")
    out = small_fs / "out"
    code = main(_study_args(cfg, out))
    cap = capsys.readouterr()
    n_done = len(_files(out))
    assert 0 < n_done < N_RUNS
    _check_full_disk_stop(code, cap.err, out, n_done)
    before = _files(out)
    assert subprocess.run(["mount", "-o", "remount,size=16m", str(small_fs)]).returncode == 0  # space freed
    _resume_and_check(cfg, out, before, capsys)


# --------------------------------------------------------------------------- a lost Dask worker
def dying_task(config, log: str = "", victim: float = -1.0, poison: float = -1.0):
    """Kills its own Dask worker process (SIGKILL, as the OOM killer would): the ``victim`` run on its
    first attempt only, the ``poison`` run on every attempt; ``log`` records each death (one PID a line).
    Otherwise its value is the closed form t1 + t2."""
    t1 = round(config.design.t1, 6)
    log_path = Path(log)
    deaths = log_path.read_text().split() if log_path.exists() else []
    if t1 == poison or (t1 == victim and not any(d.startswith(f"{t1}:") for d in deaths)):
        with open(log_path, "a") as fh:
            fh.write(f"{t1}:{os.getpid()}\n")
        os.kill(os.getpid(), signal.SIGKILL)
    return {"value": config.design.t1 + config.design.t2}


def _dying_config(tmp_path: Path, losses: int) -> Path:
    p = tmp_path / "dying.toml"
    t1 = ", ".join(f"{0.10 + 0.01 * i:.2f}" for i in range(N_RUNS))
    p.write_text(f"[study]\nn_workers = 2\nmax_worker_losses = {losses}\n[[study.sweeps]]\nname = 'd'\n"
                 f"task = 'test_study_faults:dying_task'\nparameters = {{ 'design.t1' = [{t1}] }}\n"
                 f"options = {{ log = '{tmp_path / 'deaths.log'}', victim = 0.11, poison = 0.13 }}\n")
    return p


def _check_store(out: Path, n_done: int) -> dict:
    """Every run stored once, every file whole, the manifest consistent with the folder."""
    doc = _manifest(out)
    names = [r["name"] for r in doc["runs"]]
    files = _files(out)
    assert len(names) == len(set(names)) == N_RUNS
    done = {r["name"] for r in doc["runs"] if r["status"] == "done"}
    assert len(done) == n_done and {f"{n}.nc" for n in done} == set(files)          # each key stored once
    assert all(verify_netcdf(out / RUNS_FOLDER / n) is None for n in files)          # 0 corrupt
    assert all(r["sha256"] for r in doc["runs"] if r["status"] == "done")
    return doc


@pytest.mark.slow  # ≈ 20 s: a cluster start and up to four worker restarts
def test_lost_worker_is_retried_and_a_poison_run_reported(tmp_path, capsys):
    """On a 2-worker LocalCluster the victim run kills its worker once (retried on a worker, stored
    once), the poison run kills it on every attempt (at most 1 + max_worker_losses deaths — the scheduler
    also counts a death of a worker the run was only assigned to — then reported failed with the reason);
    the other runs finish on the remaining workers: 0 runs lost."""
    cfg, out = _dying_config(tmp_path, 2), tmp_path / "out"
    code = main(["study", "--config", str(cfg), "--out", str(out), "--json", "--allow-plugin-tasks"])
    summary = json.loads(capsys.readouterr().out)
    deaths = (tmp_path / "deaths.log").read_text().split()
    assert code == 1 and summary["n_computed"] == N_RUNS - 1 and summary["n_failed"] == 1
    assert [d.split(":")[0] for d in deaths].count("0.11") == 1                        # killed once, retried
    assert 1 <= [d.split(":")[0] for d in deaths].count("0.13") <= 3                   # ≤ 1 + max_worker_losses
    (reason,) = summary["failed"].values()
    assert "lost" in reason and "KilledWorker" in reason
    doc = _check_store(out, N_RUNS - 1)
    assert doc["status"] == "failed" and [r["error"] for r in doc["runs"] if r["status"] == "failed"] == [reason]


def test_lost_worker_in_batches_on_a_kept_client(tmp_path):
    """The design's batches (one client kept for all, each batch appended to the folder): a worker
    lost in the first batch is replaced, the second batch runs on the cluster, nothing is stored twice."""
    from distributed import Client

    from slabtrack.config import load_config
    from slabtrack.study import expand_study, run_study
    from slabtrack.study.cluster import local_cluster

    runs = expand_study(load_config(_dying_config(tmp_path, 1)), allow_plugin_tasks=True)
    good = [r for r in runs if round(r.config["design"]["t1"], 6) != 0.13]
    cluster = local_cluster(2, 1, max_worker_losses=1)
    client = Client(cluster, set_as_default=False)
    try:
        first = run_study(good[:2], tmp_path / "out", executor="dask", client=client, existing="append")
        second = run_study(good[2:], tmp_path / "out", executor="dask", client=client, existing="append")
    finally:
        client.close()
        cluster.close()
    assert first.ok and second.ok and len(first.computed) == 2 and len(second.computed) == len(good) - 2
    assert (tmp_path / "deaths.log").read_text().split()[0].startswith("0.11:")
    files = _files(tmp_path / "out")
    assert len(files) == len(good) and all(verify_netcdf(tmp_path / "out" / RUNS_FOLDER / n) is None for n in files)
    assert len(_manifest(tmp_path / "out")["runs"]) == len(good)
