"""Parameter studies: sweeps expanded into runs (:mod:`~slabtrack.study.spec`), the tasks they run
(:mod:`~slabtrack.study.tasks`), executed serially or on ``dask.distributed``
(:mod:`~slabtrack.study.executor`), each run stored as one netCDF file in a resumable study folder
(:mod:`~slabtrack.study.store`) and read back by :mod:`~slabtrack.study.listing`."""

from slabtrack.study.executor import (
    QUIET_CLUSTER_CONFIG,
    as_dataset,
    execute_basis,
    execute_run,
    local_cluster,
    run_config_study,
    run_study,
)
from slabtrack.study.listing import list_runs, write_summary_csv
from slabtrack.study.spec import (
    BASIS_SECTIONS,
    RunSpec,
    basis_key,
    expand_study,
    expand_sweep,
    make_run,
    nested_changes,
)
from slabtrack.study.store import MANIFEST, RUNS_FOLDER, StudyResult, run_path
from slabtrack.study.tasks import BUILTIN_TASKS, Task, resolve_task

__all__ = [
    "BASIS_SECTIONS", "BUILTIN_TASKS", "MANIFEST", "QUIET_CLUSTER_CONFIG", "RUNS_FOLDER", "RunSpec",
    "StudyResult", "Task", "as_dataset", "basis_key", "execute_basis", "execute_run", "expand_study",
    "expand_sweep", "list_runs", "local_cluster", "make_run", "nested_changes", "resolve_task", "run_config_study",
    "run_path", "run_study", "write_summary_csv",
]
