"""Online real modes from a reduced space per parity class (slabtrack.modal.online) against fresh
class solves, on a 3D track of the given size.

    python benchmarks/bench_online_modes.py [--n-seats 24] [--seats-per-panel 3] [--shell-panels 4]
        [--element-size 0.25] [--fmax 150] [--train-factor 1.5] [--tests 10] [--threads 1]

1. offline: the affine operators (fe.affine), the verified parity classes, fresh class bases (the
   spectrum-slicing solve of modal.real, up to train-factor × fmax) at the training designs — the
   centre of the box and the 8 runs of the 2^(5−2) fractional factorial (D = AB, E = BC) on its
   corners — and the class spaces (each timed);
2. online at ``--tests`` random designs of the box (seeded): per class the reduced eigenproblem and its
   certificate (Sturm count, energy-norm residuals; timed apart) against a fresh class solve (timed):
   the largest relative frequency error below fmax and whether every class passed.
JSON on stdout, with the machine's GEMM rate.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time

import numpy as np

#: The design box: t1, t2 (m), E_panel (Pa), k_f (N/m³), E_roadbed (Pa).
LO = np.array([0.17, 0.22, 30e9, 70e6, 8e9])
HI = np.array([0.23, 0.30, 38e9, 150e6, 12e9])


def _training():
    from slabtrack.fe.affine import TrackParameters

    runs = [0.5 * (LO + HI)]
    for a, b, c in itertools.product((0, 1), repeat=3):
        runs.append(np.where(np.array([a, b, c, a ^ b, b ^ c]) == 1, HI, LO))
    return [TrackParameters(*map(float, r)) for r in runs]


def _fresh(space_or_class, mu, f_hz):
    from slabtrack.modal.real import real_modes

    K, _, M = space_or_class.assemble(mu)
    return real_modes(K, M, f_hz, method="sparse")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n-seats", type=int, default=24)
    ap.add_argument("--seats-per-panel", type=int, default=3)
    ap.add_argument("--shell-panels", type=int, default=4)
    ap.add_argument("--element-size", type=float, default=0.25)
    ap.add_argument("--fmax", type=float, default=150.0)
    ap.add_argument("--train-factor", type=float, default=1.5)
    ap.add_argument("--tests", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    from benchmarks.timing import gemm_rate

    from slabtrack.config import load_config
    from slabtrack.fe.affine import TrackParameters, affine_operators
    from slabtrack.fe.symmetry import parity_classes
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.modal.blas import blas_threads
    from slabtrack.modal.online import class_space, online_class_modes
    from slabtrack.modal.solve import model_symmetries

    out: dict = {"args": vars(a)}
    with blas_threads(a.threads):
        out["gemm_gflops"] = gemm_rate()
        layout = {"n_seats": a.n_seats, "seats_per_panel": a.seats_per_panel, "shell_panels": a.shell_panels}
        cfg = load_config(None, {"track": {"layout": layout, "mesh": {"element_size": a.element_size}}})
        m = build_track3d(cfg)
        t0 = time.perf_counter()
        ops = affine_operators(m, cfg)
        classes = parity_classes(model_symmetries(m, cfg.modal), m.dof_x)
        class_ops = [ops.project(c.basis) for c in classes]
        out |= {"n_dofs": m.n_dofs, "class_dofs": [c.n_dofs for c in classes], "n_terms": len(ops.terms),
                "remainder_dofs": int(ops.remainder.dofs.size), "affine_s": time.perf_counter() - t0}
        t0 = time.perf_counter()
        snaps = [[_fresh(co, mu, a.train_factor * a.fmax).Phi for mu in _training()] for co in class_ops]
        out["training_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        spaces = [class_space(ops, c, s) for c, s in zip(classes, snaps, strict=True)]
        out |= {"spaces_s": time.perf_counter() - t0, "dimensions": [s.dimension for s in spaces]}
        print(json.dumps(out), flush=True)
        rng = np.random.default_rng(2026)
        rows = []
        for _ in range(a.tests):
            mu = TrackParameters(*map(float, LO + rng.uniform(size=5) * (HI - LO)))
            row = {"mu": mu.values(), "reduced_s": 0.0, "certificate_s": 0.0, "fresh_s": 0.0, "err": 0.0,
                   "passed": True, "eta_max": 0.0}
            for s, co in zip(spaces, class_ops, strict=True):
                o = online_class_modes(s, mu, a.fmax)
                t0 = time.perf_counter()
                fr = _fresh(co, mu, a.fmax)
                row["fresh_s"] += time.perf_counter() - t0
                f_ex = fr.frequencies_hz[fr.frequencies_hz < a.fmax]
                f_on = o.modes.frequencies_hz[: f_ex.size]
                err = float(np.max(np.abs(f_on / f_ex - 1))) if f_ex.size and f_on.size == f_ex.size else float("inf")
                row["err"] = max(row["err"], err)
                row["passed"] &= o.certificate.passed
                row["eta_max"] = max(row["eta_max"], o.certificate.residual_max)
                row["reduced_s"] += o.time_reduced_s
                row["certificate_s"] += o.time_certificate_s
            rows.append(row)
            print(json.dumps(row), flush=True)
        out["tests"] = rows
        out["summary"] = {k: float(np.max([r[k] for r in rows])) for k in ("err", "eta_max")} | {
            k: float(np.median([r[k] for r in rows])) for k in ("reduced_s", "certificate_s", "fresh_s")} | {
            "all_passed": all(r["passed"] for r in rows)}
    print(json.dumps(out["summary"]), flush=True)


if __name__ == "__main__":
    main()
