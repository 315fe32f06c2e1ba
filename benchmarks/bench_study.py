"""Study benchmark (issue 7): a 50-run study on a Dask LocalCluster with 2 workers vs the same study
serially, measured in one run.  Target: speed-up ≥ 1.7×.

The task is real and CPU-bound: 50 vehicle passages on the 2D track (track classes A–E × seeds 1–10,
250 km/h, time step 1e-5 s, the quick-mode layout of 72 rail seats).  The modal basis is computed
once before timing (shared by every run, cached on disk), so every executor times the same 50
passages.  The serial process is warm (track and basis already in memory); the Dask study is timed
twice on one LocalCluster: with cold workers (each imports slabtrack and loads the basis) and again
with warm workers; the cluster start-up is timed separately.  CPU seconds (this process and its
reaped children, i.e. the Dask workers) are printed too: on a shared machine the wall times depend on
the other load, the CPU seconds show that both executors did the same work.

    .venv/bin/python benchmarks/bench_study.py [--runs 50] [--workers 2]
"""

from __future__ import annotations

import argparse
import logging
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

from slabtrack.config import load_config
from slabtrack.study import basis_simulate, make_run, run_study

CLASSES = ("A", "B", "C", "D", "E")


def _runs(cfg, n: int):
    return [make_run(cfg, "bench", "simulate", {"irregularity.track_class": CLASSES[k % 5], "simulation.seed": 1 + k // 5})
            for k in range(n)]


def _cpu() -> tuple[float, float]:
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime


def _serial_only(out: str, runs_file: str) -> None:
    """Child process: the serial study (its own session), prints wall and CPU seconds as JSON."""
    import json

    from slabtrack.study import RunSpec

    runs = [RunSpec(**r) for r in json.loads(Path(runs_file).read_text())]
    basis_simulate(load_config(None, runs[0].config))  # warm process, as in the in-process mode
    t0, c0 = time.perf_counter(), _cpu()
    res = run_study(runs, out, executor="serial")
    c1 = _cpu()
    assert res.ok, res.failed
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": (c1[0] - c0[0]) + (c1[1] - c0[1]),
                      "per_run": sum(res.run_times_s.values()) / len(runs)}))


def isolated(runs, tmp: Path, workers: int) -> dict[str, float]:
    """Serial study, Dask scheduler and each worker in their own session (own scheduling group).

    The kernel's autogroup scheduler shares the CPU per session: on a machine busy with other
    sessions, processes started from one session share one fair share, so in-process workers cannot
    show their parallelism.  Separate sessions give each process one share — the proportions of an
    idle machine (serial: one core; two workers: two cores).  This also exercises the
    ``scheduler_address`` path (an existing cluster)."""
    import json
    import subprocess
    import sys

    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    runs_file = tmp / "runs.json"
    runs_file.write_text(json.dumps([r.to_dict() for r in runs]))
    out = subprocess.run([sys.executable, __file__, "--serial-only", str(tmp / "iso_serial"), str(runs_file)],
                         capture_output=True, text=True, env=env, start_new_session=True, check=True)
    ser = json.loads(out.stdout.strip().splitlines()[-1])
    sched_file = tmp / "scheduler.json"
    dask_exe = str(Path(sys.executable).with_name("dask"))
    procs = [subprocess.Popen([dask_exe, "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                               "--dashboard-address", ":0"], env=env, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for _ in range(workers):
            procs.append(subprocess.Popen([dask_exe, "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--no-dashboard"], env=env, start_new_session=True,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address) as c:
            c.wait_for_workers(workers, timeout=120)
        t0 = time.perf_counter()
        cold = run_study(runs, tmp / "iso_cold", executor="dask", scheduler_address=address)
        t_cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        warm = run_study(runs, tmp / "iso_warm", executor="dask", scheduler_address=address)
        t_warm = time.perf_counter() - t0
        assert cold.ok and warm.ok, (cold.failed, warm.failed)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    return {"serial": ser["wall"], "serial_cpu": ser["cpu"], "cold": t_cold, "warm": t_warm}


def main(argv: list[str] | None = None) -> None:
    argv = list(argv if argv is not None else [])
    if argv[:1] == ["--serial-only"]:
        _serial_only(argv[1], argv[2])
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speed", type=float, default=250.0, help="km/h")
    ap.add_argument("--time-step", type=float, default=1.0e-5, help="s (1e-5: the convergence-study step)")
    ap.add_argument("--no-isolated", action="store_true", help="skip the separate-session measurement")
    args = ap.parse_args(argv if argv is not None else [])
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        cfg = load_config(None, {
            "simulation": {"model": "2d", "speed": args.speed / 3.6, "time_step": args.time_step},
            "track": {"layout": {"n_seats": 72, "shell_panels": 3}},
            "modal": {"cache_dir": str(tmp / "modal_cache")},
        })
        runs = _runs(cfg, args.runs)
        t0 = time.perf_counter()
        basis_simulate(cfg)  # fills the shared on-disk modal cache (not timed below)
        t_basis = time.perf_counter() - t0
        load0 = os.getloadavg()[0]

        from distributed import LocalCluster

        cpu0 = _cpu()
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        cold = run_study(runs, tmp / "dask_cold", executor="dask", scheduler_address=cluster.scheduler_address)
        t_cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        warm = run_study(runs, tmp / "dask_warm", executor="dask", scheduler_address=cluster.scheduler_address)
        t_warm = time.perf_counter() - t0
        cluster.close()
        cpu1 = _cpu()
        load1 = os.getloadavg()[0]
        t0 = time.perf_counter()
        ser = run_study(runs, tmp / "serial", executor="serial")
        t_serial = time.perf_counter() - t0
        cpu2 = _cpu()
        load2 = os.getloadavg()[0]
        assert ser.ok and cold.ok and warm.ok, (ser.failed, cold.failed, warm.failed)
        per_run = sum(ser.run_times_s.values()) / len(runs)
        cpu_dask = (cpu1[0] - cpu0[0]) + (cpu1[1] - cpu0[1])
        cpu_serial = (cpu2[0] - cpu1[0]) + (cpu2[1] - cpu1[1])
        print(f"study of {len(runs)} runs (2D passages, 72 seats, {args.speed:g} km/h, h = {args.time_step:g} s); "
              f"modal basis once: {t_basis:.1f} s")
        print(f"  mean task time (serial):              {per_run:8.2f} s")
        print(f"  serial (process already warm):        {t_serial:8.1f} s wall, {cpu_serial:7.1f} s CPU")
        print(f"  LocalCluster {args.workers}×1 start-up:            {t_start:8.1f} s")
        print(f"  dask, cold workers (imports, basis):  {t_cold:8.1f} s wall")
        print(f"  dask, warm workers (same study again):{t_warm:8.1f} s wall   "
              f"(dask total {cpu_dask:.1f} s CPU for both)")
        print(f"  speed-up, start-up + cold workers:    {t_serial / (t_start + t_cold):8.2f}×   (target ≥ 1.7×)")
        print(f"  speed-up, warm workers:               {t_serial / t_warm:8.2f}×")
        print(f"  load average (1 min) before / after dask / after serial: {load0:.1f} / {load1:.1f} / {load2:.1f}"
              f" on {os.cpu_count()} CPUs")
        if not args.no_isolated:
            iso = isolated(runs, tmp, args.workers)
            print("  each process in its own session (scheduling group; see isolated()):")
            print(f"    serial:                             {iso['serial']:8.1f} s wall, {iso['serial_cpu']:7.1f} s CPU")
            print(f"    dask scheduler + {args.workers} workers, cold:     {iso['cold']:8.1f} s wall")
            print(f"    dask scheduler + {args.workers} workers, warm:     {iso['warm']:8.1f} s wall")
            print(f"    speed-up cold / warm:               {iso['serial'] / iso['cold']:8.2f}× / "
                  f"{iso['serial'] / iso['warm']:.2f}×   (target ≥ 1.7×)")
            print(f"    load average (1 min) now: {os.getloadavg()[0]:.1f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
