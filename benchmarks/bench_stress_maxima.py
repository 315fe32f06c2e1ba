"""Stress maxima on the real reference passage: brute force (every saved step) vs coarse-to-fine.

    python benchmarks/bench_stress_maxima.py [--element-size 0.11] [--strides 4 6 8] [--safety 2]
        [--methods refine headline]

Uses the cached stress setup of the default config (builds it if missing), one passage (class C,
250 km/h, seed 1), then times ``superpose_maxima`` with ``method="brute"`` and each coarse-to-fine
method ("refine": every point's maxima; "headline": the maxima per point type) for each coarse
stride, and prints the error of its maxima against the brute force per point type (panel σ_I on the
top / bottom face, panel and roadbed max/min M_xx, M_yy, max σ_I) and the largest per-point error
(relative to the type's maximum; "headline" keeps coarse samples where a point cannot hold its type's
maximum).  JSON on stdout.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def _types(rec, mx):
    panel = rec.point_panel >= 0
    out = {}
    for name, sel in (("panel", panel), ("roadbed", ~panel)):
        if not sel.any():
            continue
        out[f"{name}_Mxx"] = ("max_Mxx", sel)
        out[f"{name}_minMxx"] = ("min_Mxx", sel)
        out[f"{name}_Myy"] = ("max_Myy", sel)
        out[f"{name}_minMyy"] = ("min_Myy", sel)
        out[f"{name}_sigma1"] = ("max_sigma1", sel)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-size", type=float, default=None)
    ap.add_argument("--strides", type=int, nargs="+", default=[4, 6, 8])
    ap.add_argument("--safety", type=float, nargs="+", default=[2.0])
    ap.add_argument("--points", type=int, nargs="+", default=[16])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rank-tols", type=float, nargs="+", default=[0.0, 1e-6],
                    help="stress.coarse_rank_tol values (0: the full operator in the coarse pass)")
    ap.add_argument("--methods", nargs="+", default=["refine", "headline"], choices=["refine", "headline"])
    a = ap.parse_args(argv)

    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import run_passage
    from slabtrack.stress.analysis import stress_setup
    from slabtrack.stress.superposition import superpose_maxima

    over = {} if a.element_size is None else {"track": {"mesh": {"element_size": a.element_size}}}
    cfg = load_config(None, over)
    t0 = time.perf_counter()
    track, rec, basis = stress_setup(cfg)
    t_setup = time.perf_counter() - t0
    passage = run_passage(cfg, "C", cfg.simulation.speed, a.seed, "uncracked", "3d", track_basis=(track, basis))
    lay = track.layout
    sc = cfg.stress
    kw = {"stride": sc.output_stride, "chunk": sc.chunk_size, "dtype": np.dtype(sc.precision),
          "window_margin": sc.time_window_margin, "panel_length": float(lay.panel_length),
          "x0": float(lay.shell_x[0])}
    res = {"n_points": rec.n_points, "n_real": int(basis.extras["stress_resultants"].shape[2]),
           "n_modes": basis.n_modes, "n_saved_steps": int(passage.t_eta.size), "setup_s": t_setup,
           "cache_hit": bool(basis.meta.get("cache_hit"))}
    t0 = time.perf_counter()
    ref = superpose_maxima(rec, basis, passage, method="brute", **kw)
    res["brute"] = {"s": time.perf_counter() - t0, "gflop": ref.flops / 1e9}
    types = _types(rec, ref)
    cases = [(m, f, s, b, r) for r in a.rank_tols for m in a.methods for f in a.safety for s in a.strides
             for b in a.points]
    first = {}
    for meth, f_b, st, bp, rt in cases:
        if rt > 0 and rt not in first:  # builds (or reads from the cache) the group operators, once per tol
            t0 = time.perf_counter()
            superpose_maxima(rec, basis, passage, method=meth, coarse_stride=st, refine_safety=f_b,
                             refine_points=bp, coarse_rank_tol=rt, **kw)
            first[rt] = time.perf_counter() - t0
            res[f"first_call_ranktol{rt:g}_s"] = first[rt]
        t0 = time.perf_counter()
        got = superpose_maxima(rec, basis, passage, method=meth, coarse_stride=st, refine_safety=f_b,
                               refine_points=bp, coarse_rank_tol=rt, **kw)
        dt = time.perf_counter() - t0
        errs = {}
        for name, (field, sel) in types.items():
            arr_ref, arr = getattr(ref, field), getattr(got, field)
            sign = -1.0 if field.startswith("min") else 1.0  # a minimum: the error of −value
            top = float((sign * arr_ref[sel]).max())
            errs[name] = {"max_rel_err": float((top - (sign * arr[sel]).max()) / abs(top)),
                          "pointwise_max_err_rel_to_max": float(np.max(np.abs(arr_ref[sel] - arr[sel])) / abs(top))}
        for face, fname in ((0, "top"), (1, "bottom")):
            sel = (rec.point_panel >= 0) & (ref.face_sigma1 == face)
            gsel = (rec.point_panel >= 0) & (got.face_sigma1 == face)
            if sel.any():
                errs[f"panel_sigma1_{fname}"] = {
                    "max_rel_err": float((ref.max_sigma1[sel].max() - got.max_sigma1[gsel].max())
                                         / ref.max_sigma1[sel].max())}
        res[f"{meth}_s{st}_safety{f_b:g}_points{bp}_ranktol{rt:g}"] = {
            "s": dt, "gflop": got.flops / 1e9, "speedup": res["brute"]["s"] / dt,
            "refine_fraction": got.refine_fraction, "errors": errs}
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
