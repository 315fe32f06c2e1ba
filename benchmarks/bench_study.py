"""Study benchmark (issue 7): a 50-run study on a Dask LocalCluster with 2 workers vs the same study
serially, measured in one run.  Target: speed-up ≥ 1.7×.

The task is real and CPU-bound: 50 vehicle passages on the 2D track (track classes A–E × seeds 1–10,
250 km/h, the quick-mode layout of 72 rail seats).  The modal basis is computed once before timing
(it is shared by every run and cached on disk), so both executors time the same 50 passages.  The
LocalCluster start-up is timed separately and reported both ways.  CPU seconds (this process and its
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
    args = ap.parse_args(argv if argv is not None else [])
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        cfg = load_config(None, {
            "simulation": {"model": "2d", "speed": 250 / 3.6},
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
        par = run_study(runs, tmp / "dask", executor="dask", scheduler_address=cluster.scheduler_address)
        t_dask = time.perf_counter() - t0
        cluster.close()
        cpu1 = _cpu()
        load1 = os.getloadavg()[0]
        t0 = time.perf_counter()
        ser = run_study(runs, tmp / "serial", executor="serial")
        t_serial = time.perf_counter() - t0
        cpu2 = _cpu()
        load2 = os.getloadavg()[0]
        assert ser.ok and par.ok, (ser.failed, par.failed)
        per_run = sum(ser.run_times_s.values()) / len(runs)
        cpu_dask = (cpu1[0] - cpu0[0]) + (cpu1[1] - cpu0[1])
        cpu_serial = (cpu2[0] - cpu1[0]) + (cpu2[1] - cpu1[1])
        print(f"study of {len(runs)} runs (2D passages, 72 seats, 250 km/h); modal basis once: {t_basis:.1f} s")
        print(f"  mean task time (serial):         {per_run:8.2f} s")
        print(f"  serial:                          {t_serial:8.1f} s wall, {cpu_serial:7.1f} s CPU")
        print(f"  dask LocalCluster {args.workers}×1, start-up: {t_start:8.1f} s")
        print(f"  dask LocalCluster {args.workers}×1, study:    {t_dask:8.1f} s wall, {cpu_dask:7.1f} s CPU "
              "(client + workers, incl. start-up)")
        print(f"  speed-up incl. start-up:         {t_serial / (t_dask + t_start):8.2f}×   (target ≥ 1.7×)")
        print(f"  speed-up excl. start-up:         {t_serial / t_dask:8.2f}×")
        print(f"  load average (1 min) before / after dask / after serial: {load0:.1f} / {load1:.1f} / {load2:.1f}"
              f" on {os.cpu_count()} CPUs")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
