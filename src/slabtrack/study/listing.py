"""Reading a study folder back: one row per stored run (:func:`list_runs`) and its CSV summary."""


from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import xarray as xr

from slabtrack.errors import SlabtrackInputError
from slabtrack.io.results import to_json, verify_netcdf
from slabtrack.io.tables import write_csv
from slabtrack.study.store import RUNS_FOLDER


def list_runs(out_dir: str | Path, verify: bool = True) -> list[dict[str, Any]]:
    """One row per stored run of a study folder: name, sweep, task, parameters, seed, wall time, version,
    every scalar (0-d) data variable, and ``status``: ``ok``, or ``corrupt`` with the reason in
    ``error`` (a truncated, empty or garbage file, damaged attributes, data that do not match the
    recorded checksum — checked when ``verify``)."""
    folder = Path(out_dir)
    runs_dir = folder / RUNS_FOLDER if (folder / RUNS_FOLDER).is_dir() else folder
    if not runs_dir.is_dir():
        raise SlabtrackInputError("DIR", f"not a study folder: {folder}")
    rows = []
    for path in sorted(runs_dir.glob("*.nc")):
        if path.name.startswith("."):
            continue
        reason = verify_netcdf(path) if verify else None
        row = None
        if reason is None:
            try:
                row = _row(path)
            except Exception as err:  # noqa: BLE001 — a damaged file is reported, not fatal
                reason = f"unreadable ({type(err).__name__}: {' '.join(str(err).split())[:120]})"
        if row is None:
            row = {"name": path.stem, "status": "corrupt", "error": reason}
        rows.append(row)
    return rows


def _row(path: Path) -> dict[str, Any]:
    with xr.open_dataset(path) as ds:
        attrs = dict(ds.attrs)
        row: dict[str, Any] = {
            "name": path.stem,  # the file's name (an adopted file of an earlier release keeps its old run_name)
            "sweep": attrs.get("sweep", ""),
            "task": attrs.get("task", ""),
        }
        for k, v in json.loads(attrs.get("params_json", "{}")).items():
            row[k] = v if not isinstance(v, (dict, list)) else to_json(v)
        for k, v in json.loads(attrs.get("options_json", "{}")).items():
            row[f"option.{k}"] = v if not isinstance(v, (dict, list)) else to_json(v)
        row["seed"] = attrs.get("seed")
        row["wall_time_s"] = attrs.get("wall_time_s")
        row["slabtrack_version"] = attrs.get("slabtrack_version")
        row["created_utc"] = attrs.get("created_utc")
        for var in ds.data_vars:
            if ds[var].ndim == 0:
                val = ds[var].values.item()
                row[str(var)] = val.decode() if isinstance(val, bytes) else val
    row["status"] = "ok"
    return row


def write_summary_csv(rows: Sequence[dict[str, Any]], target: str | Path) -> Path:
    """The rows of :func:`list_runs` as CSV (union of columns, first-seen order), written atomically."""
    columns: list[str] = []
    for row in rows:
        for k in row:
            if k not in columns:
                columns.append(k)
    return write_csv(target, columns, ([row.get(k) for k in columns] for row in rows))
