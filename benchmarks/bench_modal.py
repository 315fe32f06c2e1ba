"""Benchmark of the modal analysis (docs/modal.md): real + complex modal basis below fmax.

Cases (``--case``, default: all but the 0.11 m reference model, which is long):
* ``2d-regression``: the 2D regression track of docs/verification.md (636 DOFs), dense path;
* ``2d``: the 2D beam variant of the default design (78 m);
* ``3d-0.22``: 3D model with 0.22 m shells (target ≤ 1 min);
* ``3d-0.11``: the reference 3D model, 0.11 m shells (target ≤ 10 min, peak memory ≤ 8 GiB).

Each case runs in a child process; its peak memory is the summed RSS of its process tree (the
parity classes of a symmetric solve run in forked workers), sampled every 0.2 s.  ``--symmetry
both`` runs each 3D case with ``modal.symmetry = "auto"`` and ``"off"`` in the same invocation
(the ratio on the same machine state).  Prints one line of figures per case; ``--json`` prints them
as JSON.  No cache is used (every run solves).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

CASES = ("2d-regression", "2d", "3d-0.22", "3d-0.11")


def _tree_rss(pid: int) -> int:
    """Summed resident memory (bytes) of ``pid`` and its descendants (Linux /proc)."""
    total, stack, seen = 0, [pid], set()
    while stack:
        p = stack.pop()
        if p in seen:
            continue
        seen.add(p)
        try:
            with open(f"/proc/{p}/statm", encoding="ascii") as fh:
                total += int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
            # children of every thread (a pool or cluster may start its processes from another thread)
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children", encoding="ascii") as fh:
                    stack += [int(x) for x in fh.read().split()]
        except OSError:
            pass
    return total


def run_case(case: str, fmax: float = 1000.0, symmetry: str = "auto") -> dict:
    import numpy as np

    from slabtrack.config import load_config
    from slabtrack.modal import modal_basis

    t0 = time.perf_counter()
    cfg = load_config(None, {"modal": {"fmax": fmax, "symmetry": symmetry}})
    if case == "2d-regression":
        from slabtrack.fe.track2d import build_regression_track2d

        model = build_regression_track2d()
    elif case == "2d":
        from slabtrack.fe.track2d import build_track2d

        model = build_track2d(cfg)
    else:
        from slabtrack.fe.track3d import build_track3d

        h = float(case.split("-")[1])
        cfg = cfg.updated({"track": {"mesh": {"element_size": h}}})
        model = build_track3d(cfg)
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    basis = modal_basis(model, cfg.modal, cache=False)
    t_modal = time.perf_counter() - t1
    meta = basis.meta
    slices = meta.get("slices", [])
    sym = meta.get("symmetry") or {}
    return {
        "case": case,
        "symmetry": ",".join(sym.get("reflections", [])) or "off",
        "n_dofs": model.n_dofs,
        "build_s": round(t_build, 2),
        "n_real_modes": meta["n_real"],
        "sturm_count_real": meta["sturm_count"],
        # CMS: Sturm count at fmax against the Ritz values below fmax·1.01 (upper bounds; the check
        # of modal.cms); exact solvers: every mode up to the real cutoff
        "complete": (int(np.count_nonzero(basis.real_frequencies_hz < 1.01 * fmax)) >= meta["sturm_count"]
                     if meta.get("cms") else meta["n_real"] == meta["sturm_count"]),
        "n_complex_modes_stored": basis.n_modes,
        "n_eigenvalues_below_fmax": meta["n_eigenvalues_below_fmax"],
        "lowest_damped_hz": float(np.min(basis.lam.imag[basis.weight == 2]) / (2 * np.pi)) if basis.n_modes else None,
        "real_s": round(meta["time_real_s"], 2),
        "complex_s": round(meta["time_complex_s"], 2),
        "modal_total_s": round(t_modal, 2),
        "n_slices": len(slices),
        "factor_s": round(sum(s.get("time_factor_s", 0.0) for s in slices), 2),
        "lanczos_s": round(sum(s.get("time_lanczos_s", 0.0) for s in slices), 2),
        "backend": meta.get("backend") or (slices[0]["backend"] if slices else "dense"),
        "class_s": [round(c["time_s"], 1) for c in sym.get("classes", [])],
        "cms_substructures_s": round((meta.get("cms") or {}).get("time_substructures_s", 0.0), 1),
        "cms_reduced_s": round((meta.get("cms") or {}).get("time_reduced_s", 0.0), 1),
        "peak_rss_self_GiB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20, 2),
        # CPU seconds (all threads) beside the wall time: the machine is shared, wall time is inflated.
        "cpu_s": round(resource.getrusage(resource.RUSAGE_SELF).ru_utime + resource.getrusage(resource.RUSAGE_SELF).ru_stime, 1),
        "load_avg_1min": round(os.getloadavg()[0], 1),
        "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "default"),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", choices=CASES)
    p.add_argument("--fmax", type=float, default=1000.0)
    p.add_argument("--json", action="store_true")
    p.add_argument("--symmetry", choices=("auto", "off", "both"), default="auto")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    cases = args.case or [c for c in CASES if c != "3d-0.11"]
    if args.child:
        print(json.dumps(run_case(cases[0], args.fmax, args.symmetry)))
        return 0
    results = []
    runs = [(c, s) for c in cases for s in (("auto", "off") if args.symmetry == "both" and c.startswith("3d")
                                            else (("auto",) if args.symmetry == "both" else (args.symmetry,)))]
    for case, sym in runs:
        cmd = [sys.executable, __file__, "--child", "--case", case, "--fmax", str(args.fmax), "--symmetry", sym]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        peak = 0
        while proc.poll() is None:
            peak = max(peak, _tree_rss(proc.pid))
            time.sleep(0.2)
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            res = {"case": case, "error": stderr.strip().splitlines()[-1] if stderr else "failed"}
        else:
            res = json.loads(stdout.strip().splitlines()[-1])
            res["peak_tree_rss_GiB"] = round(peak / 2**30, 2)
            res["process_wall_s"] = round(time.perf_counter() - t0, 1)
        results.append(res)
        if not args.json:
            print(", ".join(f"{k}={v}" for k, v in res.items()), flush=True)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
