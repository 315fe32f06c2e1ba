"""Study benchmark (docs/user_guide.md, Studies on Dask): a 50-run study on a Dask LocalCluster with 2 workers vs the same study
serially, measured in one run.  Target: speed-up ≥ 1.7×.

The task is real and CPU-bound: 50 vehicle passages on the 2D track (track classes A–E × seeds 1–10,
250 km/h, time step 1e-5 s, the quick-mode layout of 72 rail seats).  The modal basis is computed
once before timing (shared by every run, cached on disk), so every executor times the same 50
passages.  The serial process is warm (track and basis already in memory); the Dask study runs on
the cluster ``run_study`` itself starts (:func:`slabtrack.study.local_cluster`), timed twice: with
cold workers (each imports slabtrack and loads the basis) and again with the now warm workers; the
cluster start-up is timed separately and counted in the cold speed-up.

CPU seconds are accounted per executor: this process (client, scheduler, result files) plus every
live or reaped child process (the Dask workers).  On a shared machine wall times depend on the other
load; the CPU seconds per run show the executor overhead directly: ``overhead = CPU per run − task
CPU per run`` (the task CPU is measured by the thread that ran each task).  On an idle machine with
2 cores the Dask wall time is ≈ CPU / 2.

    .venv/bin/python benchmarks/bench_study.py [--runs 50] [--workers 2] [--time-step 2.5e-6] [--no-isolated]
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from slabtrack.config import load_config
from slabtrack.study import local_cluster, make_run, run_study
from slabtrack.study.tasks import basis_simulate

CLASSES = ("A", "B", "C", "D", "E")


def _runs(cfg, n: int):
    return [make_run(cfg, "bench", "simulate", {"irregularity.track_class": CLASSES[k % 5], "simulation.seed": 1 + k // 5})
            for k in range(n)]


def tree_cpu() -> float:
    """CPU seconds (user + system) of this process, its reaped children and its live descendants."""
    import psutil

    me = psutil.Process()
    t = me.cpu_times()
    total = t.user + t.system + t.children_user + t.children_system
    for child in me.children(recursive=True):
        try:
            c = child.cpu_times()
        except psutil.Error:
            continue
        total += c.user + c.system
    return total


class Phase:
    """Wall and CPU seconds of one timed block (``with Phase() as p: ...``)."""

    def __enter__(self) -> Phase:
        self.cpu0, self.t0 = tree_cpu(), time.perf_counter()
        return self

    def __exit__(self, *exc) -> None:
        self.wall, self.cpu = time.perf_counter() - self.t0, tree_cpu() - self.cpu0


def _row(label: str, wall: float, cpu: float, n: int, task_cpu: float | None) -> str:
    task = f"{task_cpu / n:6.3f}" if task_cpu is not None else "     –"
    over = f"{(cpu - task_cpu) / n:6.3f}" if task_cpu is not None else "     –"
    return f"  {label:38s} {wall:8.1f} {cpu:8.1f} {cpu / n:9.3f} {task}   {over}"


def _serial_only(out: str, runs_file: str) -> None:
    """Child process: the serial study (its own session), prints wall and CPU seconds as JSON."""
    import json

    from slabtrack.study import RunSpec

    runs = [RunSpec(**r) for r in json.loads(Path(runs_file).read_text())]
    basis_simulate(load_config(None, runs[0].config))  # warm process, as in the in-process mode
    with Phase() as p:
        res = run_study(runs, out, executor="serial")
    assert res.ok, res.failed
    print(json.dumps({"wall": p.wall, "cpu": p.cpu, "task_cpu": sum(res.run_cpu_s.values()),
                      "per_run": sum(res.run_times_s.values()) / len(runs)}))


def isolated(runs, tmp: Path, workers: int) -> dict[str, float]:
    """Serial study, Dask scheduler and each worker in their own session (own scheduling group).

    The kernel's autogroup scheduler shares the CPU per session: on a machine busy with other
    sessions, processes started from one session share one fair share, so in-process workers cannot
    show their parallelism.  Separate sessions give each process one share — the proportions of an
    idle machine (serial: one core; two workers: two cores).  This also exercises the
    ``scheduler_address`` path (an existing cluster); scheduler and workers get the settings of
    ``local_cluster`` through ``DASK_*`` environment variables (how an external cluster is configured)."""
    import json
    import subprocess
    import sys

    from slabtrack.study import QUIET_CLUSTER_CONFIG

    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    for key, value in QUIET_CLUSTER_CONFIG.items():  # distributed.admin.tick.interval → DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL
        env["DASK_" + "__".join(part.upper().replace("-", "_") for part in key.split("."))] = str(value)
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

        with Client(address, set_as_default=False) as c:
            c.wait_for_workers(workers, timeout=120)
        with Phase() as cold_p:
            cold = run_study(runs, tmp / "iso_cold", executor="dask", scheduler_address=address)
        with Phase() as warm_p:
            warm = run_study(runs, tmp / "iso_warm", executor="dask", scheduler_address=address)
        assert cold.ok and warm.ok, (cold.failed, warm.failed)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    return {"serial": ser["wall"], "serial_cpu": ser["cpu"], "serial_task_cpu": ser["task_cpu"],
            "cold": cold_p.wall, "cold_cpu": cold_p.cpu, "cold_task_cpu": sum(cold.run_cpu_s.values()),
            "warm": warm_p.wall, "warm_cpu": warm_p.cpu, "warm_task_cpu": sum(warm.run_cpu_s.values())}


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
    args = ap.parse_args(argv)
    n = args.runs
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    try:
        cfg = load_config(None, {
            "simulation": {"model": "2d", "speed": args.speed / 3.6, "time_step": args.time_step},
            "track": {"layout": {"n_seats": 72, "shell_panels": 3}},
            "modal": {"cache_dir": str(tmp / "modal_cache")},
        })
        runs = _runs(cfg, n)
        t0 = time.perf_counter()
        basis_simulate(cfg)  # fills the shared on-disk modal cache (not timed below)
        t_basis = time.perf_counter() - t0
        load0 = os.getloadavg()[0]

        with Phase() as start:
            cluster = local_cluster(args.workers, 1)
        try:
            with Phase() as cold_p:
                cold = run_study(runs, tmp / "dask_cold", executor="dask", scheduler_address=cluster.scheduler_address)
            with Phase() as warm_p:
                warm = run_study(runs, tmp / "dask_warm", executor="dask", scheduler_address=cluster.scheduler_address)
        finally:
            cluster.close()
        load1 = os.getloadavg()[0]
        with Phase() as ser_p:
            ser = run_study(runs, tmp / "serial", executor="serial")
        load2 = os.getloadavg()[0]
        assert ser.ok and cold.ok and warm.ok, (ser.failed, cold.failed, warm.failed)
        task = {k: sum(r.run_cpu_s.values()) for k, r in (("serial", ser), ("cold", cold), ("warm", warm))}
        per_run = sum(ser.run_times_s.values()) / n
        sp_cold = ser_p.wall / (start.wall + cold_p.wall)
        sp_warm = ser_p.wall / warm_p.wall

        print(f"study of {n} runs (2D passages, 72 seats, {args.speed:g} km/h, h = {args.time_step:g} s); "
              f"modal basis once before timing: {t_basis:.1f} s; mean task wall time (serial) {per_run:.2f} s")
        print(f"  {'':38s} {'wall s':>8s} {'CPU s':>8s} {'CPU s/run':>9s} {'task':>6s}   {'overhead':>6s}  (CPU s/run)")
        print(_row("serial (process warm)", ser_p.wall, ser_p.cpu, n, task["serial"]))
        print(_row(f"LocalCluster {args.workers}×1 start-up", start.wall, start.cpu, n, None))
        print(_row("dask, cold workers", cold_p.wall, cold_p.cpu, n, task["cold"]))
        print(_row("dask, warm workers (same study again)", warm_p.wall, warm_p.cpu, n, task["warm"]))
        print(f"  speed-up cold (start-up + cold study): {sp_cold:5.2f}×   (target ≥ 1.7×; "
              f"{ser_p.wall / cold_p.wall:.2f}× without the start-up)")
        print(f"  speed-up warm:                         {sp_warm:5.2f}×")
        cores = min(args.workers, os.cpu_count() or 1)
        print(f"  speed-up implied by the CPU seconds on an idle machine (Dask wall = CPU / {cores}): "
              f"cold {ser_p.cpu / ((start.cpu + cold_p.cpu) / cores):.2f}×, warm {ser_p.cpu / (warm_p.cpu / cores):.2f}×")
        print(f"  load average (1 min) before / after dask / after serial: {load0:.1f} / {load1:.1f} / {load2:.1f}"
              f" on {os.cpu_count()} CPUs")
        if not args.no_isolated:
            iso = isolated(runs, tmp, args.workers)
            print("  each process in its own session (scheduling group; see isolated()):")
            print(_row("serial", iso["serial"], iso["serial_cpu"], n, iso["serial_task_cpu"]))
            print(_row(f"dask scheduler + {args.workers} workers, cold", iso["cold"], iso["cold_cpu"], n,
                       iso["cold_task_cpu"]))
            print(_row(f"dask scheduler + {args.workers} workers, warm", iso["warm"], iso["warm_cpu"], n,
                       iso["warm_task_cpu"]))
            print(f"  speed-up cold / warm: {iso['serial'] / iso['cold']:.2f}× / {iso['serial'] / iso['warm']:.2f}×"
                  f"   (target ≥ 1.7×)")
            print(f"  load average (1 min) now: {os.getloadavg()[0]:.1f}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
