"""Cost of the static correction of the truncated modes (``modal.static_correction``) in the modal basis.

The correction adds the residual flexibility at the rail DOFs, K⁻¹|_rail − Σ_kept φφᵀ/(−λ): one
factorisation of K and one solve per rail DOF (``modal.complex.residual_flexibility``).  Cases:

* ``2d``: the 2D beam model of the default design (78 m, 120 seats) — the model of the quick
  reproduction's contact-force study;
* ``3d-study``: the 3D model of the thickness study (``stress.thickness.study_config``: 0.26 m
  shells, 72 seats, 3 shell panels).

Each (case, setting) runs in its own child process (no cache; peak RSS of the child tree), with and
without the correction alternately, ``--repeat`` times.  Run under the shared lock:
``flock /tmp/slabtrack-heavy.lock python benchmarks/bench_static_correction.py --json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time


def run_case(case: str, static_correction: bool) -> dict:
    from slabtrack.config import load_config
    from slabtrack.dynamics.passage import build_track
    from slabtrack.modal import modal_basis

    cfg = load_config(None, {"modal": {"static_correction": static_correction}})
    if case == "3d-study":
        from slabtrack.stress.thickness import study_config

        cfg = study_config(cfg, cfg.design.t1, cfg.track.foundation.stiffness)
    t0 = time.perf_counter()
    track = build_track(cfg, "uncracked", "3d" if case.startswith("3d") else "2d")
    t_build = time.perf_counter() - t0
    b = modal_basis(track, cfg.modal, cache=False)
    return {"case": case, "static_correction": static_correction, "n_dofs": int(track.n_dofs),
            "n_modes": int(b.n_modes), "n_rail_dofs": None if b.residual_dofs is None else int(b.residual_dofs.size),
            "time_build_s": t_build, "time_basis_s": float(b.meta["wall_time_s"]),
            "time_real_s": float(b.meta["time_real_s"]), "time_complex_s": float(b.meta["time_complex_s"])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=["2d", "3d-study"], action="append")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--child", nargs=2, metavar=("CASE", "SC"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        print(json.dumps(run_case(a.child[0], a.child[1] == "1")))
        return 0
    rows = []
    for case in a.case or ["2d", "3d-study"]:
        for _ in range(a.repeat):
            for sc in (False, True):
                cmd = ["/usr/bin/time", "-f", "%M", sys.executable, __file__, "--child", case, "1" if sc else "0"]
                p = subprocess.run(cmd, capture_output=True, text=True, check=True)
                row = json.loads(p.stdout.strip().splitlines()[-1])
                row["peak_rss_gib"] = int(p.stderr.strip().splitlines()[-1]) / 2**20
                rows.append(row)
                if not a.json:
                    print(f"{case} static_correction={sc}: basis {row['time_basis_s']:.1f} s "
                          f"(real {row['time_real_s']:.1f}, complex {row['time_complex_s']:.1f}), "
                          f"{row['n_modes']} modes, {row['n_dofs']} DOFs, peak {row['peak_rss_gib']:.2f} GiB", flush=True)
    if a.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
