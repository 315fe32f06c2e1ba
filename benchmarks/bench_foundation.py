"""Benchmark of the non-uniform support (docs/fe_model.md, Non-uniform support, Dead weight, Settlement).

Builds the reference track (``--element-size``, default 0.22 m) with a uniform bed, a lognormal random
field (CoV 0.3) and a 2 m void under a rail seat, and prints the build times, the factorisation of K,
the dead-weight state (solve, recovery, bed pressure) and the dead-weight panel moments over the void.
Results go to benchmarks/RESULTS.md by hand.  ``python benchmarks/bench_foundation.py [--element-size H]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-size", type=float, default=0.22)
    args = ap.parse_args()
    from slabtrack.config import load_config
    from slabtrack.fe.foundation_loads import static_factorisation
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.stress.recovery import shell_recovery
    from slabtrack.stress.static_cases import dead_weight_case

    cases = {
        "uniform": {},
        "field_cov0.3": {"field": {"cov": 0.3, "correlation_length_x": 10.0, "correlation_length_y": 2.0, "seed": 1}},
        # 2 m under the rail seat at x = 38.675 m (y = +0.75 m), in the middle shell panel
        "void_2m": {"voids": [{"x_min": 37.675, "x_max": 39.675, "y_min": 0.45, "y_max": 1.05}]},
    }
    out = {}
    for name, fnd in cases.items():
        cfg = load_config(None, {"track": {"mesh": {"element_size": args.element_size}, "foundation": fnd}})
        t0 = time.perf_counter()
        m = build_track3d(cfg)
        row = {"n_dofs": int(m.n_dofs), "build_s": time.perf_counter() - t0}
        if name != "uniform":
            rec = shell_recovery(m)
            t0 = time.perf_counter()
            lu = static_factorisation(m)
            row["factor_s"] = time.perf_counter() - t0
            row["factor_nnz"] = int(lu.L.nnz + lu.U.nnz)
            t0 = time.perf_counter()
            c = dead_weight_case(m, cfg.vehicle.gravity, rec, tuple(cfg.track.foundation.voids), settlement=cfg)
            row["dead_weight_s"] = time.perf_counter() - t0
            panel = rec.point_panel >= 0
            row["dead_weight_panel_max_abs_Mxx_Myy_Nm_per_m"] = np.abs(c.resultants[panel][:, 3:5]).max(axis=0).tolist()
            row["summary"] = c.summary()
        out[name] = row
        print(name, json.dumps(row, default=float))


if __name__ == "__main__":
    main()
