"""The affine operators (slabtrack.fe.affine) on a 3D track against direct builds.

    python benchmarks/bench_affine.py [--element-size H] [--designs 2]

Times ``build_track3d`` of the default configuration, ``affine_operators`` (offline) and
``AffineOperators.assemble`` at random designs of the box (seeded) against ``build_track3d`` of each
changed design; the relative Frobenius errors of K, C, M and the term and remainder sizes.  JSON on
stdout, with the machine's GEMM rate.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

#: The design box: t1, t2 (m), E_panel (Pa), k_f (N/m³), E_roadbed (Pa).
LO = np.array([0.12, 0.15, 27e9, 40e6, 2e9])
HI = np.array([0.35, 0.45, 44e9, 300e6, 15e9])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-size", type=float, default=None)
    ap.add_argument("--designs", type=int, default=2)
    a = ap.parse_args(argv)
    import scipy.sparse.linalg as sla
    from benchmarks.timing import gemm_rate

    from slabtrack.config import load_config
    from slabtrack.fe.affine import TrackParameters, affine_operators
    from slabtrack.fe.track3d import build_track3d

    over = {} if a.element_size is None else {"track": {"mesh": {"element_size": a.element_size}}}
    cfg = load_config(None, over)
    out: dict = {"gemm_gflops": gemm_rate(), "element_size": cfg.track.mesh.element_size}
    t0 = time.perf_counter()
    m = build_track3d(cfg)
    out["build_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    ops = affine_operators(m, cfg)
    out |= {"affine_s": time.perf_counter() - t0, "n_dofs": m.n_dofs, "n_terms": len(ops.terms),
            "terms_nnz": int(sum(t.K.nnz + t.C.nnz + t.M.nnz for t in ops.terms)),
            "model_nnz": int(m.K.nnz + m.C.nnz + m.M.nnz), "remainder_dofs": int(ops.remainder.dofs.size)}
    print(json.dumps(out), flush=True)
    del m
    rng = np.random.default_rng(2026)
    rows = []
    for _ in range(a.designs):
        mu = TrackParameters(*map(float, LO + rng.uniform(size=5) * (HI - LO)))
        t0 = time.perf_counter()
        got = ops.assemble(mu)
        t_aff = time.perf_counter() - t0
        changed = cfg.updated({"design": {"t1": mu.t1, "t2": mu.t2},
                               "track": {"foundation": {"stiffness": mu.k_f}, "roadbed_E": mu.E_roadbed}})
        t0 = time.perf_counter()
        d = build_track3d(changed, panel_E=mu.E_panel)
        t_dir = time.perf_counter() - t0
        err = {n: float(sla.norm(x - y) / sla.norm(y)) for n, x, y in zip("KCM", got, (d.K, d.C, d.M), strict=True)}
        rows.append({"mu": mu.values(), "assemble_s": t_aff, "build_s": t_dir, "rel_err": err})
        print(json.dumps(rows[-1]), flush=True)
        del d, got


if __name__ == "__main__":
    main()
