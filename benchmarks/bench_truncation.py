"""Modal truncation of the contact forces on the 2D model: change of max/min/std of F/P_0 with the static
correction and with 1.5 × fmax (``slabtrack.dynamics.passage.truncation_check``), class C, 250 and 300 km/h,
seeds 1–5 (psd scaling).  Run under the shared lock (three modal bases of the 78 m 2D model):
``flock /tmp/slabtrack-heavy.lock python benchmarks/bench_truncation.py``."""

from __future__ import annotations

import json

import numpy as np

from slabtrack.config import load_config
from slabtrack.dynamics.passage import truncation_check


def main() -> None:
    cfg = load_config()
    out = {}
    for v in (250.0, 300.0):
        rows = [truncation_check(cfg, "C", v / 3.6, seed, "uncracked", "2d") for seed in range(1, 6)]
        agg = {}
        for name in rows[0]["variants"]:
            ch = np.array([[r["variants"][name]["relative_change"][k] for k in
                            ("max_contact_force_ratio", "min_contact_force_ratio", "std_contact_force_ratio")]
                           for r in rows])
            agg[name] = {"mean_change_max_min_std": ch.mean(axis=0).tolist(), "max_abs_change": np.abs(ch).max(axis=0).tolist(),
                         "n_modes": rows[0]["variants"][name]["n_modes"]}
        out[f"{v:g} km/h"] = agg
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
