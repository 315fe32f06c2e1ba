"""Benchmarks of the static EN 16432-2-style check and optimisation (docs/static_method.md).

Performance targets: one design check ≤ 2 ms; the 3-class optimisation ≤ 5 s; a 200 × 200 pass/fail
map per class ≤ 20 s.  Run: ``.venv/bin/python benchmarks/bench_static.py``.
"""

from __future__ import annotations

import time

from slabtrack.config import load_config
from slabtrack.static.chain import StaticChain
from slabtrack.static.check import check_design
from slabtrack.static.feasibility import axle_load_study, feasibility_map
from slabtrack.static.optimise import optimise_classes
from timing import best_time


def main() -> None:
    cfg = load_config()
    t = time.perf_counter()
    ch = StaticChain(cfg.static, cfg.materials, "C25/30", 17000.0)
    check_design(cfg, chain=ch)
    print(f"first design check incl. chain set-up (tables of M(L_s), slab kernel): {time.perf_counter() - t:.3f} s")
    print(f"one design check (warm chain): {best_time(lambda: check_design(cfg, chain=ch), 50) * 1e3:.3f} ms (target <= 2 ms)")
    print(f"one design check incl. StaticChain construction: "
          f"{best_time(lambda: check_design(cfg), 20) * 1e3:.3f} ms")
    t3 = best_time(lambda: optimise_classes(cfg, 17000.0), 3)
    print(f"3-class optimisation (17 t): {t3:.3f} s (target <= 5 s)")
    tm = best_time(lambda: feasibility_map(cfg, 17000.0, classes=("C25/30",), with_optima=False), 3)
    print(f"200 x 200 pass/fail map, one class: {tm:.3f} s (target <= 20 s)")
    tm3 = best_time(lambda: feasibility_map(cfg, 17000.0), 1)
    print(f"200 x 200 maps, 3 classes incl. their optima: {tm3:.3f} s")
    t7 = best_time(lambda: axle_load_study(cfg), 1)
    print(f"Fig. 7 axle-load study, 16 loads x 3 classes: {t7:.3f} s")


if __name__ == "__main__":
    main()
