"""Benchmark of the 3D FE track builder (docs/fe_model.md): DOFs, assembly time, peak memory.

Run: ``.venv/bin/python benchmarks/bench_fe.py [--sizes 0.22,0.11]``.  Each size is built in a fresh
subprocess so that the peak resident memory (``resource.getrusage``) belongs to that build alone."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def _one(size: float) -> dict:
    import resource

    import numpy as np
    import scipy.sparse.linalg as sla

    from slabtrack.config import load_config
    from slabtrack.fe.track3d import build_track3d, estimate_track3d

    cfg = load_config(None, {"track": {"mesh": {"element_size": size}}})
    est = estimate_track3d(cfg)
    t0 = time.perf_counter()
    model = build_track3d(cfg)
    t_build = time.perf_counter() - t0
    rss_build = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    out = {
        "element_size": size,
        "n_dofs": model.n_dofs,
        "n_full_dofs": model.parts.sizes["n_full_dofs"],
        "n_shell_dofs": model.parts.sizes["n_shell_dofs"],
        "n_shell_elements": model.parts.sizes["n_shell_elements"],
        "nnz_K": int(model.K.nnz),
        "assembly_s": t_build,
        "peak_rss_after_build_bytes": rss_build,
        "estimate_total_bytes": est["bytes_total"],
    }
    # static wheel load P0 = 83.876 kN on rail 0 above the middle seat of the shell zone
    rail = model.rails[0]
    seats = model.parts.pads.seat_x
    x0, x1 = model.parts.layout.shell_x
    mid = seats[np.argmin(np.abs(seats - 0.5 * (x0 + x1)))]
    i = int(np.argmin(np.abs(rail.x - mid)))
    f = np.zeros(model.n_dofs)
    f[rail.w_dofs[i]] = 83.876e3
    t0 = time.perf_counter()
    q = sla.splu(model.K.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}).solve(f)
    out["static_solve_s"] = time.perf_counter() - t0
    out["rail_deflection_mm"] = float(q[rail.w_dofs[i]] * 1e3)
    out["peak_rss_bytes"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="0.22,0.11")
    ap.add_argument("--one", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one is not None:
        print(json.dumps(_one(args.one)))
        return
    for s in (float(v) for v in args.sizes.split(",")):
        res = subprocess.run([sys.executable, __file__, "--one", str(s)], capture_output=True, text=True, check=True)
        r = json.loads(res.stdout.strip().splitlines()[-1])
        print(f"element size {r['element_size']} m: {r['n_dofs']} reduced DOFs ({r['n_shell_dofs']} shell DOFs, "
              f"{r['n_shell_elements']} shell elements), nnz(K) {r['nnz_K']}")
        print(f"  assembly {r['assembly_s']:.2f} s; peak RSS after build {r['peak_rss_after_build_bytes'] / 2**30:.2f} GiB "
              f"(estimate {r['estimate_total_bytes'] / 2**30:.2f} GiB incl. factorisation)")
        print(f"  static P0 on rail: deflection {r['rail_deflection_mm']:.4f} mm; spsolve {r['static_solve_s']:.1f} s; "
              f"peak RSS {r['peak_rss_bytes'] / 2**30:.2f} GiB")


if __name__ == "__main__":
    main()
