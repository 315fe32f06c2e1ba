"""Study benchmark (issue 7): a 50-run study on a Dask LocalCluster with 2 workers vs the same study
serially, measured in one run.  Target: speed-up ≥ 1.7×.

The task is real and CPU-bound: 50 vehicle passages on the 2D track (track classes A–E × seeds 1–10,
250 km/h, the quick-mode layout of 72 rail seats).  The modal basis is computed once before timing
(it is shared by every run and cached on disk), so both executors time the same 50 passages; the Dask
time includes starting the LocalCluster.

    .venv/bin/python benchmarks/bench_study.py [--runs 50] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from slabtrack.config import load_config
from slabtrack.study import make_run, run_study

CLASSES = ("A", "B", "C", "D", "E")


def _runs(cfg, n: int):
    runs = []
    for k in range(n):
        params = {"irregularity.track_class": CLASSES[k % 5], "simulation.seed": 1 + k // 5}
        runs.append(make_run(cfg, "bench", "simulate", params))
    return runs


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
        from slabtrack.study import basis_simulate

        basis_simulate(cfg)  # warm the shared modal cache (not timed below)
        t_basis = time.perf_counter() - t0

        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        ser = run_study(runs, tmp / "serial", executor="serial")
        t_serial = time.perf_counter() - t0
        t0 = time.perf_counter()
        par = run_study(runs, tmp / "dask", executor="dask", n_workers=args.workers, threads_per_worker=1)
        t_dask = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
        assert ser.ok and par.ok, (ser.failed, par.failed)
        per_run = sum(ser.run_times_s.values()) / len(runs)
        print(f"study of {len(runs)} runs (2D passages, 72 seats, 250 km/h); modal basis once: {t_basis:.1f} s")
        print(f"  mean task time (serial): {per_run:.2f} s")
        print(f"  serial:                    {t_serial:8.1f} s")
        print(f"  dask LocalCluster {args.workers}×1:     {t_dask:8.1f} s (incl. cluster start-up)")
        print(f"  speed-up:                  {t_serial / t_dask:8.2f}×   (target ≥ 1.7×)")
        print(f"  load average before/after: {load0:.1f} / {load1:.1f} on {os.cpu_count()} CPUs "
              "(other processes compete for the cores)")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
