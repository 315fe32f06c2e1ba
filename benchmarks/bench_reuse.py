"""Basis reuse on the reference model: a neighbouring design seeded from a cached basis vs its fresh basis.

    SLABTRACK_CACHE_DIR=EMPTY python benchmarks/bench_reuse.py [--element-size H] [--designs t1=0.20 ...]

1. the seed: the default design's stress setup with ``modal.reuse = "auto"`` (cold: stores the seeds);
2. per neighbour: its setup with reuse (timed; certificate and seed recorded) and with reuse off
   (fresh, timed); one passage each (class C, 250 km/h, seed 1) → real frequencies below fmax,
   contact-force maxima and stress maxima compared.  JSON on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np


def _setup(cfg):
    from slabtrack.stress import analysis

    analysis._SETUP.clear()
    t0 = time.perf_counter()
    track, rec, basis = analysis.stress_setup(cfg)
    return track, rec, basis, time.perf_counter() - t0


def _run(cfg):
    from slabtrack.dynamics.passage import run_passage
    from slabtrack.stress.analysis import field_from_passage

    track, rec, basis, t_setup = _setup(cfg)
    p = run_passage(cfg, "C", cfg.simulation.speed, 1, "uncracked", "3d", track_basis=(track, basis))
    f = field_from_passage(cfg, track, rec, basis, p, frames=0)
    s = f.summary()
    return {"setup_s": t_setup, "freq": basis.real_frequencies_hz, "contact": p.summary()["max_contact_force_ratio"],
            "stress": {k: float(s[k]) for k in ("max_moment_longitudinal_Nm_per_m", "max_moment_lateral_Nm_per_m",
                                               "max_principal_stress_Pa")},
            "reuse": basis.meta.get("reuse"), "fmax": cfg.modal.fmax,
            "time_real_s": basis.meta.get("time_real_s"), "time_complex_s": basis.meta.get("time_complex_s")}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-size", type=float, default=None)
    ap.add_argument("--designs", nargs="+", default=["t1=0.20"])
    a = ap.parse_args(argv)
    from slabtrack.config import load_config

    base = {} if a.element_size is None else {"track": {"mesh": {"element_size": a.element_size}}}
    out: dict = {}
    cfg = load_config(None, base | {"modal": {"reuse": "auto"}})
    *_, t = _setup(cfg)
    out["seed_setup_s"] = t
    print(json.dumps({"seed_setup_s": t}), flush=True)
    for d in a.designs:
        k, v = d.split("=")
        design = {k: float(v) if k in ("t1", "t2") else v}
        over = base | {"design": design}
        if k == "k_f":
            over = base | {"track": base.get("track", {}) | {"foundation": {"stiffness": float(v)}}}
        reused = _run(load_config(None, over | {"modal": {"reuse": "auto"}}))
        print(json.dumps({d: {k2: v2 for k2, v2 in reused.items() if k2 != "freq"}}, default=str), flush=True)
        np.save(Path(os.environ.get("SLABTRACK_CACHE_DIR", ".")) / f"reuse-{d}-freq.npy", reused["freq"])
        fresh = _run(load_config(None, over))
        n = int(np.count_nonzero(fresh["freq"] < fresh["fmax"]))
        ferr = np.abs(reused["freq"][:n] - fresh["freq"][:n]) / fresh["freq"][:n]
        out[d] = {
            "reused_setup_s": reused["setup_s"], "fresh_setup_s": fresh["setup_s"],
            "speedup_setup": fresh["setup_s"] / reused["setup_s"],
            "freq_max_rel_diff_below_fmax": float(ferr.max()), "n_below_fmax": n,
            "contact_rel_diff": abs(reused["contact"] - fresh["contact"]) / fresh["contact"],
            "stress_rel_diff": {key: abs(reused["stress"][key] - fresh["stress"][key]) / abs(fresh["stress"][key])
                                for key in fresh["stress"]},
            "reused": {k2: v2 for k2, v2 in reused.items() if k2 != "freq"},
            "fresh": {k2: v2 for k2, v2 in fresh.items() if k2 not in ("freq", "reuse")},
        }
        print(json.dumps({d: out[d]}, default=str), flush=True)
    print(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
