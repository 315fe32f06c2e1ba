"""Benchmark of ``slabtrack design`` (CO2-optimal design under dynamic constraints, docs/design.md).

Runs the design on the real 3D model (quick: the study-size model) for a config, and prints the wall
time, the number of design points (one modal basis each per bed modulus) and passages, and the time
per evaluation.  Results go to benchmarks/RESULTS.md by hand.  Heavy: run under the shared lock,
``flock /tmp/slabtrack-heavy.lock python benchmarks/bench_design.py --config FILE --out DIR [--quick]``.

``--surrogate`` replaces the 3D model by a closed-form response (the one of tests/test_design.py) to
count the evaluations the search needs for a config without computing any basis.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from timing import gemm_rate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--config", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--surrogate", action="store_true")
    args = ap.parse_args()
    from slabtrack.config import load_config
    from slabtrack.design.evaluate import FunctionEvaluator
    from slabtrack.design.optimise import run_design
    from slabtrack.report.design import write_design_report

    cfg = load_config(args.config)
    kw = {}
    if args.surrogate:
        import sys

        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests.test_design import surrogate

        kw = {"evaluator": FunctionEvaluator(surrogate), "reference_evaluator": FunctionEvaluator(surrogate)}
    rate = gemm_rate()
    t0 = time.perf_counter()
    res = run_design(cfg, args.out, quick=args.quick, **kw)
    wall = time.perf_counter() - t0
    write_design_report(res, args.out, config_path=args.config)
    ev = res.meta.get("evaluations") or {}
    print(json.dumps({"gemm_float32_GFLOPs": round(rate, 1), "wall_time_s": round(wall, 1),
                      "search_wall_time_s": round(res.meta["search_wall_time_s"], 1),
                      "evaluations": ev, "feasible": res.feasible,
                      "summary": [{k: s[k] for k in ("concrete_class", "t1_m", "t2_m", "co2_total_kg_per_m",
                                                     "governing", "n_evaluations")} for s in res.summary()]},
                     indent=1, default=str))


if __name__ == "__main__":
    main()
