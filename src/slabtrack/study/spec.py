"""Runs of a study: :class:`RunSpec` (one task on one fully validated config), its content hash and
readable file name, and the expansion of ``[[study.sweeps]]`` into runs.

A run's file name is readable (sweep, varied parameters) and ends with a short hash of the task, its
options and the *whole* resolved config, so a changed base config never reuses a stale file.
"""


from __future__ import annotations

import hashlib
import itertools
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from slabtrack.config import SlabtrackConfig
from slabtrack.config.modal import EXECUTION_ONLY_FIELDS
from slabtrack.config.study import SweepConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.io.results import to_json
from slabtrack.study.tasks import check_task_allowed, resolve_task
from slabtrack.units import ms_to_kmh

#: Config sections that define the dynamic track model and therefore its modal basis (a task adds
#: its own with a ``basis_sections(options)`` attribute, e.g. ``rc`` for a cracked panel).
BASIS_SECTIONS = ("design", "materials", "track", "modal")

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
        return content_hash({"task": self.task, "options": self.options, "config": hashable_config(self.config)})

    @cached_property
    def name(self) -> str:
        """Readable, filesystem-safe, unique: ``<sweep>__<param>-<value>__...__<hash>``; a speed reads in
        km/h (``speed-kmh-250``), as the ``speed_kmh`` option of other tasks does, one unit in every name."""
        return self._stem(kmh=True)

    @cached_property
    def legacy_name(self) -> str:
        """The name the release before km/h in names gave this run (``speed-69.4444``, m/s), so that a
        study folder it wrote resumes without recomputation; equal to :attr:`name` without a speed."""
        return self._stem(kmh=False)

    def _stem(self, kmh: bool) -> str:
        parts = [_safe(self.sweep)]
        for path, value in self.params.items():
            if kmh and path == "simulation.speed" and _is_number(value):
                parts.append(_speed_part(value))
                continue
            parts.append(f"{_safe(path.split('.')[-1])}-{_format_value(value)}")
        for opt, value in self.options.items():
            if kmh and opt == "speed" and _is_number(value):  # a task option in m/s (run_passage's)
                parts.append(_speed_part(value))
            elif isinstance(value, (str, int, float, bool)):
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


def hashable_config(config: dict[str, Any]) -> dict[str, Any]:
    """The config without fields that do not change a result (where the modal cache lives, which
    complex solver runs: ``config.modal.EXECUTION_ONLY_FIELDS``)."""
    # [dynamic_design] only steers `slabtrack design`; no study run reads it
    out = {k: v for k, v in config.items() if k not in ("study", "dynamic_design")}
    out["modal"] = {k: v for k, v in out.get("modal", {}).items() if k not in EXECUTION_ONLY_FIELDS}
    return out


def content_hash(obj: Any, n: int = 10) -> str:
    return hashlib.sha256(to_json(obj).encode()).hexdigest()[:n]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _speed_part(speed_m_s: float) -> str:
    """A speed in m/s as it reads in a run name: ``speed-kmh-250``."""
    return f"speed-kmh-{_format_value(round(ms_to_kmh(float(speed_m_s)), 6))}"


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
    allow_plugin_tasks: bool = True,
) -> RunSpec:
    """Validate ``base`` with the dotted ``params`` applied and return the run; bad values raise
    :class:`SlabtrackInputError` naming ``<field_prefix>.<field>``.  ``allow_plugin_tasks=False``
    refuses a task outside slabtrack before importing it (configs read from files)."""
    params = dict(params or {})
    task_field = f"{field_prefix}.task" if field_prefix else "task"
    check_task_allowed(task, allow_plugin_tasks, task_field)
    try:
        cfg = base.updated(nested_changes(params)) if params else base
    except SlabtrackInputError as err:
        field_name = f"{field_prefix}.{err.field}" if field_prefix else err.field
        raise SlabtrackInputError(field_name, err.message) from None
    fn = resolve_task(task, field=task_field)
    options = dict(options or {})
    fn.check_options(options, f"{field_prefix}.options" if field_prefix else "options", task)
    try:
        fn.check_plan(cfg, options)
    except SlabtrackInputError as err:
        field_name = f"{field_prefix}.{err.field}" if field_prefix else err.field
        raise SlabtrackInputError(field_name, err.message) from None
    dump = cfg.model_dump(mode="json")
    dump.pop("study", None)
    return RunSpec(sweep=sweep, task=task, params=params, config=dump, options=options)


def expand_sweep(base: SlabtrackConfig, sweep: SweepConfig, allow_plugin_tasks: bool = False,
                 max_runs: int | None = None) -> list[RunSpec]:
    """All runs of one sweep (product or zip of the parameter lists, times the seeds); more than
    ``max_runs`` raises before any run is built."""
    names = list(sweep.parameters)
    lists = [sweep.parameters[n] for n in names]
    combos: Iterable[tuple[Any, ...]] = itertools.product(*lists) if sweep.combine == "product" else zip(*lists, strict=True)
    prefix = f"study.sweeps.{sweep.name}"
    check_task_allowed(sweep.task, allow_plugin_tasks, f"{prefix}.task")
    n = sweep_size(sweep)
    if max_runs is not None and n > max_runs:
        raise SlabtrackInputError(
            f"study.sweeps.{sweep.name}", f"{n} runs exceed study.max_runs = {max_runs}; pass --yes "
            "(or set study.confirm_large = true) to run them")
    runs = []
    for combo in combos:
        params = dict(zip(names, combo, strict=True))
        for seed in sweep.seeds or [None]:
            p = dict(params)
            if seed is not None:
                p["simulation.seed"] = seed
            runs.append(make_run(base, sweep.name, sweep.task, p, sweep.options, field_prefix=prefix,
                                 allow_plugin_tasks=allow_plugin_tasks))
    return runs


def sweep_size(sweep: SweepConfig) -> int:
    """Number of runs of a sweep, without building them."""
    lengths = [len(v) for v in sweep.parameters.values()]
    if sweep.combine == "product":
        n = 1
        for k in lengths:
            n *= k
    else:
        n = lengths[0] if lengths else 1
    return n * max(len(sweep.seeds), 1)


def expand_study(config: SlabtrackConfig, sweeps: Sequence[str] | None = None, *,
                 allow_plugin_tasks: bool = False, confirm_large: bool = False) -> list[RunSpec]:
    """The runs of the config's ``[[study.sweeps]]`` (optionally only the named ones).

    A task outside slabtrack needs ``allow_plugin_tasks`` (a config file must not run code); more than
    ``study.max_runs`` runs need ``confirm_large`` (or ``study.confirm_large``)."""
    chosen = [s for s in config.study.sweeps if sweeps is None or s.name in sweeps]
    if not chosen:
        raise SlabtrackInputError("study.sweeps", "no sweep defined (add a [[study.sweeps]] table)")
    st = config.study
    limit = None if (confirm_large or st.confirm_large) else st.max_runs
    total = sum(sweep_size(s) for s in chosen)
    if limit is not None and total > limit:
        raise SlabtrackInputError(
            "study.sweeps", f"{total} runs exceed study.max_runs = {limit}; pass --yes (or set "
            "study.confirm_large = true) to run them")
    runs = [r for s in chosen for r in expand_sweep(config, s, allow_plugin_tasks, limit)]
    check_unique(runs)
    return runs


def plan_fingerprint(runs: Sequence[RunSpec]) -> str:
    """The fingerprint of a study's plan: a hash of its run names (each ends with the hash of the run's
    task, options and whole config), independent of the order of the runs."""
    return content_hash(sorted({r.name for r in runs}), 16)


def plan_fingerprints(runs: Sequence[RunSpec]) -> tuple[str, ...]:
    """The fingerprints under which a folder may hold this plan: :func:`plan_fingerprint`, and the one of
    its earlier run names (:attr:`RunSpec.legacy_name`, speeds in m/s) where they differ, so that a store
    written by the previous release is recognised as the same study and resumes.

    Parameters
    ----------
    runs : sequence of RunSpec
        The plan's runs.

    Returns
    -------
    tuple of str
        The present fingerprint first, then the earlier one if it differs."""
    legacy = content_hash(sorted({r.legacy_name for r in runs}), 16)
    current = plan_fingerprint(runs)
    return (current,) if legacy == current else (current, legacy)


def check_unique(runs: Sequence[RunSpec]) -> None:
    seen: dict[str, RunSpec] = {}
    for r in runs:
        if r.name in seen:
            raise SlabtrackInputError(
                f"study.sweeps.{r.sweep}", f"two runs resolve to the same inputs ({r.name}); remove duplicates"
            )
        seen[r.name] = r


def basis_key(config: dict[str, Any], options: dict[str, Any] | None = None,
              sections: Sequence[str] = BASIS_SECTIONS) -> str:
    """Hash of the inputs that define the track model (and hence its modal basis)."""
    hashable = hashable_config(config)
    part: dict[str, Any] = {k: hashable.get(k) for k in sections}
    part["model"] = config.get("simulation", {}).get("model")
    part["options"] = options or {}
    return content_hash(part, 16)


