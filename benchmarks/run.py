"""Run every benchmark: each ``benchmarks/bench_<area>.py`` that defines ``main()``, in name order.

Usage:  .venv/bin/python benchmarks/run.py [--only AREA [--only AREA ...]] [--list]

Each ``main()`` prints its own figures; this runner adds a header, the wall time and a final summary
(modules without ``main()`` or that fail are listed, never hidden).
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import os
import platform
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent


def discover(only: list[str] | None = None) -> list[Path]:
    files = sorted(HERE.glob("bench_*.py"))
    if only:
        wanted = {a.removeprefix("bench_").removesuffix(".py") for a in only}
        files = [f for f in files if f.stem.removeprefix("bench_") in wanted]
    return files


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"benchmarks_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", metavar="AREA", help="run only bench_AREA.py (repeatable)")
    ap.add_argument("--list", action="store_true", help="list the benchmark modules and exit")
    args = ap.parse_args(argv)
    files = discover(args.only)
    if args.list:
        for f in files:
            print(f.stem.removeprefix("bench_"))
        return 0
    if not files:
        print(f"no benchmark matches {args.only}", file=sys.stderr)
        return 2
    load = os.getloadavg() if hasattr(os, "getloadavg") else ("n/a",)
    print(f"# slabtrack benchmarks — {datetime.date.today().isoformat()} — {platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}, load average {load[0]}")
    status: dict[str, str] = {}
    for f in files:
        area = f.stem.removeprefix("bench_")
        print(f"\n## {area}\n", flush=True)
        t0 = time.perf_counter()
        try:
            module = _load(f)
            fn = getattr(module, "main", None)
            if fn is None:
                status[area] = "no main()"
                print("(no main() — skipped)")
                continue
            fn()
            status[area] = f"ok ({time.perf_counter() - t0:.1f} s)"
        except SystemExit as err:  # a main() built on argparse may exit
            status[area] = "ok" if not err.code else f"exit {err.code}"
        except Exception:  # noqa: BLE001 — report and continue with the other areas
            traceback.print_exc()
            status[area] = "FAILED"
    print("\n## summary\n")
    for area, s in status.items():
        print(f"- {area}: {s}")
    return 1 if any(s == "FAILED" or s.startswith("exit") for s in status.values()) else 0


if __name__ == "__main__":
    raise SystemExit(main())
