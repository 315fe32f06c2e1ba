"""Tables 6–7 per-cell criterion from the finished contact runs of a reproduction's store (also while it
still runs, or when some other section is incomplete).

    python benchmarks/tables67_from_store.py DIR [--n-small 5]

Per cell (speed, panel state, class) of the 3D 5-realisation set: std/mean of the maxima (ddof = 1), the
paper's value, the ratio, and the 90 % range of the ratio of two independent 5-realisation estimates — from
the cell's own large sample where it has ≥ 2 × 5 runs (3D for class C uncracked, else the 2D cell), else the
Gumbel pivot — the same rule as the report (`slabtrack.report.dynamics`)."""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import xarray as xr

from slabtrack import paper, statistics
from slabtrack.types import PANEL_STATES

PATTERN = re.compile(r"contact__track-class-(?P<cls>[A-E])__speed-(?P<v>[\d.]+)__seed-(?P<seed>\d+)__panel-state-"
                     r"(?P<state>[a-z-]+)__model-(?P<model>2d|3d)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path)
    ap.add_argument("--n-small", type=int, default=5)
    a = ap.parse_args()
    cells: dict[tuple, dict[int, float]] = defaultdict(dict)
    for f in sorted((a.dir / "runs").glob("contact__*.nc")):
        m = PATTERN.match(f.name)
        if m is None:
            continue
        with xr.open_dataset(f) as d:
            mx = float(d["max_ratio"].values)
        v = round(float(m["v"]) * 3.6)
        cells[(m["model"], v, m["state"].replace("-", "_"), m["cls"])][int(m["seed"])] = mx
    n = a.n_small
    count = defaultdict(lambda: [0, 0, 0])
    print("| speed | cell | n (3D) | ours | paper | ours/paper | range | from | inside | ±30 % |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for v in (250, 300):
        table = paper.SPREAD_TABLES[float(v)]
        for cls in "ABCDE":
            for s in PANEL_STATES:
                small = [cells[("3d", v, s, cls)].get(k) for k in range(1, n + 1)]
                if any(x is None for x in small):
                    continue
                x = np.array(small)
                ours = x.std(ddof=1) / x.mean()
                ref = table[cls][PANEL_STATES.index(s)]
                big3 = list(cells[("3d", v, s, cls)].values())
                big2 = list(cells[("2d", v, s, cls)].values())
                big, src = (big3, "3D") if len(big3) >= 2 * n else (big2, "2D") if len(big2) >= 2 * n else (None, "")
                if big is not None:
                    lo, hi = statistics.ratio_range_from_sample(big, n=n)
                    src = f"{src} large sample, n = {len(big)}"
                else:
                    lo, hi = statistics.ratio_of_two_estimates_range(n)
                    src = "Gumbel pivot"
                r = ours / ref
                inside, near = lo <= r <= hi, abs(r - 1) <= 0.3
                c = count[v]
                c[0] += 1
                c[1] += inside
                c[2] += near
                print(f"| {v} | {cls}, {s} | {len(big3)} | {ours:.4f} | {ref:.4f} | {r:.2f} | {lo:.2f}–{hi:.2f} | {src} | "
                      f"{'yes' if inside else 'NO'} | {'yes' if near else 'no'} |")
    for v, (cells_n, inside, near) in sorted(count.items()):
        print(f"{v} km/h: {inside}/{cells_n} inside the range, {near}/{cells_n} within ±30 %")


if __name__ == "__main__":
    main()
