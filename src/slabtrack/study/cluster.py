"""The Dask side of a study: the quiet ``LocalCluster`` a study starts (:func:`local_cluster`), the
scheduler address check and connection, and the numerical kernels' thread settings of a worker
(:func:`kernel_threads`, also used for a serial run so that its numbers do not depend on the executor)."""

from __future__ import annotations

import contextlib
import logging
import os
import re
from collections.abc import Iterator
from typing import Any

from slabtrack.config.study import StudyConfig
from slabtrack.errors import SlabtrackInputError


@contextlib.contextmanager
def kernel_threads(n: int) -> Iterator[None]:
    """The numerical kernels' thread settings of a Dask worker of :func:`local_cluster` (``n`` BLAS and
    numba threads), for a serial run in this process: a run's numbers then do not depend on the
    executor (threaded BLAS reductions sum in another order, ≈1e-11 relative)."""
    from slabtrack.modal.blas import blas_threads

    numba_old = None
    try:
        import numba

        numba_old = numba.get_num_threads()
        numba.set_num_threads(min(int(n), numba.config.NUMBA_NUM_THREADS))
    except Exception:  # noqa: BLE001 — numba absent or its threading layer unavailable
        numba_old = None
    try:
        with blas_threads(n):
            yield
    finally:
        if numba_old is not None:
            import numba

            numba.set_num_threads(numba_old)


_SCHEDULER = re.compile(r"^(?:(tcp|tls|ucx|ws|wss|inproc)://)?(\[[0-9A-Fa-f:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def check_scheduler_address(address: str, field: str = "--scheduler") -> str:
    """``address`` if it looks like ``[protocol://]host:port`` (protocol tcp, tls, ucx, ws, wss,
    inproc), else :class:`SlabtrackInputError` before any connection is attempted."""
    m = _SCHEDULER.match(address.strip()) if isinstance(address, str) else None
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise SlabtrackInputError(field, f"not a scheduler address: {address!r} (expected e.g. tcp://10.0.0.5:8786)")
    return address.strip()


def connect_scheduler(address: str, timeout_s: float = 10.0, field: str = "--scheduler") -> Any:
    """A ``distributed.Client`` of the scheduler at ``address``; a bad address or no answer within
    ``timeout_s`` is one :class:`SlabtrackInputError`."""
    check_scheduler_address(address, field)
    from distributed import Client

    try:
        return Client(address, timeout=f"{float(timeout_s)}s", set_as_default=False)
    except Exception as err:  # noqa: BLE001 — OSError, TimeoutError, ValueError from comm parsing
        msg = " ".join(str(err).split())[:200] or type(err).__name__
        raise SlabtrackInputError(field, f"cannot connect to the scheduler at {address} within {timeout_s:g} s: {msg}") from None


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


#: Retries of a run whose worker died, unless the caller says otherwise (``study.max_worker_losses``).
DEFAULT_WORKER_LOSSES: int = StudyConfig.model_fields["max_worker_losses"].default


def local_cluster(n_workers: int = 2, threads_per_worker: int = 1, *,
                  max_worker_losses: int = DEFAULT_WORKER_LOSSES, **kwargs: Any) -> Any:
    """The ``distributed.LocalCluster`` :func:`run_study` starts: ``n_workers`` processes ×
    ``threads_per_worker`` threads, single-threaded BLAS/OpenMP/numba in every worker (no
    oversubscription of the cores by the workers' own thread pools), no dashboard, quiet monitoring
    (:data:`QUIET_CLUSTER_CONFIG`), no per-worker memory limit.  A task whose worker process dies is
    rescheduled on another worker (the nanny restarts the dead one) at most ``max_worker_losses`` times,
    then it errs with ``KilledWorker`` (the scheduler's ``allowed-failures``; the scheduler runs in this
    process).  ``kwargs`` go to ``LocalCluster``."""
    import dask
    from distributed import LocalCluster

    # BLAS/OpenMP must be limited before numpy loads (distributed's default pre-spawn-environ already
    # does, and sets them in this process too); numba only reads NUMBA_NUM_THREADS when imported, which
    # a worker does after its environment is set, so it need not leak into this process.  A variable
    # already set in the environment wins (distributed's rule).
    pre_spawn = dict(dask.config.get("distributed.nanny.pre-spawn-environ", default={}) or {})
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        pre_spawn.setdefault(var, 1)
    # distributed sets MALLOC_TRIM_THRESHOLD_ = 64 KiB in every worker (to hand freed memory back to the OS).
    # Setting it switches off glibc's dynamic mmap threshold, so every array above 128 KiB is mapped and
    # unmapped afresh and its pages faulted in and zeroed again: measured on the quick design model, 24 %
    # of the workers' CPU in the kernel and a 3-design batch 29.6 s → 22.4 s without it.  The workers keep
    # glibc's default; a value the user sets in the environment still wins.
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ:
        pre_spawn.pop("MALLOC_TRIM_THRESHOLD_", None)
    environ = {"NUMBA_NUM_THREADS": 1, **(dask.config.get("distributed.nanny.environ", default={}) or {})}
    # No per-worker memory limit: the default (machine memory / n_workers, terminate at 95 %) killed
    # the worker computing a 0.11 m cracked-panel basis (≈ 10 GiB) and the retry started it afresh.
    options: dict[str, Any] = {"n_workers": n_workers, "threads_per_worker": threads_per_worker,
                               "processes": True, "dashboard_address": None, "silence_logs": logging.ERROR,
                               "memory_limit": 0}
    with dask.config.set({**QUIET_CLUSTER_CONFIG, "distributed.nanny.pre-spawn-environ": pre_spawn,
                          "distributed.nanny.environ": environ,
                          "distributed.scheduler.allowed-failures": int(max_worker_losses),
                          # one task per worker thread at a time: a worker that dies takes only the run it
                          # was computing with it (a task queued on it would count a death it did not cause)
                          "distributed.scheduler.worker-saturation": 1.0}):
        return LocalCluster(**{**options, **kwargs})
