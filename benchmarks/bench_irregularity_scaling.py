"""Large-sample contact-force statistics on the 2D model: is the spread of the maxima set by the per-sample
irregularity scaling?  (docs/dynamics.md, "Irregularity scaling".)

For each cell (speed, track class, uncracked panel) and each scaling mode, ``--seeds`` passages with seeds
1 … n (the same seeds in every cell and mode; the random draws of one seed are the same in every mode, so
the modes differ only by the scaling).  Rows are appended to ``--out`` (CSV; a rerun skips rows already
there), then the analysis prints:

* the correlation (Pearson and Spearman) of the per-sample scale factor of the ``sample`` mode,
  class SD / own SD, with F_max − P_0 — the claimed cause of the too large spread;
* per cell and mode: the mean of F_max/P_0 and std/mean of the maxima over all seeds, each with its
  90 % interval (:mod:`slabtrack.statistics`), and the change of the mean between the modes;
* the coverage of the 5-realisation intervals of :mod:`slabtrack.statistics` (and of the plain
  bootstrap and the normal-theory χ² interval for comparison), estimated by drawing subsets of 5 of the
  large sample and counting how often the interval holds the large-sample value.

Run (heavy: ≈ 6 s per 2D passage; under the shared lock):
``flock /tmp/slabtrack-heavy.lock python benchmarks/bench_irregularity_scaling.py --seeds 50``
``python benchmarks/bench_irregularity_scaling.py --analyse-only`` (no passages).
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

DEFAULT_OUT = Path(__file__).with_name("data") / "irregularity_scaling_2d.csv"
FIELDS = ["scaling", "speed_kmh", "track_class", "panel_state", "seed", "max_ratio", "min_ratio", "std_ratio",
          "scale_factor", "realised_sd_m", "target_sd_m", "wall_time_s"]


def _done(path: Path) -> set[tuple]:
    if not path.is_file():
        return set()
    with path.open() as fh:
        return {(r["scaling"], float(r["speed_kmh"]), r["track_class"], r["panel_state"], int(r["seed"]))
                for r in csv.DictReader(fh)}


def run(cells: list[tuple[float, str]], modes: list[str], seeds: int, out: Path, states: tuple[str, ...] = ("uncracked",)) -> None:
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import run_passage, track_and_basis

    base = load_config()
    done = _done(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    new = not out.is_file()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for state, mode in [(s, m) for s in states for m in modes]:
            cfg = base.updated({"irregularity": {"scaling": mode}})
            tb = track_and_basis(cfg, state, "2d")
            for v, cls in cells:
                for seed in range(1, seeds + 1):
                    if (mode, float(v), cls, state, seed) in done:
                        continue
                    t0 = time.perf_counter()
                    p = run_passage(cfg, cls, v / 3.6, seed, state, "2d", track_basis=tb, n_chunks=1)
                    s = p.summary()
                    meta = p.inputs["irregularity_meta"]
                    w.writerow({"scaling": mode, "speed_kmh": v, "track_class": cls, "panel_state": state,
                                "seed": seed, "max_ratio": s["max_contact_force_ratio"],
                                "min_ratio": s["min_contact_force_ratio"], "std_ratio": s["std_contact_force_ratio"],
                                "scale_factor": meta["scale_factor"][0], "realised_sd_m": meta["realised_sd_m"][0],
                                "target_sd_m": p.inputs["irregularity_sd_m"],
                                "wall_time_s": round(time.perf_counter() - t0, 3)})
                    fh.flush()


def load(out: Path) -> list[dict]:
    with out.open() as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("speed_kmh", "max_ratio", "min_ratio", "std_ratio", "scale_factor", "realised_sd_m", "target_sd_m",
                  "wall_time_s"):
            r[k] = float(r[k])
        r["seed"] = int(r["seed"])
    return rows


def analyse(rows: list[dict], n_small: int = 5, n_draws: int = 4000) -> dict:
    from scipy.stats import pearsonr, spearmanr

    from slabtrack import statistics as st

    cells = sorted({(r["speed_kmh"], r["track_class"], r["panel_state"]) for r in rows})
    report: dict = {"cells": []}
    rng = np.random.default_rng(12345)
    for cell in cells:
        by_mode = {}
        for mode in ("sample", "psd", "long"):
            rs = sorted((r for r in rows if (r["speed_kmh"], r["track_class"], r["panel_state"]) == cell
                         and r["scaling"] == mode), key=lambda r: r["seed"])
            if rs:
                by_mode[mode] = rs
        entry: dict = {"speed_kmh": cell[0], "track_class": cell[1], "panel_state": cell[2], "modes": {}}
        for mode, rs in by_mode.items():
            m = np.array([r["max_ratio"] for r in rs])
            cv = st.std_over_mean(m)
            e = {"n": int(m.size), "mean_max_ratio": float(m.mean()),
                 "mean_max_ratio_ci90": list(st.mean_interval(m)),
                 "std_over_mean": cv, "std_over_mean_ci90": list(st.std_over_mean_interval(m)),
                 "realised_sd_cv": float(np.std([r["realised_sd_m"] for r in rs], ddof=1)
                                         / np.mean([r["realised_sd_m"] for r in rs]))}
            if mode == "sample":
                f = np.array([r["scale_factor"] for r in rs])
                e["scale_factor_cv"] = float(np.std(f, ddof=1) / np.mean(f))
                e["pearson_scale_factor_vs_Fmax_minus_P0"] = float(pearsonr(f, m - 1.0)[0])
                e["spearman_scale_factor_vs_Fmax_minus_P0"] = float(spearmanr(f, m - 1.0)[0])
            # coverage of the 5-realisation intervals against the large-sample value
            if m.size >= 20:
                cov = {"pivot_cv": 0, "pivot_mean": 0, "bootstrap_cv": 0, "chi2_cv": 0}
                ratios = []
                for _ in range(n_draws):
                    idx = rng.choice(m.size, 2 * n_small, replace=False)
                    a, b = m[idx[:n_small]], m[idx[n_small:]]
                    lo, hi = st.std_over_mean_interval(a)
                    cov["pivot_cv"] += lo <= cv <= hi
                    lo, hi = st.mean_interval(a)
                    cov["pivot_mean"] += lo <= m.mean() <= hi
                    lo, hi = st.bootstrap_std_over_mean_interval(a, rng=rng, n_boot=400)
                    cov["bootstrap_cv"] += lo <= cv <= hi
                    lo, hi = st.std_over_mean_interval(a, family="normal")
                    cov["chi2_cv"] += lo <= cv <= hi
                    ratios.append(st.std_over_mean(a) / st.std_over_mean(b))
                e["coverage_90"] = {k: v / n_draws for k, v in cov.items()}
                e["ratio_two_5_estimates_90"] = [float(np.quantile(ratios, 0.05)), float(np.quantile(ratios, 0.95))]
                e["ratio_two_5_estimates_90_pivot"] = list(st.ratio_of_two_estimates_range(n_small))
            entry["modes"][mode] = e
        if "sample" in by_mode and "psd" in by_mode:
            entry["mean_change_psd_vs_sample"] = (entry["modes"]["psd"]["mean_max_ratio"]
                                                  / entry["modes"]["sample"]["mean_max_ratio"] - 1.0)
        report["cells"].append(entry)
    report["wall_time_per_passage_s"] = float(np.median([r["wall_time_s"] for r in rows]))
    return report


def tables_6_7_criterion(rows: list[dict], study_runs_csv: Path, n_small: int = 5, scaling: str = "psd") -> list[dict]:
    """Per cell of Tables 6–7: the 5-realisation std/mean of a ``contact-study`` run (its
    ``contact_study_runs.csv``), ours/paper, and the 90 % range of the ratio of two independent
    5-realisation estimates from the large sample of the same cell (psd rows of this benchmark; a
    cracked cell without its own large sample uses the uncracked one of its class and speed)."""
    from slabtrack import statistics as st
    from slabtrack.dynamics.contact_study import PAPER_TABLES_6_7, read_contact_study

    out = []
    for g in read_contact_study(study_runs_csv).groups():
        key = (g["speed_kmh"], g["track_class"])
        big = [r["max_ratio"] for r in rows if r["scaling"] == scaling and (r["speed_kmh"], r["track_class"]) == key
               and r["panel_state"] == g["panel_state"]]
        src = g["panel_state"]
        if len(big) < 2 * n_small:
            big = [r["max_ratio"] for r in rows if r["scaling"] == scaling and (r["speed_kmh"], r["track_class"]) == key
                   and r["panel_state"] == "uncracked"]
            src = "uncracked"
        paper = PAPER_TABLES_6_7[(int(round(g["speed_kmh"])), g["panel_state"])][g["track_class"]]
        ratio = g["std_over_mean"] / paper
        if len(big) >= 2 * n_small:
            lo, hi = st.ratio_range_from_sample(big, n=n_small)
            large = st.std_over_mean(big)
        else:
            (lo, hi), large, src = st.ratio_of_two_estimates_range(n_small), float("nan"), "Gumbel pivot"
        out.append({"speed_kmh": g["speed_kmh"], "panel_state": g["panel_state"], "track_class": g["track_class"],
                    "ours_5": g["std_over_mean"], "ours_5_ci90": g["std_over_mean_ci90"], "paper": paper,
                    "ratio": ratio, "range90": [lo, hi], "range_from": src, "large_sample": large,
                    "n_large": len(big), "inside": bool(lo <= ratio <= hi), "within_30pct": bool(abs(ratio - 1) <= 0.3)})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--cells", default="250:C,300:C", help="speed:class pairs, comma-separated")
    ap.add_argument("--modes", default="sample,psd")
    ap.add_argument("--states", default="uncracked", help="panel states, comma-separated")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--analyse-only", action="store_true")
    ap.add_argument("--contact-study", type=Path, default=None,
                    help="contact_study_runs.csv of a 5-realisation study: print the Tables 6–7 criterion")
    ap.add_argument("--scaling", default="psd", help="large-sample rows of this mode for --contact-study")
    args = ap.parse_args()
    cells = [(float(c.split(":")[0]), c.split(":")[1]) for c in args.cells.split(",")]
    if not args.analyse_only:
        t0 = time.perf_counter()
        run(cells, args.modes.split(","), args.seeds, args.out, tuple(args.states.split(",")))
        print(f"passages done in {time.perf_counter() - t0:.0f} s")
    rows = load(args.out)
    if args.contact_study is not None:
        crit = tables_6_7_criterion(rows, args.contact_study, scaling=args.scaling)
        print(json.dumps({"tables_6_7": crit, "inside": sum(c["inside"] for c in crit),
                          "within_30pct": sum(c["within_30pct"] for c in crit), "cells": len(crit)}, indent=1))
        return
    print(json.dumps(analyse(rows), indent=1))


if __name__ == "__main__":
    main()
