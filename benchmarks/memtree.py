"""Run a command and report its wall time and the peak memory of its whole process tree.

    python benchmarks/memtree.py [--json OUT] -- CMD ARGS...

Every 0.2 s the RSS and the PSS (proportional set size: shared pages split between the processes
that map them, so forked workers that share the parent's pages are not counted twice) of the
command and all its descendants are summed from /proc; the peaks of both sums are reported, with
the largest single-process RSS.  Linux only.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path


def _children(pid: int) -> list[int]:
    out = []
    try:
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                out += [int(c) for c in Path(f"/proc/{pid}/task/{tid}/children").read_text().split()]
            except OSError:
                pass
    except OSError:
        pass
    return out


def _tree(pid: int) -> list[int]:
    seen, todo = [], [pid]
    while todo:
        p = todo.pop()
        seen.append(p)
        todo += _children(p)
    return seen


def _mem(pid: int) -> tuple[int, int]:
    """(RSS, PSS) in bytes of one process (0, 0 if it is gone)."""
    rss = pss = 0
    try:
        for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
            if line.startswith("Rss:"):
                rss = int(line.split()[1]) * 1024
            elif line.startswith("Pss:"):
                pss = int(line.split()[1]) * 1024
    except OSError:
        pass
    return rss, pss


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default=None)
    ap.add_argument("--label", default="")
    ap.add_argument("cmd", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    cmd = a.cmd[1:] if a.cmd and a.cmd[0] == "--" else a.cmd
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE)
    peak_rss = peak_pss = peak_one = 0
    while proc.poll() is None:
        mems = [_mem(p) for p in _tree(proc.pid)]
        peak_rss = max(peak_rss, sum(m[0] for m in mems))
        peak_pss = max(peak_pss, sum(m[1] for m in mems))
        peak_one = max([peak_one] + [m[0] for m in mems])
        time.sleep(0.2)
    out, _ = proc.communicate()
    wall = time.perf_counter() - t0
    rec = {"label": a.label, "cmd": cmd, "returncode": proc.returncode, "wall_s": wall,
           "peak_tree_rss_gib": peak_rss / 2**30, "peak_tree_pss_gib": peak_pss / 2**30,
           "peak_process_rss_gib": peak_one / 2**30}
    try:
        rec["stdout_json"] = json.loads(out.decode())
    except ValueError:
        rec["stdout_tail"] = out.decode()[-2000:]
    print(json.dumps({k: v for k, v in rec.items() if k not in ("stdout_json", "stdout_tail")}), file=sys.stderr)
    if a.json:
        Path(a.json).write_text(json.dumps(rec, indent=1, default=str))
    return proc.returncode


if __name__ == "__main__":
    raise SystemExit(main())
