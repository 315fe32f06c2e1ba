"""The study folder: one netCDF file per run under ``runs/``, written atomically
(:func:`slabtrack.io.results.write_netcdf`: temp file + rename) as soon as the run arrives, and the
``study.json`` manifest.  Killing a study therefore loses at most the runs in flight.

Integrity: every run file records the SHA-256 of its data (attribute ``content_sha256``) and the
manifest the SHA-256 of each file; a resumed study verifies the files it finds and recomputes any that
fail (:func:`verify_run`).  One writer per folder: :class:`FolderLock` (an advisory ``flock`` on
``.slabtrack.lock`` recording PID, host and start time).  ``study.json`` says ``running`` while a
study runs, ``interrupted`` when it stopped early (an exception, Ctrl-C, or found by the next study
or by ``results`` when the recorded writer is gone), else ``complete``/``failed``."""


from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from slabtrack.errors import SlabtrackInputError
from slabtrack.io.atomic import temporary_owner, write_text_atomic
from slabtrack.io.results import file_checksum, read_netcdf, verify_netcdf, write_netcdf
from slabtrack.study.spec import RunSpec

RUNS_FOLDER = "runs"
MANIFEST = "study.json"
LOCK_FILE = ".slabtrack.lock"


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
    #: SHA-256 of each stored run file (computed now, or verified on resume).
    checksums: dict[str, str] = field(default_factory=dict)
    #: runs found on resume whose file failed verification, with the reason (then recomputed).
    recomputed_corrupt: dict[str, str] = field(default_factory=dict)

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


def adopt_legacy_file(out: Path, run: RunSpec, recorded: dict[str, str]) -> None:
    """A run stored under its earlier name (:attr:`RunSpec.legacy_name`, a speed in m/s) is renamed to
    the present one, with its recorded checksum, so the study resumes instead of recomputing it."""
    if run.legacy_name == run.name:
        return
    old, new = Path(out) / RUNS_FOLDER / f"{run.legacy_name}.nc", run_path(out, run)
    if old.exists() and not new.exists():
        os.replace(old, new)
        if run.legacy_name in recorded:
            recorded[run.name] = recorded.pop(run.legacy_name)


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
    """Write one run's file (atomically) and record it; a run already stored in this study is not
    written again (Dask runs a task at least once: a run retried after a lost worker arrives once, but
    the store does not rely on it)."""
    if run.name in result.checksums and run.name in result.computed:
        return
    path = run_path(result.out_dir, run)
    with local_write_locks():
        write_netcdf(ds, path, checksum=True)
    result.checksums[run.name] = file_checksum(path)
    result.computed.append(run.name)
    result.run_times_s[run.name] = float(wall)
    if cpu is not None:
        result.run_cpu_s[run.name] = float(cpu)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(folder: Path) -> None:
    """Temp files of writers killed mid-write (atomic writes never leave them otherwise).  Only files
    whose writer (the PID in the name) is no longer running are removed, never another live
    process's file in flight."""
    for tmp in folder.glob(".*.tmp"):
        owner = temporary_owner(tmp)
        if owner is not None and owner != os.getpid() and _alive(owner):
            continue
        try:
            tmp.unlink()
        except OSError:
            pass


def previous_checksums(out: Path) -> dict[str, str]:
    """run name → file SHA-256 recorded by an earlier study in ``study.json`` (empty if none)."""
    try:
        doc = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
        return {r["name"]: r["sha256"] for r in doc.get("runs", []) if isinstance(r, dict) and r.get("sha256")}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return {}


def verify_run(path: Path, recorded: str | None) -> tuple[str | None, str | None]:
    """(reason the file is not acceptable or ``None``, its SHA-256).  A file whose bytes match the
    checksum the manifest recorded is accepted at once; any other is opened and its data are checked
    against the checksum stored in the file (:func:`slabtrack.io.results.verify_netcdf`)."""
    try:
        digest = file_checksum(path)
    except OSError as err:
        return f"unreadable ({err.strerror or err})", None
    if recorded is not None and digest == recorded:
        return None, digest
    return verify_netcdf(path), digest


def read_manifest(out: str | Path) -> dict[str, Any] | None:
    """The ``study.json`` of ``out`` as a dict, ``None`` if there is none (or it is unreadable)."""
    try:
        doc = json.loads((Path(out) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def manifest_plans(doc: dict[str, Any] | None) -> list[str]:
    """The plan fingerprints a manifest declares (a study and the extensions appended to it); a manifest
    written before plans were recorded is fingerprinted from its run names."""
    if not doc or not doc.get("runs"):
        return []
    plans = doc.get("plans")
    if isinstance(plans, list) and plans:
        return [str(p) for p in plans]
    from slabtrack.study.spec import content_hash

    return [content_hash(sorted({r["name"] for r in doc["runs"] if isinstance(r, dict) and "name" in r}), 16)]


def other_study(out: str | Path, plan: str | Sequence[str] | None) -> dict[str, Any] | None:
    """The manifest of ``out`` if the folder holds the runs of a study whose plans include none of
    ``plan`` (one fingerprint or several, :func:`slabtrack.study.spec.plan_fingerprints`; ``None``: any
    study counts), else ``None``."""
    doc = read_manifest(out)
    plans = manifest_plans(doc)
    accepted = set() if plan is None else ({plan} if isinstance(plan, str) else set(plan))
    if not plans or accepted & set(plans):
        return None
    return doc


def move_aside(folder: str | Path) -> Path:
    """Rename ``folder`` to ``<name>.replaced-<time>`` beside it (one atomic rename: never deleted,
    never half moved); returns the new path."""
    folder = Path(folder)
    stamp = time.strftime("%Y%m%dT%H%M%S")
    for i in range(1000):
        target = folder.with_name(f"{folder.name}.replaced-{stamp}" + (f"-{i}" if i else ""))
        if not target.exists():
            os.rename(folder, target)
            return target
    raise FileExistsError(f"no free name beside {folder}")


def write_manifest(out: Path, result: StudyResult, extra: dict[str, Any] | None, status: str,
                   plans: list[str] | None = None, kept: list[dict[str, Any]] | None = None) -> None:
    """Write ``study.json`` atomically (the previous one stays whole until the new one replaces it):
    ``plans`` are the fingerprints of the plans the folder holds, ``kept`` the run entries of earlier
    plans (``--append``), listed after this study's runs."""
    done = set(result.computed) | set(result.skipped)
    doc = {
        "status": status,
        "plans": list(plans or []),
        "executor": result.executor,
        "wall_time_s": round(result.wall_time_s, 3),
        "n_runs": len(result.runs),
        "n_computed": len(result.computed),
        "n_skipped": len(result.skipped),
        "n_failed": len(result.failed),
        "bases_computed": result.bases_computed,
        "writer": {"pid": os.getpid(), "host": socket.gethostname()},
        "recomputed_corrupt": result.recomputed_corrupt,
        "runs": [
            {
                "name": r.name,
                "sweep": r.sweep,
                "task": r.task,
                "params": r.params,
                "status": "failed" if r.name in result.failed else ("done" if r.name in done else "pending"),
                "error": result.failed.get(r.name),
                "wall_time_s": result.run_times_s.get(r.name),
                "sha256": result.checksums.get(r.name),
            }
            for r in result.runs
        ] + list(kept or []),
        **(extra or {}),
    }
    write_text_atomic(out / MANIFEST, json.dumps(doc, indent=1, sort_keys=False, default=str))




def manifest_status(out: str | Path) -> str | None:
    """The status of the study in ``out``: that of ``study.json``, except that a ``running`` study
    whose writer is gone (no lock held on the folder) is ``interrupted``; ``None`` without manifest."""
    folder = Path(out)
    try:
        doc = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    status = doc.get("status") if isinstance(doc, dict) else None
    if status == "running" and FolderLock.holder(folder) is None:
        return "interrupted"
    return status


# ------------------------------------------------------------------------------------------ lock
_held: dict[Path, list] = {}  # folder → [open file, depth]: re-entrant within one process


class FolderLock:
    """Exclusive advisory lock of an output folder (``flock`` on :data:`LOCK_FILE`).

    A second process exits at once with a :class:`SlabtrackInputError` naming the holder (PID, host,
    start), or with ``wait`` blocks until the folder is free.  The kernel releases the lock of a dead
    process; a lock file still naming a process that is gone is taken over with a warning.  Re-entrant
    within one process (``reproduce`` locks its folder and runs studies inside it)."""

    def __init__(self, folder: str | Path, wait: bool = False, field: str = "--out"):
        self.folder = Path(folder)
        self.wait = wait
        self.field = field
        self._key: Path | None = None

    @staticmethod
    def holder(folder: Path) -> dict | None:
        """The recorded holder if the folder's lock is held by a live process, else ``None``."""
        path = Path(folder) / LOCK_FILE
        if not path.exists():
            return None
        try:
            with open(path, "a+") as fh:
                try:
                    fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
                except OSError:
                    fh.seek(0)
                    try:
                        return json.loads(fh.read() or "{}") or {"pid": "?"}
                    except ValueError:
                        return {"pid": "?"}
                fcntl.flock(fh, fcntl.LOCK_UN)
        except OSError:
            return None
        key = Path(folder).resolve()
        if key in _held:
            return {"pid": os.getpid(), "host": socket.gethostname()}
        return None

    def __enter__(self) -> FolderLock:
        self.folder.mkdir(parents=True, exist_ok=True)
        key = self.folder.resolve()
        if key in _held:
            _held[key][1] += 1
            self._key = key
            return self
        fh = open(self.folder / LOCK_FILE, "a+")  # noqa: SIM115 — held open for the lock's lifetime
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                info = self._read(fh)
                who = f"PID {info.get('pid', '?')} on {info.get('host', '?')} since {info.get('started', '?')}"
                if not self.wait:
                    raise SlabtrackInputError(
                        self.field, f"{self.folder} is in use by another slabtrack process ({who}); "
                        "wait for it to finish or pass --wait") from None
                sys.stderr.write(f"waiting for {self.folder} ({who}) ...\n")
                fcntl.flock(fh, fcntl.LOCK_EX)
            old = self._read(fh)
            if old.get("pid") and old.get("host") == socket.gethostname() and not _alive(int(old["pid"])):
                from slabtrack.config.base import warn_input

                warn_input(self.field, f"taking over the stale lock of {self.folder} (PID {old['pid']} is not running)")
            fh.seek(0)
            fh.truncate()
            fh.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}))
            fh.flush()
        except BaseException:
            fh.close()
            raise
        _held[key] = [fh, 1]
        self._key = key
        return self

    @staticmethod
    def _read(fh: Any) -> dict:
        try:
            fh.seek(0)
            return json.loads(fh.read() or "{}")
        except (OSError, ValueError):
            return {}

    def __exit__(self, *exc: Any) -> None:
        key = self._key
        if key is None or key not in _held:
            return
        _held[key][1] -= 1
        if _held[key][1] > 0:
            return
        fh = _held.pop(key)[0]
        try:
            fh.seek(0)
            fh.truncate()  # an empty file: released cleanly (a PID left behind means the holder died)
            fh.flush()
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
            fh.close()
