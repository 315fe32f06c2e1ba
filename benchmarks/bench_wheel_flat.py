"""Benchmark: a 3D passage with a wheel flat against a plain passage at the reference mesh (docs/dynamics.md,
"Wheel defects").

Each case runs in its own subprocess so that its wall time and peak resident memory (``resource.getrusage``,
children included: the modal workers) belong to it alone:

* ``plain`` — the default config, 3D model, class C, 250 km/h, seed 1;
* ``flat`` — the same with a rounded 50 mm flat on both wheels of the leading wheelset
  (``[[vehicle.wheel_defects]]``): modal cut-off and time step chosen automatically (5000 Hz).

Both the cold cost (the modal basis computed; a fresh cache folder per case) and the passage alone (the basis
cached) are reported, with P1/P2 of the flat run and the machine's float32 GEMM rate.  Heavy (the 5000 Hz
reference-mesh basis): run under the shared lock,
``flock /tmp/slabtrack-heavy.lock python benchmarks/bench_wheel_flat.py [--cache DIR] [--speed-kmh 250]``;
results go to benchmarks/RESULTS.md by hand.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from timing import gemm_rate

FLAT = {"type": "flat", "length": 0.05, "shape": "rounded", "wheelset": 1, "side": "both"}


def one(case: str, cache: str, speed_kmh: float) -> dict:
    """One case in this process: basis (cold or cached) and passage, timed separately."""
    from slabtrack.config import load_config
    from slabtrack.dynamics.impacts import impact_summary
    from slabtrack.dynamics.passage import defect_settings, run_passage, track_and_basis

    ov: dict = {"simulation": {"model": "3d"}, "modal": {"cache_dir": cache}}
    if case == "flat":
        ov["vehicle"] = {"wheel_defects": [FLAT]}
    cfg = load_config(overrides=ov)
    v = speed_kmh / 3.6
    t0 = time.perf_counter()
    tb = track_and_basis(cfg, "uncracked", "3d")
    t_basis = time.perf_counter() - t0
    t1 = time.perf_counter()
    p = run_passage(cfg, "C", v, 1, "uncracked", "3d", track_basis=tb, n_chunks=1)
    t_passage = time.perf_counter() - t1
    eff = defect_settings(cfg, v)
    out = {"case": case, "n_modes": p.n_modes, "fmax_hz": eff.modal.fmax, "time_step_s": eff.simulation.time_step,
           "n_steps": int(p.t.size - 1), "basis_s": round(t_basis, 2), "passage_s": round(t_passage, 2),
           "max_contact_force_ratio": p.summary()["max_contact_force_ratio"],
           "peak_rss_GiB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 3),
           "peak_rss_children_GiB": round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20, 3)}
    if case == "flat":
        imp = impact_summary(p)
        out |= {"p1_N": imp["p1_N"], "p2_N": imp["p2_N"], "n_impacts": len(imp["wheel_impacts"])}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--one", choices=("plain", "flat"))
    ap.add_argument("--cache", default=None, help="modal cache folder (default: a fresh temporary one: cold runs)")
    ap.add_argument("--speed-kmh", type=float, default=250.0)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.cache, args.speed_kmh)))
        return
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in ("plain", "flat"):
            cache = args.cache or str(Path(tmp) / case)
            for run in ("cold", "cached"):
                t = time.perf_counter()
                res = subprocess.run([sys.executable, __file__, "--one", case, "--cache", cache,
                                      "--speed-kmh", str(args.speed_kmh)], capture_output=True, text=True, check=True)
                row = json.loads(res.stdout.strip().splitlines()[-1])
                row |= {"run": run, "wall_s": round(time.perf_counter() - t, 2)}
                rows.append(row)
                print(json.dumps(row), flush=True)
    print(json.dumps({"gemm_float32_GFLOPs": round(gemm_rate(), 1), "runs": rows}, indent=1))


if __name__ == "__main__":
    main()
