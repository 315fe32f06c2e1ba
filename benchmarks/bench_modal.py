"""Benchmark of the modal analysis (issue 4): real + complex modal basis below fmax.

Cases (``--case``, default: all but the 0.11 m reference model, which is long):
* ``2d-regression``: spec §9.3 track (636 DOFs), dense path;
* ``2d``: the 2D beam variant of the default design (78 m);
* ``3d-0.22``: 3D model with 0.22 m shells (target ≤ 1 min);
* ``3d-0.11``: the reference 3D model, 0.11 m shells (target ≤ 10 min, peak memory ≤ 8 GiB).

Each case runs in a child process so that its peak memory (ru_maxrss) is its own.  Prints one line of
figures per case; ``--json`` prints them as JSON.  No cache is used (every run solves).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

CASES = ("2d-regression", "2d", "3d-0.22", "3d-0.11")


def run_case(case: str, fmax: float = 1000.0) -> dict:
    import numpy as np

    from slabtrack.config import load_config
    from slabtrack.modal import modal_basis

    t0 = time.perf_counter()
    cfg = load_config(None, {"modal": {"fmax": fmax}})
    if case == "2d-regression":
        from slabtrack.fe.track2d import build_regression_track2d

        model = build_regression_track2d()
    elif case == "2d":
        from slabtrack.fe.track2d import build_track2d

        model = build_track2d(cfg)
    else:
        from slabtrack.fe.track3d import build_track3d

        h = float(case.split("-")[1])
        cfg = cfg.updated({"track": {"mesh": {"element_size": h}}})
        model = build_track3d(cfg)
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    basis = modal_basis(model, cfg.modal, cache=False)
    t_modal = time.perf_counter() - t1
    meta = basis.meta
    slices = meta.get("slices", [])
    return {
        "case": case,
        "n_dofs": model.n_dofs,
        "build_s": round(t_build, 2),
        "n_real_modes": meta["n_real"],
        "sturm_count_real": meta["sturm_count"],
        "complete": meta["n_real"] == meta["sturm_count"],
        "n_complex_modes_stored": basis.n_modes,
        "n_eigenvalues_below_fmax": meta["n_eigenvalues_below_fmax"],
        "lowest_damped_hz": float(np.min(basis.lam.imag[basis.weight == 2]) / (2 * np.pi)) if basis.n_modes else None,
        "real_s": round(meta["time_real_s"], 2),
        "complex_s": round(meta["time_complex_s"], 2),
        "modal_total_s": round(t_modal, 2),
        "n_slices": len(slices),
        "factor_s": round(sum(s.get("time_factor_s", 0.0) for s in slices), 2),
        "lanczos_s": round(sum(s.get("time_lanczos_s", 0.0) for s in slices), 2),
        "backend": meta.get("backend") or (slices[0]["backend"] if slices else "dense"),
        "peak_rss_GiB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 2),
        # CPU seconds (all threads) beside the wall time: the machine is shared, wall time is inflated.
        "cpu_s": round(resource.getrusage(resource.RUSAGE_SELF).ru_utime + resource.getrusage(resource.RUSAGE_SELF).ru_stime, 1),
        "load_avg_1min": round(os.getloadavg()[0], 1),
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", choices=CASES)
    p.add_argument("--fmax", type=float, default=1000.0)
    p.add_argument("--json", action="store_true")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    cases = args.case or [c for c in CASES if c != "3d-0.11"]
    if args.child:
        print(json.dumps(run_case(cases[0], args.fmax)))
        return 0
    results = []
    for case in cases:
        cmd = [sys.executable, __file__, "--child", "--case", case, "--fmax", str(args.fmax)]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            res = {"case": case, "error": out.stderr.strip().splitlines()[-1] if out.stderr else "failed"}
        else:
            res = json.loads(out.stdout.strip().splitlines()[-1])
        results.append(res)
        if not args.json:
            print(", ".join(f"{k}={v}" for k, v in res.items()), flush=True)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
