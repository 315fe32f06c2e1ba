"""Convergence of the contact-force statistics with the modal cut-off, with and without the static
correction of the truncated modes (docs/dynamics.md, "Modal truncation").

    python benchmarks/bench_truncation_convergence.py N_SEATS SPEED_KMH SEEDS FMAX_LIST
    e.g. python benchmarks/bench_truncation_convergence.py 24 300 1,2,3 1000,1500,2000,3000,4000

2D model with ``N_SEATS`` seats (1 shell panel below 60 seats, else 3: the quick reproduction's 72-seat
model), class C, uncracked, psd scaling; h = min(2·10⁻⁵ s, 0.1 / fmax).  Prints max/min/std of F/P₀ per
seed for every cut-off, without and with the correction.  The 24-seat cases take seconds; the
72-seat model above 2000 Hz belongs under the shared lock.
"""

from __future__ import annotations

import sys
import time

from slabtrack.config import load_config
from slabtrack.dynamics.passage import run_passage


def main(argv: list[str]) -> int:
    n_seats, v = int(argv[0]), float(argv[1]) / 3.6
    seeds = [int(s) for s in argv[2].split(",")]
    for f in (float(x) for x in argv[3].split(",")):
        for sc in (False, True):
            cfg = load_config(overrides={
                "track": {"layout": {"n_seats": n_seats, "shell_panels": 1 if n_seats < 60 else 3}},
                "modal": {"fmax": f, "static_correction": sc},
                "simulation": {"model": "2d", "time_step": min(2e-5, 0.1 / f)}})
            t0 = time.time()
            rows, p = [], None
            for s in seeds:
                p = run_passage(cfg, "C", v, s, "uncracked", "2d", n_chunks=1)
                su = p.summary()
                rows.append((su["max_contact_force_ratio"], su["min_contact_force_ratio"], su["std_contact_force_ratio"]))
            print(f"fmax {f:g} static_correction {sc} modes {p.n_modes}: "
                  + "  ".join(f"{a:.4f}/{b:.4f}/{c:.4f}" for a, b, c in rows), f"({time.time() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
