"""The study folder: one netCDF file per run under ``runs/``, written atomically
(:func:`slabtrack.io.results.write_netcdf`: temp file + rename) as soon as the run arrives, and the
``study.json`` manifest.  Killing a study therefore loses at most the runs in flight."""


from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.results import read_netcdf, write_netcdf
from slabtrack.study.spec import RunSpec

RUNS_FOLDER = "runs"
MANIFEST = "study.json"


@dataclass
class StudyResult:
    """What a study did: runs computed now, runs found complete, failures, timings."""

    out_dir: Path
    runs: list[RunSpec]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    bases_computed: int = 0
    wall_time_s: float = 0.0
    run_times_s: dict[str, float] = field(default_factory=dict)
    executor: str = "serial"
    #: CPU seconds of each computed run's task (the thread that ran it; excludes executor overhead).
    run_cpu_s: dict[str, float] = field(default_factory=dict)

    def path(self, run: RunSpec | str) -> Path:
        name = run if isinstance(run, str) else run.name
        return self.out_dir / RUNS_FOLDER / f"{name}.nc"

    def load(self, run: RunSpec | str) -> xr.Dataset:
        return read_netcdf(self.path(run))

    @property
    def ok(self) -> bool:
        return not self.failed


def run_path(out_dir: str | Path, run: RunSpec) -> Path:
    return Path(out_dir) / RUNS_FOLDER / run.filename()


@contextlib.contextmanager
def local_write_locks() -> Iterator[None]:
    """xarray picks its netCDF write lock from the active dask scheduler: with a ``distributed.Client``
    alive in this process every lock operation of a write is a round trip to the scheduler (≈60 ms CPU
    and 0.1–0.25 s wall per file measured, instead of 5 ms).  Each run is written to its own temporary
    file by this process only, so the in-process locks are the right ones."""
    try:
        import dask
    except ImportError:  # pragma: no cover — xarray then uses threading locks anyway
        yield
        return
    with dask.config.set(scheduler="synchronous"):
        yield


def store_run(result: StudyResult, run: RunSpec, ds: xr.Dataset, wall: float, cpu: float | None = None) -> None:
    with local_write_locks():
        write_netcdf(ds, run_path(result.out_dir, run))
    result.computed.append(run.name)
    result.run_times_s[run.name] = float(wall)
    if cpu is not None:
        result.run_cpu_s[run.name] = float(cpu)


def remove_stale_temporaries(folder: Path) -> None:
    """Temp files of runs killed mid-write (atomic writes never leave them otherwise)."""
    for tmp in folder.glob(".*.tmp"):
        try:
            tmp.unlink()
        except OSError:
            pass


def write_manifest(out: Path, result: StudyResult, extra: dict[str, Any] | None, status: str) -> None:
    done = set(result.computed) | set(result.skipped)
    doc = {
        "status": status,
        "executor": result.executor,
        "wall_time_s": round(result.wall_time_s, 3),
        "n_runs": len(result.runs),
        "n_computed": len(result.computed),
        "n_skipped": len(result.skipped),
        "n_failed": len(result.failed),
        "bases_computed": result.bases_computed,
        "runs": [
            {
                "name": r.name,
                "sweep": r.sweep,
                "task": r.task,
                "params": r.params,
                "status": "failed" if r.name in result.failed else ("done" if r.name in done else "pending"),
                "error": result.failed.get(r.name),
                "wall_time_s": result.run_times_s.get(r.name),
            }
            for r in result.runs
        ],
        **(extra or {}),
    }
    write_text_atomic(out / MANIFEST, json.dumps(doc, indent=1, sort_keys=False, default=str))


