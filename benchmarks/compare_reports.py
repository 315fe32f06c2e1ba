"""Compare the tables of two reproduction reports (``report.md``) cell by cell.

Used to check that a change of code (speed, memory, structure) leaves the reproduced numbers where they
were, and to measure how far a deliberate change of a default (e.g. the irregularity scaling) moves them.
The reference reports live in ``benchmarks/reference/`` (``quick_report_<commit>.md``: the quick
reproduction at that commit).

    .venv/bin/python benchmarks/compare_reports.py benchmarks/reference/quick_report_7b2d57c.md \
        results/quick/report.md [--rtol 0.005] [--all]

Prints one line per numeric cell whose relative change exceeds ``--rtol`` (every numeric cell with
``--all``), grouped by table heading, and a summary line; exit code 1 if any cell moved by more than
``--rtol`` (so it can gate a benchmark run), 0 otherwise.  Cells are matched by (table heading, row
label = first column, column header); rows or tables present in only one report are listed as such.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

_NUMBER = re.compile(r"^[+\-−]?\d+(?:\.\d+)?(?:[eE][+\-]?\d+)?")


def _number(cell: str) -> float | None:
    """The leading number of a cell (``"+19 %"`` → 19, ``"1.96"`` → 1.96), else ``None``."""
    m = _NUMBER.match(cell.strip().replace("−", "-"))
    return float(m.group(0).replace("−", "-")) if m else None


def read_tables(path: Path) -> dict[tuple[str, str, str], str]:
    """(heading, row label, column header) → cell text for every markdown table of ``path``."""
    cells: dict[tuple[str, str, str], str] = {}
    heading = ""
    header: list[str] | None = None
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            heading, header = line.lstrip("#").strip(), None
            continue
        if not line.startswith("|"):
            header = None
            continue
        row = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = row
        elif set("".join(row)) <= set("-: "):
            continue
        else:
            label = row[0]
            for col, cell in zip(header[1:], row[1:], strict=False):
                key = (heading, label, col)
                n = 2
                while key in cells:  # repeated row labels within one table
                    key = (heading, f"{label} #{n}", col)
                    n += 1
                cells[key] = cell
    return cells


def compare(ref: Path, new: Path, rtol: float, show_all: bool) -> int:
    a, b = read_tables(ref), read_tables(new)
    moved = 0
    compared = 0
    last_heading = None
    for key in a:
        if key not in b:
            continue
        x, y = _number(a[key]), _number(b[key])
        if x is None or y is None:
            continue
        compared += 1
        rel = abs(y - x) / max(abs(x), 1e-12) if x != y else 0.0
        if rel > rtol:
            moved += 1
        if rel > rtol or show_all:
            if key[0] != last_heading:
                print(f"## {key[0]}")
                last_heading = key[0]
            change = "" if math.isclose(x, 0.0) else f" ({(y - x) / abs(x):+.2%})"
            print(f"  {key[1]} | {key[2]}: {a[key]} -> {b[key]}{change}")
    only_a = sorted({k[0] for k in a} - {k[0] for k in b})
    only_b = sorted({k[0] for k in b} - {k[0] for k in a})
    for h in only_a:
        print(f"only in {ref.name}: table '{h}'")
    for h in only_b:
        print(f"only in {new.name}: table '{h}'")
    print(f"{compared} numeric cells compared, {moved} moved by more than {rtol:.2%}")
    return 1 if moved else 0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reference", type=Path)
    p.add_argument("new", type=Path)
    p.add_argument("--rtol", type=float, default=0.005)
    p.add_argument("--all", action="store_true", help="print every numeric cell, not only the moved ones")
    args = p.parse_args()
    sys.exit(compare(args.reference, args.new, args.rtol, args.all))


if __name__ == "__main__":
    main()
