"""CSV tables: one writer for every study output (atomic write, optional ``#`` comment lines)."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

from slabtrack.io.atomic import write_text_atomic


def _cell(v: object) -> object:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{v:.10g}" if isinstance(v, float) else v


def write_csv(
    path: str | Path, header: Sequence[str], rows: Iterable[Sequence[object]], comments: Sequence[str] = ()
) -> Path:
    """Write ``rows`` under ``header`` to ``path`` atomically; floats with 10 significant digits,
    None/NaN/inf as empty cells; each of ``comments`` becomes a leading ``# `` line."""
    buf = io.StringIO()
    for line in comments:
        buf.write(f"# {line}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_cell(v) for v in row])
    return write_text_atomic(Path(path), buf.getvalue())
