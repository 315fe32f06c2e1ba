"""Temperature in the panel's σ_I check, two combinations side by side (docs/design.md, Temperature:
Bradbury bound or FE load case).

For one design (class, t1, t2; default the reference C25/30, 0.19 m / 0.26 m on k_f = 100 MN/m³, class C,
250 km/h) on the dynamic design's quick model (``--full``: the reference model), one passage per seed:

* "bradbury": the dynamic maximum of σ_I over the panel plus the static method's curling stress
  (``[static.temperature]``, Bradbury finite-slab factor), each wherever it occurs;
* "fe": the maximum over the panel of σ_I of the dynamic field with the FE curling load cases (warm and
  cool top) superposed point by point and face by face (``stress.curling``).

Prints both with their locations (x, y in the model frame, face), the curling share of the FE maximum and
the wall times.  ``python benchmarks/curling_combinations.py [--t1 0.19] [--t2 0.26] [--seeds 1] [--full]``.
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--panel-class", default="C25/30")
    ap.add_argument("--t1", type=float, default=0.19)
    ap.add_argument("--t2", type=float, default=0.26)
    ap.add_argument("--bed-modulus", type=float, default=100e6)
    ap.add_argument("--speed-kmh", type=float, default=250.0)
    ap.add_argument("--track-class", default="C")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--full", action="store_true", help="the reference model instead of the quick one")
    args = ap.parse_args()

    from slabtrack.config import load_config
    from slabtrack.design import constraints as cons
    from slabtrack.design.evaluate import PassageRequest, request_config
    from slabtrack.dynamics.passage import run_passage
    from slabtrack.stress.analysis import field_from_passage, stress_setup

    base = load_config()
    req = PassageRequest(args.panel_class, args.t1, args.t2, 2.6, 3.2, args.bed_modulus, args.track_class,
                         args.speed_kmh, int(base.simulation.seed))
    cfg = request_config(base, req, quick=not args.full)
    on = cfg.updated({"stress": {"curling": True}})
    _, _, sig_t = cons.static_margins(cfg, args.panel_class, args.t1, args.t2, 2.6, 3.2, False)
    t0 = time.perf_counter()
    track, rec, basis = stress_setup(cfg)
    t_basis = time.perf_counter() - t0
    rows = []
    for s in range(int(base.simulation.seed), int(base.simulation.seed) + args.seeds):
        passage = run_passage(cfg, args.track_class, args.speed_kmh / 3.6, s, "uncracked", "3d",
                              track_basis=(track, basis))
        t1 = time.perf_counter()
        dyn = field_from_passage(cfg, track, rec, basis, passage, frames=0).summary()
        t2 = time.perf_counter()
        fe = field_from_passage(on, track, rec, basis, passage, frames=0).summary()
        t3 = time.perf_counter()
        rows.append({
            "seed": s,
            "dynamic_max_sigma1_Pa": dyn["max_principal_stress_Pa"],
            "dynamic_location_xy_m": dyn["location_principal_stress_xy_m"],
            "dynamic_face": dyn["face_of_max_principal_stress"],
            "bradbury_curling_stress_Pa": sig_t,
            "bradbury_combined_sigma1_Pa": dyn["max_principal_stress_Pa"] + sig_t,
            "fe_combined_sigma1_Pa": fe["max_principal_stress_Pa"],
            "fe_location_xy_m": fe["location_principal_stress_xy_m"],
            "fe_face": fe["face_of_max_principal_stress"],
            "fe_curling_share": fe["curling_share"]["principal_stress"],
            "maxima_dynamic_s": t2 - t1, "maxima_fe_s": t3 - t2,
        })
    print(json.dumps({"design": {"panel_class": args.panel_class, "t1_m": args.t1, "t2_m": args.t2,
                                 "bed_modulus_N_per_m3": args.bed_modulus, "track_class": args.track_class,
                                 "speed_kmh": args.speed_kmh, "model": "reference" if args.full else "quick",
                                 "n_dofs": int(track.n_dofs), "n_modes": int(basis.n_modes),
                                 "setup_s": t_basis},
                      "passages": rows}, indent=1))


if __name__ == "__main__":
    main()
