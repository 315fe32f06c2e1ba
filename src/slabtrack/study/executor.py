"""Executing the runs of a study, serially or on ``dask.distributed``; resumable.

* Runs whose task needs a modal basis are grouped by the hash of the inputs that define the track model;
  one basis task per group runs first (it fills the on-disk modal cache) and the group's runs depend on it,
  so every basis is computed once even on many workers.
* Dask: by default an in-process ``LocalCluster`` (:func:`local_cluster`: ``n_workers`` processes, 1
  thread each, BLAS/numba single-threaded, the cluster's monitoring callbacks slowed down); with
  ``scheduler_address`` the same runs go to an existing cluster unchanged (workers must share the output
  and modal-cache folders' file system only for the modal cache — results are written by this process).
* Only task names, plain dicts and the tasks' raw outputs cross process boundaries.  A worker returns the
  task's raw output and its provenance attributes (a few kB); this process turns them into the Dataset and
  writes the file.  Per worker process the track model and modal basis are built / loaded once (memoised
  by the tasks: :func:`slabtrack.dynamics.passage.track_and_basis`, ``stress_setup``), so a warm cluster
  re-uses them.
"""


from __future__ import annotations

import importlib
import time
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from slabtrack.config import SlabtrackConfig, validate_model
from slabtrack.errors import SlabtrackInputError, enter_stage
from slabtrack.io.atomic import is_disk_full
from slabtrack.io.results import provenance, to_json
from slabtrack.study.cluster import (  # noqa: F401  (re-exported: the executor's public API)
    DEFAULT_WORKER_LOSSES,
    QUIET_CLUSTER_CONFIG,
    check_scheduler_address,
    connect_scheduler,
    kernel_threads,
    local_cluster,
)
from slabtrack.study.spec import (
    RunSpec,
    basis_key,
    check_unique,
    expand_study,
    plan_fingerprint,
    plan_fingerprints,
)
from slabtrack.study.store import (
    RUNS_FOLDER,
    FolderLock,
    StudyResult,
    adopt_legacy_file,
    manifest_plans,
    move_aside,
    other_study,
    previous_checksums,
    read_manifest,
    remove_stale_temporaries,
    run_path,
    store_run,
    verify_run,
    write_manifest,
)
from slabtrack.study.tasks import basis_options_of, basis_sections_of, basis_task_of, resolve_task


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
    uses_seed = fn.uses_seed or "simulation.seed" in spec.params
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
        if is_disk_full(err):  # the cache entry cannot be stored: the study stops (space must be freed)
            raise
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
            for module in fn.imports:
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
    wait: bool = False,
    scheduler_timeout: float = 10.0,
    client: Any | None = None,
    existing: str = "refuse",
    max_worker_losses: int = DEFAULT_WORKER_LOSSES,
) -> StudyResult:
    """Execute ``runs`` into ``out_dir/runs/``, skipping completed ones; see the module docstring.

    ``max_parallel_bases`` limits how many basis tasks run at the same time on Dask (memory of large
    3D models); ``None``: no limit.

    ``on_start(n_pending)`` is called once before the first task (to size a progress bar), then
    ``progress(1)`` after every finished run.  Failures of individual runs are collected in
    :attr:`StudyResult.failed` (the others still run); bad input raises at once.

    The folder is locked for the study (:class:`~slabtrack.study.store.FolderLock`; ``wait``: block
    until another writer is done instead of failing); run files found there are verified first and
    recomputed if corrupt; ``scheduler_timeout`` bounds the connection attempt to ``scheduler_address``.
    ``client``: a Dask client the caller keeps across several studies (e.g. the batches of a design
    search, :class:`slabtrack.design.evaluate.StudyEvaluator`), used instead of a new LocalCluster and
    left open.

    A folder belongs to one study (``study.json`` records the fingerprints of the plans it holds,
    :func:`~slabtrack.study.spec.plan_fingerprint`).  A folder holding another plan's runs is refused
    (``existing = "refuse"``, :class:`SlabtrackInputError` naming ``--out``), extended (``"append"``:
    both kept, the manifests merged) or moved aside first (``"overwrite"``:
    :func:`~slabtrack.study.store.move_aside`, one atomic rename, never a deletion)."""
    out = Path(out_dir)
    check_unique(runs)
    if executor not in ("dask", "serial"):
        raise SlabtrackInputError("study.executor", f"unknown executor {executor!r}; use dask or serial")
    if existing not in ("refuse", "append", "overwrite"):
        raise ValueError(f"existing must be refuse, append or overwrite, got {existing!r}")
    plan = plan_fingerprint(runs)
    other = other_study(out, plan_fingerprints(runs))
    if other is not None and existing == "refuse":
        raise SlabtrackInputError("--out", other_study_message(out, other))
    own = None
    if client is None and scheduler_address is not None:  # before anything is written: a wrong address fails fast
        client = own = connect_scheduler(scheduler_address, scheduler_timeout)
    enter_stage("study")  # the folder is made and runs start: every input error comes before this
    try:
        if other is not None and existing == "overwrite":
            with FolderLock(out, wait=wait):
                aside = move_aside(out)
            from slabtrack.config.base import warn_input

            warn_input("--out", f"the earlier study in {out} was moved to {aside}")
        with FolderLock(out, wait=wait):
            return _run_locked(runs, out, executor, n_workers, threads_per_worker, client, scheduler_address,
                               progress, on_start, manifest, max_parallel_bases, plan, max_worker_losses)
    finally:
        if own is not None:
            own.close()


def other_study_message(out: Path, doc: dict[str, Any]) -> str:
    """The one-line refusal of a folder that holds another study's runs."""
    n = len(doc.get("runs") or [])
    return (f"{out} holds the {n} runs of another study (a different plan); pass --append to add this "
            "study's runs to it, --overwrite to move it aside first, or choose another --out")


def _plans_and_kept(out: Path, runs: Sequence[RunSpec], plan: str) -> tuple[list[str], list[dict[str, Any]]]:
    """The plans the folder will hold and the earlier plans' run entries to keep in the manifest."""
    doc = read_manifest(out)
    own = set(plan_fingerprints(runs))  # this plan, also under its earlier run names
    plans = [p for p in manifest_plans(doc) if p not in own] + [plan]
    names = {r.name for r in runs} | {r.legacy_name for r in runs}
    kept = [r for r in (doc or {}).get("runs", []) if isinstance(r, dict) and r.get("name") not in names]
    return plans, kept


def _run_locked(runs, out: Path, executor, n_workers, threads_per_worker, client, scheduler_address,
                progress, on_start, manifest, max_parallel_bases, plan: str, max_worker_losses: int) -> StudyResult:
    from slabtrack.config.base import warn_input

    (out / RUNS_FOLDER).mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out / RUNS_FOLDER)
    remove_stale_temporaries(out)  # a manifest write killed half-way
    t0 = time.perf_counter()
    result = StudyResult(out_dir=out, runs=list(runs))
    recorded = previous_checksums(out)
    pending = []
    for r in runs:
        path = run_path(out, r)
        adopt_legacy_file(out, r, recorded)
        if path.exists():
            reason, digest = verify_run(path, recorded.get(r.name))
            if reason is None:
                result.skipped.append(r.name)
                result.checksums[r.name] = digest or ""
                continue
            result.recomputed_corrupt[r.name] = reason
            warn_input(f"runs/{path.name}", f"{reason}; recomputing it")
        pending.append(r)
    groups = _basis_groups(pending)
    if on_start is not None:
        on_start(len(pending) + len(groups))  # progress counts the basis tasks too
    plans, kept = _plans_and_kept(out, runs, plan)

    def record(status: str) -> None:
        write_manifest(out, result, manifest, status=status, plans=plans, kept=kept)

    record("running")
    try:
        if pending:
            if executor == "serial" and client is None:
                result.executor = "serial"
                _run_serial(pending, groups, result, progress, threads_per_worker)
            else:
                _run_dask(pending, groups, result, progress, n_workers, threads_per_worker, client,
                          scheduler_address, max_parallel_bases, max_worker_losses)
    except BaseException:
        result.wall_time_s = time.perf_counter() - t0
        try:
            record("interrupted")
        except OSError:  # e.g. the disk is full: the previous manifest stays whole (atomic writes)
            pass
        raise
    result.wall_time_s = time.perf_counter() - t0
    record("complete" if result.ok else "failed")
    return result


def _basis_groups(pending: Sequence[RunSpec]) -> dict[str, tuple[str, dict[str, Any], dict[str, Any]]]:
    """basis key → (basis task, config of its first run, basis options), for runs that need a basis."""
    groups: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {}
    for r in pending:
        g = basis_group_of(r)
        if g is not None:
            groups.setdefault(g, (basis_task_of(r), r.config, basis_options_of(r)))
    return groups


def basis_group_of(run: RunSpec) -> str | None:
    task = basis_task_of(run)
    return None if task is None else f"{task}|{basis_key(run.config, basis_options_of(run), basis_sections_of(run))}"


def _run_serial(pending, groups, result: StudyResult, progress, threads: int = 1) -> None:
    bases: dict[str, Any] = {}
    basis_errors: dict[str, str] = {}
    for run in pending:
        group = basis_group_of(run)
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
            def compute(run: RunSpec = run) -> tuple[Any, dict[str, Any], float, float]:
                with kernel_threads(threads):  # as on a Dask worker (the basis is shared through the cache)
                    return _run_task(run.to_dict(), run.name, run.key)

            _store_or_record_failure(result, run, compute)
        if progress is not None:
            progress(1)


def _store_or_record_failure(result: StudyResult, run: RunSpec,
                             produce: Callable[[], tuple[Any, dict[str, Any], float, float]]) -> None:
    """Store the run's output (``produce()``: raw output, attributes, wall and CPU time), or record its
    failure so the other runs go on; bad input still stops the study."""
    try:
        out, attrs, wall, cpu = produce()
        store_run(result, run, _to_dataset(out, attrs), wall, cpu)
    except SlabtrackInputError:
        raise
    except OSError as err:
        if is_disk_full(err):  # every later write would fail too: stop, the finished runs are kept
            raise
        result.failed[run.name] = _describe(err)
    except Exception as err:  # noqa: BLE001 — one run's failure is reported, the others still run
        if type(err).__name__ == "KilledWorker":  # Dask gave up after the bounded retries
            result.failed[run.name] = ("lost: its Dask worker process died on every attempt (retried up to "
                                       f"study.max_worker_losses times): {_describe(err)}")
        else:
            result.failed[run.name] = _describe(err)


def _submit_warm_up(client: Any, pending: Sequence[RunSpec]) -> list[Any]:
    """One warm-up task per worker (imports of the tasks' modules), ahead of everything else: the
    workers not computing the basis would otherwise sit idle until it is done and only then import."""
    tasks = sorted({r.task for r in pending} | {t for r in pending if (t := basis_task_of(r)) is not None})
    if not any(resolve_task(t).imports for t in tasks):
        return []
    try:
        workers = list(client.scheduler_info()["workers"])
    except Exception:  # noqa: BLE001 — warm-up is an optimisation only
        return []
    return [client.submit(_warm_up, tasks, key=f"warm-up-{i}-{uuid.uuid4().hex[:8]}", workers=[w],
                          allow_other_workers=False, pure=False, priority=100)
            for i, w in enumerate(workers)]


def _run_dask(pending, groups, result: StudyResult, progress, n_workers, threads_per_worker, client, address,
              max_parallel_bases: int | None = None, max_worker_losses: int = DEFAULT_WORKER_LOSSES) -> None:
    from distributed import Client, as_completed

    cluster = None
    own_client = client is None
    # set_as_default=False: do not hijack the caller's default client (nor make xarray use
    # distributed locks for our writes, see local_write_locks)
    if client is None:
        cluster = local_cluster(n_workers, threads_per_worker, max_worker_losses=max_worker_losses)
        client = Client(cluster, set_as_default=False)
        result.executor = f"dask LocalCluster ({n_workers} workers × {threads_per_worker} thread)"
    else:
        result.executor = f"dask scheduler {address}" if address else "dask (the caller's client)"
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
            deps = [basis_futures[g]] if (g := basis_group_of(run)) is not None else []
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
            _store_or_record_failure(result, run, fut.result)
            if progress is not None:
                progress(1)
        result.bases_computed = sum(1 for f in basis_futures.values()
                                    if f.status == "finished" and not f.result().get("error"))
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {' '.join(str(err).split())}"


def run_config_study(
    config: SlabtrackConfig,
    out_dir: str | Path | None = None,
    *,
    scheduler_address: str | None = None,
    executor: str | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    allow_plugin_tasks: bool = False,
    confirm_large: bool = False,
    wait: bool = False,
    existing: str = "refuse",
) -> StudyResult:
    """Expand and run the ``[[study.sweeps]]`` of ``config`` with its ``[study]`` executor settings
    (plugin tasks and the run limit: :func:`~slabtrack.study.spec.expand_study`)."""
    st = config.study
    runs = expand_study(config, allow_plugin_tasks=allow_plugin_tasks, confirm_large=confirm_large)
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
        wait=wait,
        scheduler_timeout=st.scheduler_timeout_s,
        existing=existing,
        max_worker_losses=st.max_worker_losses,
    )


