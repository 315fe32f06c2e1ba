"""Parameter studies: sweeps expanded into runs, executed serially or on ``dask.distributed``, each run
stored as one netCDF file; resumable.

* A :class:`RunSpec` is one task evaluated on one fully validated config.  Its file name is readable
  (sweep, varied parameters) and ends with a short hash of the task, its options and the *whole*
  resolved config, so a changed base config never reuses a stale file.
* Each result is written atomically (``slabtrack.io.results.write_netcdf``: temp file + rename) as soon
  as it arrives; re-running skips runs whose file exists.  Killing a study therefore loses at most the
  runs in flight.
* Runs whose task needs a modal basis are grouped by the hash of the inputs that define the track model;
  one basis task per group runs first (it fills the on-disk modal cache) and the group's runs depend on it,
  so every basis is computed once even on many workers.
* Dask: by default an in-process ``LocalCluster`` (:func:`local_cluster`: ``n_workers`` processes, 1
  thread each, BLAS/numba single-threaded, the cluster's monitoring callbacks slowed down); with
  ``scheduler_address`` the same runs go to an existing cluster unchanged (workers must share the output
  and modal-cache folders' file system only for the modal cache — results are written by this process).
* Tasks are module-level functions named by string (``"package.module:function"`` or a built-in short
  name), so only strings and plain dicts cross process boundaries.  A worker returns the task's raw
  output and its provenance attributes (a few kB); this process turns them into the Dataset and writes
  the file.  Per worker process the track model and modal basis are built / loaded once (memoised by
  the tasks: :func:`slabtrack.dynamics_studies.track_and_basis`, ``stress_setup``), so a warm cluster
  re-uses them.

A task has the signature ``task(config: SlabtrackConfig, **options) -> xr.Dataset | dict[str, float]``.
Optional attributes on the function: ``basis_task`` (name of the task computing the shared basis,
signature ``basis(config, **basis_options) -> Any``), ``basis_options`` (names of the run options that
select the basis, e.g. the panel state; they enter the basis key), ``uses_seed`` (record
``simulation.seed`` in the results) and ``imports`` (modules a Dask worker imports ahead of the first
run, while the basis is being computed).
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import itertools
import json
import logging
import re
import time
import uuid
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from slabtrack.config import SlabtrackConfig, validate_model
from slabtrack.config.modal import EXECUTION_ONLY_FIELDS
from slabtrack.config.study import SweepConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.io.atomic import write_text_atomic
from slabtrack.io.results import provenance, read_netcdf, to_json, write_netcdf

#: Built-in task names usable in ``[[study.sweeps]]`` (``task = "simulate"``).
BUILTIN_TASKS: dict[str, str] = {
    "co2": "slabtrack.study:task_co2",
    "static_check": "slabtrack.study:task_static_check",
    "simulate": "slabtrack.study:task_simulate",
    "stress": "slabtrack.study:task_stress",
}

#: Config sections that define the dynamic track model and therefore its modal basis (a task adds
#: its own with a ``basis_sections(options)`` attribute, e.g. ``rc`` for a cracked panel).
BASIS_SECTIONS = ("design", "materials", "track", "modal")

RUNS_FOLDER = "runs"
MANIFEST = "study.json"
_UNSAFE = re.compile(r"[^A-Za-z0-9.+-]+")


# --------------------------------------------------------------------------------------------- runs
@dataclass(frozen=True)
class RunSpec:
    """One run: ``task`` on ``config`` (a full, validated config dump without the ``study`` section)."""

    sweep: str
    task: str
    params: dict[str, Any]
    config: dict[str, Any]
    options: dict[str, Any] = field(default_factory=dict)

    # key and name hash the whole config (≈1 ms each) and are asked for many times per run (paths,
    # manifest, task keys): computed once per RunSpec (the fields are not to be mutated).
    @cached_property
    def key(self) -> str:
        """Short content hash of task, options and the resolved config."""
        return _hash({"task": self.task, "options": self.options, "config": _hashable_config(self.config)})

    @cached_property
    def name(self) -> str:
        """Readable, filesystem-safe, unique: ``<sweep>__<param>-<value>__...__<hash>``."""
        parts = [_safe(self.sweep)]
        for path, value in self.params.items():
            parts.append(f"{_safe(path.split('.')[-1])}-{_format_value(value)}")
        for opt, value in self.options.items():
            if isinstance(value, (str, int, float, bool)):
                parts.append(f"{_safe(opt)}-{_format_value(value)}")
        stem = "__".join(parts)
        if len(stem) > 140:
            stem = stem[:140].rstrip("_-.")
        return f"{stem}__{self.key}"

    def filename(self) -> str:
        return f"{self.name}.nc"

    def to_dict(self) -> dict[str, Any]:
        return {"sweep": self.sweep, "task": self.task, "params": self.params, "options": self.options,
                "config": self.config}


def _hashable_config(config: dict[str, Any]) -> dict[str, Any]:
    """The config without fields that do not change a result (where the modal cache lives, which
    complex solver runs: ``config.modal.EXECUTION_ONLY_FIELDS``)."""
    out = {k: v for k, v in config.items() if k != "study"}
    out["modal"] = {k: v for k, v in out.get("modal", {}).items() if k not in EXECUTION_ONLY_FIELDS}
    return out


def _hash(obj: Any, n: int = 10) -> str:
    return hashlib.sha256(to_json(obj).encode()).hexdigest()[:n]


def _safe(text: str) -> str:
    return _UNSAFE.sub("-", text).strip("-") or "x"


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return _safe(f"{value:.6g}")
    if isinstance(value, dict):
        return "+".join(f"{_safe(str(k))}{_format_value(v)}" for k, v in value.items()) or "default"
    if isinstance(value, (list, tuple)):
        return "+".join(_format_value(v) for v in value)
    return _safe(str(value))


def nested_changes(params: dict[str, Any]) -> dict[str, Any]:
    """``{"design.t1": 0.18}`` → ``{"design": {"t1": 0.18}}`` (deep-merged for shared prefixes)."""
    out: dict[str, Any] = {}
    for path, value in params.items():
        keys = path.split(".")
        node = out
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        last = keys[-1]
        if isinstance(value, dict) and isinstance(node.get(last), dict):
            node[last] = {**node[last], **value}
        else:
            node[last] = value
    return out


def make_run(
    base: SlabtrackConfig,
    sweep: str,
    task: str,
    params: dict[str, Any] | None = None,
    options: dict[str, Any] | None = None,
    field_prefix: str = "",
) -> RunSpec:
    """Validate ``base`` with the dotted ``params`` applied and return the run; bad values raise
    :class:`SlabtrackInputError` naming ``<field_prefix>.<field>``."""
    params = dict(params or {})
    try:
        cfg = base.updated(nested_changes(params)) if params else base
    except SlabtrackInputError as err:
        field_name = f"{field_prefix}.{err.field}" if field_prefix else err.field
        raise SlabtrackInputError(field_name, err.message) from None
    resolve_task(task, field=f"{field_prefix}.task" if field_prefix else "task")
    dump = cfg.model_dump(mode="json")
    dump.pop("study", None)
    return RunSpec(sweep=sweep, task=task, params=params, config=dump, options=dict(options or {}))


def expand_sweep(base: SlabtrackConfig, sweep: SweepConfig) -> list[RunSpec]:
    """All runs of one sweep (product or zip of the parameter lists, times the seeds)."""
    names = list(sweep.parameters)
    lists = [sweep.parameters[n] for n in names]
    combos: Iterable[tuple[Any, ...]] = itertools.product(*lists) if sweep.combine == "product" else zip(*lists, strict=True)
    prefix = f"study.sweeps.{sweep.name}"
    runs = []
    for combo in combos:
        params = dict(zip(names, combo, strict=True))
        for seed in sweep.seeds or [None]:
            p = dict(params)
            if seed is not None:
                p["simulation.seed"] = seed
            runs.append(make_run(base, sweep.name, sweep.task, p, sweep.options, field_prefix=prefix))
    return runs


def expand_study(config: SlabtrackConfig, sweeps: Sequence[str] | None = None) -> list[RunSpec]:
    """The runs of the config's ``[[study.sweeps]]`` (optionally only the named ones)."""
    chosen = [s for s in config.study.sweeps if sweeps is None or s.name in sweeps]
    if not chosen:
        raise SlabtrackInputError("study.sweeps", "no sweep defined (add a [[study.sweeps]] table)")
    runs = [r for s in chosen for r in expand_sweep(config, s)]
    _check_unique(runs)
    return runs


def _check_unique(runs: Sequence[RunSpec]) -> None:
    seen: dict[str, RunSpec] = {}
    for r in runs:
        if r.name in seen:
            raise SlabtrackInputError(
                f"study.sweeps.{r.sweep}", f"two runs resolve to the same inputs ({r.name}); remove duplicates"
            )
        seen[r.name] = r


# -------------------------------------------------------------------------------------------- tasks
def resolve_task(name: str, field: str = "task") -> Callable[..., Any]:
    """The task function for a built-in short name or ``"package.module:function"``."""
    target = BUILTIN_TASKS.get(name, name)
    module_name, sep, attr = target.partition(":")
    if not sep or not module_name or not attr:
        known = ", ".join(BUILTIN_TASKS)
        raise SlabtrackInputError(field, f"unknown task {name!r}; use one of {known} or 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
        fn = getattr(module, attr)
    except (ImportError, AttributeError) as err:
        raise SlabtrackInputError(field, f"cannot load task {name!r}: {err}") from None
    if not callable(fn):
        raise SlabtrackInputError(field, f"task {name!r} is not callable")
    return fn


def basis_task_of(run: RunSpec) -> str | None:
    """Name of the basis task the run's task declares (``basis_task`` attribute), else ``None``."""
    return getattr(resolve_task(run.task), "basis_task", None)


def basis_options_of(run: RunSpec) -> dict[str, Any]:
    """The run options that select its basis (the task's ``basis_options`` attribute, e.g. the panel
    state and model); they are passed to the basis task and enter the basis key."""
    names = getattr(resolve_task(run.task), "basis_options", ())
    return {k: run.options[k] for k in names if k in run.options}


def basis_sections_of(run: RunSpec) -> tuple[str, ...]:
    """Config sections the run's basis depends on: :data:`BASIS_SECTIONS` plus the task's
    ``basis_sections(options)`` (so runs that differ there get separate basis tasks)."""
    extra = getattr(resolve_task(run.task), "basis_sections", None)
    return BASIS_SECTIONS + (tuple(extra(basis_options_of(run))) if extra is not None else ())


def basis_key(config: dict[str, Any], options: dict[str, Any] | None = None,
              sections: Sequence[str] = BASIS_SECTIONS) -> str:
    """Hash of the inputs that define the track model (and hence its modal basis)."""
    hashable = _hashable_config(config)
    part: dict[str, Any] = {k: hashable.get(k) for k in sections}
    part["model"] = config.get("simulation", {}).get("model")
    part["options"] = options or {}
    return _hash(part, 16)


def _check_dependencies(dependencies: Sequence[Any]) -> None:
    for dep in dependencies:
        if isinstance(dep, dict) and dep.get("error"):
            raise RuntimeError(f"basis: {dep['error']}")


def _run_task(run: dict[str, Any], name: str | None = None, key: str | None = None
              ) -> tuple[Any, dict[str, Any], float, float]:
    """Run one task: (raw output, provenance attributes, wall time, CPU time of this thread)."""
    spec = RunSpec(**run)
    fn = resolve_task(spec.task)
    cfg = validate_model(SlabtrackConfig, spec.config)
    t0, c0 = time.perf_counter(), time.thread_time()
    out = fn(cfg, **spec.options)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    uses_seed = getattr(fn, "uses_seed", False) or "simulation.seed" in spec.params
    attrs = provenance(
        inputs=spec.config,
        seed=cfg.simulation.seed if uses_seed else None,
        run_name=name or spec.name,
        run_key=key or spec.key,
        sweep=spec.sweep,
        task=spec.task,
        params_json=to_json(spec.params),
        options_json=to_json(spec.options),
        wall_time_s=float(wall),
    )
    return out, attrs, wall, cpu


def _to_dataset(out: Any, attrs: dict[str, Any]) -> xr.Dataset:
    ds = as_dataset(out)
    ds.attrs.update(attrs)
    return ds


def execute_run(run: dict[str, Any], *_dependencies: Any) -> tuple[xr.Dataset, float]:
    """Run one task (in a worker or in-process); returns the dataset with provenance and the wall time.

    ``_dependencies`` (e.g. the basis future's token) only order the execution."""
    _check_dependencies(_dependencies)
    out, attrs, wall, _ = _run_task(run)
    return _to_dataset(out, attrs), wall


def _execute_run_remote(run: dict[str, Any], name: str, key: str, *_dependencies: Any
                        ) -> tuple[Any, dict[str, Any], float, float]:
    """:func:`execute_run` on a Dask worker: returns the raw output (a dict of arrays, or a Dataset)
    and the attributes; the client builds the Dataset.  Name and key come from the client (no
    re-hashing of the config), and the worker never creates an xarray object for a dict output
    (xarray's first Variable imports dask.array, ≈0.5 s per fresh worker)."""
    _check_dependencies(_dependencies)
    out, attrs, wall, cpu = _run_task(run, name, key)
    if not isinstance(out, (xr.Dataset, dict)):  # as as_dataset would, before trying to ship it back
        raise TypeError(f"a task must return an xarray.Dataset or a dict, got {type(out).__name__}")
    return out, attrs, wall, cpu


def execute_basis(task: str, config: dict[str, Any], options: dict[str, Any] | None = None, *_dependencies: Any) -> Any:
    """Compute (or load from the on-disk cache) the basis shared by a group of runs; returns a token.

    ``_dependencies`` (an earlier basis) only order the execution (``max_parallel_bases``)."""
    t0 = time.perf_counter()
    try:
        fn = resolve_task(task)
        cfg = validate_model(SlabtrackConfig, config)
        token = fn(cfg, **(options or {}))
    except Exception as err:  # noqa: BLE001 — reported by every run of the group, not by later bases
        return {"error": _describe(err), "wall_time_s": time.perf_counter() - t0}
    return {"token": token if isinstance(token, (str, int, float, type(None))) else str(type(token)),
            "wall_time_s": time.perf_counter() - t0}


def _warm_up(tasks: Sequence[str]) -> int:
    """Import the modules of ``tasks`` (their module and the ``imports`` attribute) in this worker; run
    ahead of the first run while the basis is computed elsewhere.  Returns how many modules."""
    n = 0
    for name in tasks:
        try:
            fn = resolve_task(name)
            for module in getattr(fn, "imports", ()):
                importlib.import_module(module)
                n += 1
        except Exception:  # noqa: BLE001 — a warm-up failure shows up (properly) in the run itself
            pass
    return n


def as_dataset(out: Any) -> xr.Dataset:
    """A task's output as a Dataset (a dict of scalars/arrays becomes data variables)."""
    if isinstance(out, xr.Dataset):
        return out
    if isinstance(out, dict):
        data = {}
        for k, v in out.items():
            arr = np.asarray(v)
            if arr.dtype == object:
                raise TypeError(f"task output {k!r} is not numeric or string")
            data[k] = (tuple(f"{k}_dim{i}" for i in range(arr.ndim)), arr)
        return xr.Dataset(data)
    raise TypeError(f"a task must return an xarray.Dataset or a dict, got {type(out).__name__}")


# ---------------------------------------------------------------------------------------- executor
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


def run_study(
    runs: Sequence[RunSpec],
    out_dir: str | Path,
    *,
    executor: str = "dask",
    n_workers: int = 2,
    threads_per_worker: int = 1,
    scheduler_address: str | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    manifest: dict[str, Any] | None = None,
    max_parallel_bases: int | None = None,
) -> StudyResult:
    """Execute ``runs`` into ``out_dir/runs/``, skipping completed ones; see the module docstring.

    ``max_parallel_bases`` limits how many basis tasks run at the same time on Dask (memory of large
    3D models); ``None``: no limit.

    ``on_start(n_pending)`` is called once before the first task (to size a progress bar), then
    ``progress(1)`` after every finished run.  Failures of individual runs are collected in
    :attr:`StudyResult.failed` (the others still run); bad input raises at once."""
    out = Path(out_dir)
    (out / RUNS_FOLDER).mkdir(parents=True, exist_ok=True)
    _check_unique(runs)
    _remove_stale_temporaries(out / RUNS_FOLDER)
    t0 = time.perf_counter()
    result = StudyResult(out_dir=out, runs=list(runs))
    pending = []
    for r in runs:
        if run_path(out, r).exists():
            result.skipped.append(r.name)
        else:
            pending.append(r)
    groups = _basis_groups(pending)
    if on_start is not None:
        on_start(len(pending) + len(groups))  # progress counts the basis tasks too
    _write_manifest(out, result, manifest, status="running")
    if pending:
        if executor == "serial" and scheduler_address is None:
            result.executor = "serial"
            _run_serial(pending, groups, result, progress)
        elif executor in ("dask", "serial"):
            _run_dask(pending, groups, result, progress, n_workers, threads_per_worker, scheduler_address,
                      max_parallel_bases)
        else:
            raise SlabtrackInputError("study.executor", f"unknown executor {executor!r}; use dask or serial")
    result.wall_time_s = time.perf_counter() - t0
    _write_manifest(out, result, manifest, status="complete" if result.ok else "failed")
    return result


def _basis_groups(pending: Sequence[RunSpec]) -> dict[str, tuple[str, dict[str, Any], dict[str, Any]]]:
    """basis key → (basis task, config of its first run, basis options), for runs that need a basis."""
    groups: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {}
    for r in pending:
        g = _group_of(r)
        if g is not None:
            groups.setdefault(g, (basis_task_of(r), r.config, basis_options_of(r)))
    return groups


def _group_of(run: RunSpec) -> str | None:
    task = basis_task_of(run)
    return None if task is None else f"{task}|{basis_key(run.config, basis_options_of(run), basis_sections_of(run))}"


@contextlib.contextmanager
def _local_write_locks() -> Iterator[None]:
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


def _store(result: StudyResult, run: RunSpec, ds: xr.Dataset, wall: float, cpu: float | None = None) -> None:
    with _local_write_locks():
        write_netcdf(ds, run_path(result.out_dir, run))
    result.computed.append(run.name)
    result.run_times_s[run.name] = float(wall)
    if cpu is not None:
        result.run_cpu_s[run.name] = float(cpu)


def _run_serial(pending, groups, result: StudyResult, progress) -> None:
    bases: dict[str, Any] = {}
    basis_errors: dict[str, str] = {}
    for run in pending:
        group = _group_of(run)
        if group is not None and group not in bases and group not in basis_errors:
            task, cfg, opts = groups[group]
            token = execute_basis(task, cfg, opts)
            if token.get("error"):
                basis_errors[group] = token["error"]
            else:
                bases[group] = token
                result.bases_computed += 1
            if progress is not None:
                progress(1)
        if group in basis_errors:
            result.failed[run.name] = f"basis: {basis_errors[group]}"
        else:
            try:
                out, attrs, wall, cpu = _run_task(run.to_dict(), run.name, run.key)
                _store(result, run, _to_dataset(out, attrs), wall, cpu)
            except SlabtrackInputError:
                raise
            except Exception as err:  # noqa: BLE001
                result.failed[run.name] = _describe(err)
        if progress is not None:
            progress(1)


#: Dask settings of :func:`local_cluster`.  The defaults poll several times a second in every process
#: (worker profiler every 10 ms, event-loop tick every 20 ms, system and memory monitors): measured
#: ≈0.12 CPU-s per second of wall time for a 2-worker cluster sitting idle, ≈0.015 with these — on 2
#: cores that was ≈6 % of the machine taken from the runs.  Work stealing stays on.
QUIET_CLUSTER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.tick.limit": "30s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.system-monitor.disk": False,
    "distributed.worker.memory.monitor-interval": "1s",
}


def local_cluster(n_workers: int = 2, threads_per_worker: int = 1, **kwargs: Any) -> Any:
    """The ``distributed.LocalCluster`` :func:`run_study` starts: ``n_workers`` processes ×
    ``threads_per_worker`` threads, single-threaded BLAS/OpenMP/numba in every worker (no
    oversubscription of the cores by the workers' own thread pools), no dashboard, quiet monitoring
    (:data:`QUIET_CLUSTER_CONFIG`), no per-worker memory limit.  ``kwargs`` go to ``LocalCluster``."""
    import dask
    from distributed import LocalCluster

    # BLAS/OpenMP must be limited before numpy loads (distributed's default pre-spawn-environ already
    # does, and sets them in this process too); numba only reads NUMBA_NUM_THREADS when imported, which
    # a worker does after its environment is set, so it need not leak into this process.  A variable
    # already set in the environment wins (distributed's rule).
    pre_spawn = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        pre_spawn.setdefault(var, 1)
    environ = {"NUMBA_NUM_THREADS": 1, **(dask.config.get("distributed.nanny.environ", default={}) or {})}
    # No per-worker memory limit: the default (machine memory / n_workers, terminate at 95 %) killed
    # the worker computing a 0.11 m cracked-panel basis (≈ 10 GiB) and the retry started it afresh.
    options: dict[str, Any] = {"n_workers": n_workers, "threads_per_worker": threads_per_worker,
                               "processes": True, "dashboard_address": None, "silence_logs": logging.ERROR,
                               "memory_limit": 0}
    with dask.config.set({**QUIET_CLUSTER_CONFIG, "distributed.nanny.pre-spawn-environ": pre_spawn,
                          "distributed.nanny.environ": environ}):
        return LocalCluster(**{**options, **kwargs})


def _submit_warm_up(client: Any, pending: Sequence[RunSpec]) -> list[Any]:
    """One warm-up task per worker (imports of the tasks' modules), ahead of everything else: the
    workers not computing the basis would otherwise sit idle until it is done and only then import."""
    tasks = sorted({r.task for r in pending} | {t for r in pending if (t := basis_task_of(r)) is not None})
    if not any(getattr(resolve_task(t), "imports", ()) for t in tasks):
        return []
    try:
        workers = list(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 — warm-up is an optimisation only
        return []
    return [client.submit(_warm_up, tasks, key=f"warm-up-{i}-{uuid.uuid4().hex[:8]}", workers=[w],
                          allow_other_workers=False, pure=False, priority=100)
            for i, w in enumerate(workers)]


def _run_dask(pending, groups, result: StudyResult, progress, n_workers, threads_per_worker, address,
              max_parallel_bases: int | None = None) -> None:
    from distributed import Client, as_completed

    cluster = None
    # set_as_default=False: do not hijack the caller's default client (nor make xarray use
    # distributed locks for our writes, see _local_write_locks)
    if address is None:
        cluster = local_cluster(n_workers, threads_per_worker)
        client = Client(cluster, set_as_default=False)
        result.executor = f"dask LocalCluster ({n_workers} workers × {threads_per_worker} thread)"
    else:
        try:
            client = Client(address, timeout="20s", set_as_default=False)
        except OSError as err:
            raise SlabtrackInputError("study.scheduler_address", f"cannot connect to {address}: {err}") from None
        result.executor = f"dask scheduler {address}"
    try:
        _warm_up_futures = _submit_warm_up(client, pending)  # held until the end (a released future may be cancelled)
        basis_futures: dict[str, Any] = {}
        order: list[Any] = []
        for g, (task, cfg, opts) in groups.items():
            # at most max_parallel_bases at a time: basis k waits for basis k - max_parallel_bases
            deps = [order[-max_parallel_bases]] if max_parallel_bases and len(order) >= max_parallel_bases else []
            fut = client.submit(execute_basis, task, cfg, opts, *deps, key=f"basis-{g.split('|')[-1]}",
                                pure=False, priority=10)
            basis_futures[g] = fut
            order.append(fut)
        futures = {}
        for run in pending:
            deps = [basis_futures[g]] if (g := _group_of(run)) is not None else []
            fut = client.submit(_execute_run_remote, run.to_dict(), run.name, run.key, *deps,
                                key=f"run-{run.name}", pure=False)
            futures[fut] = run
        basis_set = set(order)
        for fut in as_completed(list(futures) + order, loop=client.loop):
            if fut in basis_set:
                if progress is not None:
                    progress(1)
                continue
            run = futures.pop(fut)
            try:
                out, attrs, wall, cpu = fut.result()
                _store(result, run, _to_dataset(out, attrs), wall, cpu)
            except SlabtrackInputError:
                raise
            except Exception as err:  # noqa: BLE001
                result.failed[run.name] = _describe(err)
            if progress is not None:
                progress(1)
        result.bases_computed = sum(1 for f in basis_futures.values()
                                    if f.status == "finished" and not f.result().get("error"))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def _remove_stale_temporaries(folder: Path) -> None:
    """Temp files of runs killed mid-write (atomic writes never leave them otherwise)."""
    for tmp in folder.glob(".*.tmp"):
        try:
            tmp.unlink()
        except OSError:
            pass


def _write_manifest(out: Path, result: StudyResult, extra: dict[str, Any] | None, status: str) -> None:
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


def run_config_study(
    config: SlabtrackConfig,
    out_dir: str | Path | None = None,
    *,
    scheduler_address: str | None = None,
    executor: str | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
) -> StudyResult:
    """Expand and run the ``[[study.sweeps]]`` of ``config`` with its ``[study]`` executor settings."""
    st = config.study
    runs = expand_study(config)
    return run_study(
        runs,
        out_dir if out_dir is not None else st.output_dir,
        executor=executor or st.executor,
        n_workers=st.n_workers,
        threads_per_worker=st.threads_per_worker,
        scheduler_address=scheduler_address or st.scheduler_address,
        progress=progress,
        on_start=on_start,
        manifest={"config": config.model_dump(mode="json")},
        max_parallel_bases=st.max_parallel_bases,
    )


# ------------------------------------------------------------------------------------------ listing
def list_runs(out_dir: str | Path) -> list[dict[str, Any]]:
    """One row per stored run of a study folder: name, sweep, task, parameters, seed, wall time, version,
    and every scalar (0-d) data variable.  Reads attributes and scalars only (files are opened lazily)."""
    folder = Path(out_dir)
    runs_dir = folder / RUNS_FOLDER if (folder / RUNS_FOLDER).is_dir() else folder
    if not runs_dir.is_dir():
        raise SlabtrackInputError("DIR", f"not a study folder: {folder}")
    rows = []
    for path in sorted(runs_dir.glob("*.nc")):
        if path.name.startswith("."):
            continue
        with xr.open_dataset(path) as ds:
            attrs = dict(ds.attrs)
            row: dict[str, Any] = {
                "name": attrs.get("run_name", path.stem),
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
        rows.append(row)
    return rows


def write_summary_csv(rows: Sequence[dict[str, Any]], target: str | Path) -> Path:
    """The rows of :func:`list_runs` as CSV (union of columns, first-seen order), written atomically."""
    import csv
    import io

    columns: list[str] = []
    for row in rows:
        for k in row:
            if k not in columns:
                columns.append(k)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
    return write_text_atomic(target, buf.getvalue())


# ----------------------------------------------------------------------------------- built-in tasks
def task_co2(config: SlabtrackConfig) -> dict[str, float]:
    """Cement CO2 per metre of the config's design (paper Eq. 1); a cheap task for tests and examples."""
    from slabtrack.codes.co2 import concrete_co2_per_m

    d = config.design
    mat = config.materials
    c_panel = mat.concrete_class(d.panel_class, field="design.panel_class").require_cement_content()
    co2 = concrete_co2_per_m(mat.alpha_c, c_panel, d.w1, d.t1, mat.roadbed.cement_content, d.w2, d.t2)
    return {"co2_kg_per_m": float(co2), "t1_m": d.t1, "t2_m": d.t2}


def task_static_check(config: SlabtrackConfig) -> dict[str, float]:
    """Static EN 16432-2-style check of the config's design: every safety factor and the smallest."""
    from slabtrack.static.chain import CHECK_NAMES, StaticChain

    d = config.design
    ch = StaticChain(config.static, config.materials, d.panel_class)
    r = ch.evaluate(np.asarray(d.t1), np.asarray(d.t2), np.asarray(d.w1), np.asarray(d.w2))
    out = {f"sf_{n}": float(np.asarray(r[f"sf_{n}"]).reshape(-1)[0]) for n in CHECK_NAMES}
    out["min_sf"] = min(out.values())
    out["passed"] = int(out["min_sf"] >= 1.0)
    out["co2_kg_per_m"] = float(np.asarray(ch.co2(d.t1, d.t2, d.w1, d.w2)).reshape(-1)[0])
    return out


def basis_simulate(config: SlabtrackConfig, panel_state: str = "uncracked") -> str:
    """Track model and modal basis of a passage, once per design (on-disk cache ``modal.cache_dir``)."""
    from slabtrack.dynamics_studies import track_and_basis

    _, basis = track_and_basis(config, panel_state, config.simulation.model)
    return str(basis.meta.get("cache_key", ""))


def task_simulate(config: SlabtrackConfig, panel_state: str = "uncracked") -> dict[str, Any]:
    """One vehicle passage (``irregularity.track_class``, ``simulation.speed/seed/model``): the
    contact-force statistics of ``Passage.summary`` (F/P0 over the evaluation zone)."""
    from slabtrack.dynamics_studies import run_passage

    p = run_passage(config, config.irregularity.track_class, config.simulation.speed, config.simulation.seed,
                    panel_state, config.simulation.model, n_chunks=1)
    s = p.summary()
    out: dict[str, Any] = {k: v for k, v in s.items() if isinstance(v, (int, float))}
    out["max_contact_force_ratio_per_wheel"] = np.asarray(s["max_contact_force_ratio_per_wheel"], dtype=float)
    return out


def _cracked_panel_sections(options: dict[str, Any]) -> tuple[str, ...]:
    """A cracked panel's stiffness comes from the RC model (``rc`` section); an uncracked one's not."""
    return () if options.get("panel_state", "uncracked") == "uncracked" else ("rc",)


task_simulate.basis_task = "slabtrack.study:basis_simulate"
task_simulate.basis_options = ("panel_state",)
task_simulate.basis_sections = _cracked_panel_sections
task_simulate.uses_seed = True
task_simulate.imports = ("slabtrack.dynamics_studies",)
basis_simulate.imports = task_simulate.imports


def task_stress(config: SlabtrackConfig, panel_state: str = "uncracked") -> dict[str, float]:
    """Stress maxima in the panel for one passage on the 3D model (paper Figs 9–11 numbers)."""
    from slabtrack.stress.analysis import stress_analysis

    f = stress_analysis(config, panel_state=panel_state, frames=0)
    return {k: float(v) for k, v in f.summary().items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def basis_stress(config: SlabtrackConfig, panel_state: str = "uncracked") -> str:
    from slabtrack.stress.analysis import stress_setup

    _, _, basis = stress_setup(config, panel_state)
    return str(basis.meta.get("cache_key", ""))


def _stress_basis_sections(options: dict[str, Any]) -> tuple[str, ...]:
    """The stress basis also stores per-mode resultants at the ``stress`` section's points."""
    return ("stress",) + _cracked_panel_sections(options)


task_stress.basis_task = "slabtrack.study:basis_stress"
task_stress.basis_options = ("panel_state",)
task_stress.basis_sections = _stress_basis_sections
task_stress.uses_seed = True
task_stress.imports = ("slabtrack.dynamics_studies", "slabtrack.stress.analysis")
basis_stress.imports = task_stress.imports
