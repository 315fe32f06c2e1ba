"""Benchmark of the stress maxima (docs/stress.md): maxima of M_xx, M_yy and σ_I over all panel points and
all saved time steps of one passage, by modal superposition (``stress.superposition.superpose_maxima``).

Two modes:
* ``--synthetic`` (default): random per-mode resultants and modal coordinates with the *shapes* of
  the reference model (0.11 m mesh: panel nodes from the mesh formula, n_real real modes, n_modes
  complex modes, the saved steps of a 250 km/h passage over the 78 m track) — times the kernel at
  the reference size without its (hours-long) modal basis;
* ``--element-size H``: the real chain on a cached modal basis of that mesh (builds it if missing).

Prints each performance figure; results go to benchmarks/RESULTS.md by hand.
"""

from __future__ import annotations

import argparse
import time
from types import SimpleNamespace

import numpy as np

from slabtrack.fe.mesh import divisions


def _synthetic(h: float, n_real: int, n_modes: int, n_steps: int, seed: int = 0):
    from slabtrack.stress.superposition import EXTRAS_NAME

    rng = np.random.default_rng(seed)
    nxp, nyp = divisions(5.2, h), divisions(2.6, h)
    xs = np.linspace(0, 5.2, 2 * nxp + 1)
    ys = np.linspace(-1.3, 1.3, 2 * nyp + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    keep = ~((np.arange(xs.size)[:, None] % 2 == 1) & (np.arange(ys.size)[None, :] % 2 == 1))
    px, py = X[keep], Y[keep]
    pts = [np.column_stack([px + 26.0 + 5.2 * k, py, np.full(px.size, -0.095)]) for k in range(5)]
    xyz = np.concatenate(pts)
    pid = np.repeat(np.arange(5, 10), px.size)
    n_pts = xyz.shape[0]
    rec = SimpleNamespace(n_points=n_pts, xyz=xyz, point_panel=pid, thickness=np.full(n_pts, 0.19))
    S = rng.standard_normal((n_pts, 6, n_real)).astype(np.float32) * 1e3
    Z = (rng.standard_normal((n_real, n_modes)) + 1j * rng.standard_normal((n_real, n_modes))) / np.sqrt(n_real)
    basis = SimpleNamespace(extras={EXTRAS_NAME: S}, projection=Z, weight=np.full(n_modes, 2.0))
    dt = 1e-4
    t = np.arange(n_steps) * dt
    xc = 20.0 + 69.44 * t[:, None] + np.array([1.28, 1.28, -1.28, -1.28])[None, :]
    eta = (rng.standard_normal((n_steps, n_modes)) + 1j * rng.standard_normal((n_steps, n_modes))) * 1e-6
    passage = SimpleNamespace(eta=eta, t_eta=t, t=t, contact_x=xc)
    return rec, basis, passage


def _time(rec, basis, passage, **kw) -> tuple[float, object]:
    from slabtrack.stress.superposition import superpose_maxima

    t0 = time.perf_counter()
    mx = superpose_maxima(rec, basis, passage, panel_length=5.2, x0=26.0, **kw)
    return time.perf_counter() - t0, mx


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--element-size", type=float, default=None, help="real chain on this mesh (cached basis)")
    ap.add_argument("--h", type=float, default=0.11, help="synthetic: mesh size of the point set")
    ap.add_argument("--n-real", type=int, default=3518, help="synthetic: real modes (0.22 m mesh: 3518 below 1500 Hz)")
    ap.add_argument("--n-modes", type=int, default=1800, help="synthetic: complex modes kept")
    ap.add_argument("--steps", type=int, default=4793, help="synthetic: saved steps (0.479 s at 10⁻⁴ s)")
    args = ap.parse_args(argv)
    if args.element_size is None:
        rec, basis, passage = _synthetic(args.h, args.n_real, args.n_modes, args.steps)
        print(f"synthetic reference size: {rec.n_points} panel points, {args.n_real} real modes, "
              f"{args.n_modes} complex modes, {args.steps} saved steps")
    else:
        from slabtrack.config import load_config
        from slabtrack.dynamics.passage import run_passage
        from slabtrack.stress.analysis import stress_setup

        cfg = load_config(None, {"track": {"mesh": {"element_size": args.element_size}}, "stress": {"parts": ["panel"]}})
        track, rec, basis = stress_setup(cfg)
        passage = run_passage(cfg, "C", 250 / 3.6, 1, "uncracked", "3d", track_basis=(track, basis))
        print(f"element size {args.element_size} m: {rec.n_points} panel points, {basis.n_modes} modes, "
              f"{passage.t_eta.size} saved steps")
    cases = [
        ("all points, all saved steps, float32", {"window_margin": None, "dtype": np.float32}),
        ("3 m time window, float32", {"window_margin": 3.0, "dtype": np.float32}),
        ("3 m time window, every 2nd step, float32", {"window_margin": 3.0, "dtype": np.float32, "stride": 2}),
    ]
    ref = None
    for name, kw in cases:
        dt, mx = _time(rec, basis, passage, **kw)
        extra = ""
        if ref is None:
            ref = mx
        else:
            extra = (f"; global max σ_I vs all steps: {mx.max_sigma1.max() / ref.max_sigma1.max() - 1:+.2e}")
        print(f"{name}: {dt:.1f} s ({mx.flops / 1e9:.0f} GFLOP, {mx.flops / dt / 1e9:.1f} GFLOP/s){extra}")


if __name__ == "__main__":
    main()
