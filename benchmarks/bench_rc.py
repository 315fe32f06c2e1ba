"""Benchmarks of the reinforced-concrete panel model (docs/rc_model.md).

Figure of interest: the Fig. 17 minimum-steel search over 5 bar diameters × the full spacing
range must take ≤ 1 s.  Run: ``.venv/bin/python benchmarks/bench_rc.py``.
"""

from __future__ import annotations

from slabtrack.config import load_config
from slabtrack.rc import check_panel, min_steel_search
from slabtrack.rc.min_steel import spacing_grid
from slabtrack.rc.parametric import cover_study, ratio_study, table9
from timing import best_time


def main() -> None:
    cfg = load_config()
    n_s = spacing_grid(cfg).size
    five = (0.008, 0.010, 0.012, 0.016, 0.020)
    min_steel_search(cfg, 9720.0, "full", bar_diameters=five)  # warm-up (imports, caches)
    for restraint in ("none", "full"):
        t = best_time(lambda r=restraint: min_steel_search(cfg, 9720.0, r, bar_diameters=five))
        print(f"fig17 min-steel search, 5 diameters x {n_s} spacings, {restraint} restraint: {t:.4f} s (target <= 1 s)")
    t = best_time(lambda: [min_steel_search(cfg, 9720.0, r) for r in ("none", "full")])
    print(f"fig17 both restraint cases, 6 diameters x {n_s} spacings: {t:.4f} s")
    print(f"check_panel (one design, full restraint): {best_time(lambda: check_panel(cfg, 9720.0, 'full', 'long')) * 1e3:.2f} ms")
    print(f"table9 (3 classes): {best_time(lambda: table9(cfg)) * 1e3:.2f} ms")
    print(f"cover study figs 13-14 (3 classes x 4 cases x 41 covers): {best_time(lambda: cover_study(cfg)):.4f} s")
    print(f"ratio study figs 15-16: {best_time(lambda: ratio_study(cfg)):.4f} s")


if __name__ == "__main__":
    main()
