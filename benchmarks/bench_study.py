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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speed", type=float, default=250.0, help="km/h")
    ap.add_argument("--time-step", type=float, default=1.0e-5, help="s (1e-5: the convergence-study step)")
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
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
