"""Benchmarks of the coupled vehicle–track simulation (docs/dynamics.md).

Figures printed:
* kernel: one passage of 0.4 s at 250 km/h (h = 2·10⁻⁵ s, 20 000 steps) of the 11-DOF bogie over a
  synthetic 3D-size modal basis (``--modes`` complex modes, default 1000; 2 rails × the reference
  3D rail node count), wall and CPU time, excluding the basis (the target is ≤ 20 s on 2 cores);
* 2D: the 2D regression passage of docs/verification.md, modal (< 1000 Hz) and full-FE Newmark, with F_max/P_0;
* time-step convergence of the regression case (h = 4, 2, 1, 0.5 ·10⁻⁵ s).

* ``--element-size-3d H``: one passage over the real 3D model of mesh H (its cached modal basis,
  the one ``slabtrack stress`` uses; computed first if missing).

Run: ``.venv/bin/python benchmarks/bench_dynamics.py [--modes 1000] [--skip-2d] [--element-size-3d 0.11]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
from slabtrack.dynamics.irregularity import Irregularity, RailProfile
from slabtrack.dynamics.newmark import simulate_newmark
from slabtrack.dynamics.vehicle import build_bogie, build_half_bogie_2d
from slabtrack.fe.model import RailSection
from slabtrack.modal.basis import ModalBasis


def synthetic_basis(n_modes: int, n_nodes: int, length: float, seed: int = 0) -> ModalBasis:
    """A passive, proportionally damped synthetic basis (timing only): real M-normalised shapes ψ_m
    (smooth random sines along each rail, static point flexibility Σ ψ²/ω² ≈ 1e-9 m/N), 50–1000 Hz,
    ζ 0.5–15 %; complex modes λ = −ζω + iω_d, φ = ψ/√(2iω_d) (so that ψᵀA_tψ = 1), weight 2."""
    rng = np.random.default_rng(seed)
    f = np.sort(rng.uniform(50.0, 1000.0, n_modes))
    zeta = rng.uniform(0.005, 0.15, n_modes)
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - zeta**2)
    lam = -zeta * w + 1j * wd
    x = np.linspace(0.0, length, n_nodes)
    k = rng.uniform(0.2, 10.0, n_modes)
    s = np.sqrt(2e-9 / n_modes) * w
    c = 1.0 / np.sqrt(2j * wd)
    shapes = np.zeros((2, n_nodes, 2, n_modes), complex)
    for r in range(2):
        ph = rng.uniform(0, 2 * np.pi, n_modes)
        shapes[r, :, 0, :] = c * s * np.sin(np.outer(x, k) + ph)
        shapes[r, :, 1, :] = c * s * k * np.cos(np.outer(x, k) + ph)
    return ModalBasis(lam=lam, weight=np.full(n_modes, 2.0), rail_x=x, rail_shapes=shapes,
                      real_frequencies_hz=f)


def bench_kernel(n_modes: int) -> None:
    basis = synthetic_basis(n_modes, n_nodes=120 * 4 + 1, length=78.0)
    veh = build_bogie(VehicleConfig())
    prof = RailProfile.from_sines([0.5e-3, 0.2e-3], [10.0, 2.0], [0.1, 0.7])
    irr = Irregularity((prof, RailProfile.from_sines([0.5e-3, 0.2e-3], [9.0, 2.3], [0.4, 0.2])))
    geo = RunGeometry(speed=250 / 3.6, x_start=20.0, duration=0.4, time_step=2e-5)
    # compile (cache=True: later runs load it from disk)
    small = RunGeometry(speed=250 / 3.6, x_start=20.0, duration=2e-4, time_step=2e-5)
    simulate_modal(basis, veh, irr, small, rail_section=RailSection(6.4e6, 250e6), rail_y=[0.75, -0.75])
    t0, c0 = time.perf_counter(), time.process_time()
    p = simulate_modal(basis, veh, irr, geo, rail_section=RailSection(6.4e6, 250e6), rail_y=[0.75, -0.75])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"kernel 3D-size passage: {n_modes} synthetic complex modes, {basis.rail_x.size} rail nodes x 2 rails, "
          f"{geo.n_steps} steps (0.4 s, 250 km/h, h 2e-5): wall {wall:.2f} s, cpu {cpu:.2f} s, "
          f"{1e6 * wall / geo.n_steps:.1f} us/step; Newton failures {p.n_newton_failures}")


def bench_2d() -> None:
    from slabtrack.config.modal import ModalConfig
    from slabtrack.fe.track2d import build_regression_track2d
    from slabtrack.modal.solve import modal_basis

    model = build_regression_track2d()
    veh = build_half_bogie_2d(VehicleConfig())
    irr = Irregularity((RailProfile.from_sines([1e-3, 0.3e-3, 0.1e-3], [10.0, 3.0, 1.3], [0.3, 1.1, 2.0]),))
    basis = modal_basis(model, ModalConfig(fmax=1000.0))
    kw = {"rail_EI": 6.4e6, "rail_kappa_GA": 250e6}
    for h in (4e-5, 2e-5, 1e-5, 5e-6):
        geo = RunGeometry(speed=250 / 3.6, x_start=8.0, duration=0.08, time_step=h, t_eval_min=5e-3)
        t0 = time.perf_counter()
        pm = simulate_modal(basis, veh, irr, geo, **kw)
        tm = time.perf_counter() - t0
        t0 = time.perf_counter()
        pn = simulate_newmark(model, veh, irr, geo, **kw)
        tn = time.perf_counter() - t0
        sm, sn = pm.summary(), pn.summary()
        print(f"2D regression h={h:.0e}: modal(<1000 Hz, {basis.n_modes} modes) Fmax/P0 {sm['max_contact_force_ratio']:.5f} "
              f"std {sm['std_contact_force_ratio']:.5f} [{tm:.2f} s]; full FE Newmark Fmax/P0 "
              f"{sn['max_contact_force_ratio']:.5f} Fmin {sn['min_contact_force_ratio']:.5f} "
              f"std {sn['std_contact_force_ratio']:.5f} [{tn:.2f} s]")


def bench_2d_passage() -> None:
    """A full passage of the default 2D model (78 m, modes < 1000 Hz) via ``run_passage``, basis cached."""
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import run_passage, track_and_basis

    cfg = load_config()
    t0 = time.perf_counter()
    tb = track_and_basis(cfg, "uncracked", "2d")
    t_basis = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    p = run_passage(cfg, "C", 250 / 3.6, 1, "uncracked", "2d", track_basis=tb)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    print(f"2D default model passage: {tb[1].n_modes} modes, {p.t.size - 1} steps ({p.t[-1]:.3f} s): wall {wall:.2f} s, "
          f"cpu {cpu:.2f} s (basis {'cache hit' if tb[1].meta.get('cache_hit') else 'computed'} {t_basis:.1f} s); "
          f"F_max/P0 {p.summary()['max_contact_force_ratio']:.4f}")


def bench_3d_passage(element_size: float) -> None:
    """One passage (class C, 250 km/h, seed 1) over the real 3D model of ``element_size`` via
    ``run_passage``; the basis is the stress model's (``stress_setup``: same cache entry as
    ``slabtrack stress``), computed first if it is not cached.  The time excludes the basis."""
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import run_passage
    from slabtrack.stress.analysis import stress_setup

    cfg = load_config(None, {"track": {"mesh": {"element_size": element_size}}})
    t0 = time.perf_counter()
    track, _rec, basis = stress_setup(cfg)
    t_basis = time.perf_counter() - t0
    run_passage(cfg, "C", 250 / 3.6, 1, "uncracked", "3d", track_basis=(track, basis))  # warm-up (compile)
    t0, c0 = time.perf_counter(), time.process_time()
    p = run_passage(cfg, "C", 250 / 3.6, 1, "uncracked", "3d", track_basis=(track, basis))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    s = p.summary()
    print(f"3D passage, {element_size} m mesh ({track.n_dofs} DOFs): {basis.n_modes} complex modes "
          f"({basis.meta.get('n_real')} real, {basis.meta.get('real_method')}), {p.t.size - 1} steps ({p.t[-1]:.3f} s): "
          f"wall {wall:.2f} s, cpu {cpu:.2f} s (basis {'cache hit' if basis.meta.get('cache_hit') else 'computed'} "
          f"{t_basis:.1f} s); F_max/P0 {s['max_contact_force_ratio']:.4f}, std/P0 {s['std_contact_force_ratio']:.4f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", type=int, default=1000)
    ap.add_argument("--skip-2d", action="store_true")
    ap.add_argument("--element-size-3d", type=float, default=None,
                    help="also time a passage over the real 3D model of this mesh (cached basis)")
    args = ap.parse_args()
    bench_kernel(args.modes)
    if args.element_size_3d is not None:
        bench_3d_passage(args.element_size_3d)
    bench_2d_passage()
    if not args.skip_2d:
        bench_2d()


if __name__ == "__main__":
    main()
