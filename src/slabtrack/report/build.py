"""``reproduce``: plan every section's runs, execute them as ONE study (Dask or serial, resumable), then
build each section and write the report.

A section is a module with ``KEY``, ``TITLE``, ``PAPER_REF``, ``plan(ctx) -> list[RunSpec]`` and
``build(ctx, results) -> Section``, imported plainly (a missing module is an ImportError).  If a
section cannot run (its ``plan`` or ``build`` raises, e.g. :class:`SectionUnavailable`, or its runs
fail), it says "not available: <reason>" and the others are still reported.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType
from typing import Any

from slabtrack import __version__
from slabtrack.config import SlabtrackConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.io.atomic import is_disk_full
from slabtrack.report import design, dynamics, rc, static, stress, thickness
from slabtrack.report.context import ReportContext, RunResults
from slabtrack.report.model import Section, SectionUnavailable
from slabtrack.report.render import write_report
from slabtrack.study import RunSpec, run_study

SECTION_MODULES: dict[str, ModuleType] = {
    "static": static,
    "rc": rc,
    "dynamics": dynamics,
    "stress": stress,
    "thickness": thickness,
    "design": design,
}
#: Sections are built in this order (the RC section uses the stress section's maximum moment) and shown
#: in the configured order.
BUILD_ORDER = ("static", "dynamics", "stress", "thickness", "rc", "design")


@dataclass
class Reproduction:
    sections: list[Section]
    files: list[Path]
    metadata: dict[str, Any]
    wall_time_s: float
    failed_runs: dict[str, str] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        return {
            "files": [str(p) for p in self.files],
            "wall_time_s": self.wall_time_s,
            "sections": {s.key: {"available": s.available, "reason": s.reason, "wall_time_s": s.wall_time_s,
                                 "n_tables": len(s.tables), "n_figures": len(s.figures)} for s in self.sections},
            "failed_runs": self.failed_runs,
        }


def plan_context(config: SlabtrackConfig, out_dir: Path, quick: bool) -> ReportContext:
    """The run config of a reproduction: the plan's overrides, element size and a study-local modal cache."""
    plan = config.study.quick if quick else config.study.reproduce
    cfg = config
    if plan.config_overrides:
        cfg = cfg.updated(plan.config_overrides)
    changes: dict[str, Any] = {}
    if plan.element_size is not None:
        changes["track"] = {"mesh": {"element_size": plan.element_size}}
    if cfg.modal.cache_dir is None:
        changes["modal"] = {"cache_dir": str((out_dir / "modal_cache").resolve())}
    if changes:
        cfg = cfg.updated(changes)
    return ReportContext(config=cfg, plan=plan, quick=quick, out_dir=out_dir, dpi=config.study.report.figure_dpi)


def reproduce(
    config: SlabtrackConfig,
    out_dir: str | Path,
    *,
    quick: bool = False,
    scheduler_address: str | None = None,
    executor: str | None = None,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    config_path: str | Path | None = None,
    sections: list[str] | None = None,
    existing: str = "refuse",
) -> Reproduction:
    """Run the paper's chain and write ``report.html``, ``report.md``, ``figures/``, ``metadata.json``."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = plan_context(config, out, quick)
    st = config.study
    keys = sections or list(st.report.sections)

    modules: dict[str, Any] = {}
    planned: dict[str, list[RunSpec]] = {}
    unavailable: dict[str, Section] = {}
    for key in keys:
        mod = SECTION_MODULES[key]
        modules[key] = mod
        try:
            planned[key] = list(mod.plan(ctx))
        except SlabtrackInputError:
            raise
        except Exception as err:  # noqa: BLE001 — a missing or changed area degrades its section only
            unavailable[key] = Section.unavailable(key, mod.TITLE, mod.PAPER_REF, _reason(err))
    all_runs: list[RunSpec] = []
    seen: set[str] = set()
    for runs in planned.values():
        for r in runs:
            if r.name not in seen:
                seen.add(r.name)
                all_runs.append(r)

    t_runs = time.perf_counter()
    study = None
    if all_runs:
        study = run_study(
            all_runs, out, executor=executor or st.executor, n_workers=st.n_workers,
            threads_per_worker=st.threads_per_worker, scheduler_address=scheduler_address or st.scheduler_address,
            progress=progress, on_start=on_start, max_parallel_bases=st.max_parallel_bases,
            manifest={"kind": "reproduce", "quick": quick}, existing=existing,
        )
    elif on_start is not None:
        on_start(0)
    runs_wall = time.perf_counter() - t_runs
    results = RunResults(study)

    built_by_key: dict[str, Section] = {}
    for key in sorted(keys, key=BUILD_ORDER.index):
        mod = modules[key]
        if key in unavailable:
            built_by_key[key] = unavailable[key]
            continue
        tb = time.perf_counter()
        try:
            sec = mod.build(ctx, results)
        except SlabtrackInputError:
            raise
        except Exception as err:  # noqa: BLE001 — reported in the section, never hidden
            if is_disk_full(err):  # not the section's fault: the command stops, naming the file
                raise
            sec = Section.unavailable(key, mod.TITLE, mod.PAPER_REF, _reason(err))
        sec.wall_time_s = results.run_time(planned[key]) + (time.perf_counter() - tb)
        sec.explain_nos()  # every NO says why, where it appears
        built_by_key[key] = sec
    built = [built_by_key[k] for k in keys]

    wall = time.perf_counter() - t0
    metadata = {
        "slabtrack_version": __version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "mode": "quick" if quick else "full",
        "config_file": str(config_path) if config_path else "(built-in defaults: the paper's case)",
        "python": platform.python_version(),
        "machine": f"{platform.machine()} {platform.system()} ({_cpu_count()} CPUs)",
        "executor": study.executor if study else "none",
        "n_runs": len(all_runs),
        "n_runs_computed": len(study.computed) if study else 0,
        "n_runs_reused": len(study.skipped) if study else 0,
        "n_runs_failed": len(study.failed) if study else 0,
        "modal_bases_computed": study.bases_computed if study else 0,
        "runs_wall_time_s": round(runs_wall, 2),
        "total_wall_time_s": round(wall, 2),
        "section_times_s": {s.key: round(s.wall_time_s, 2) for s in built},
        "seeds": {s.key: s.seeds for s in built if s.seeds},
        "sections_available": [s.key for s in built if s.available],
        "sections_unavailable": {s.key: s.reason for s in built if not s.available},
        "config": ctx.config.model_dump(mode="json"),
    }
    files = write_report(out, st.report.title + (" (quick mode)" if quick else ""), built, metadata,
                         st.report.formats)
    return Reproduction(sections=built, files=files, metadata=metadata, wall_time_s=wall,
                        failed_runs=dict(study.failed) if study else {})


def _reason(err: BaseException) -> str:
    if isinstance(err, ModuleNotFoundError):
        return f"module {err.name} is not available"
    text = " ".join(str(err).split())
    if isinstance(err, SectionUnavailable):
        return text
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def _cpu_count() -> int:
    import os

    return os.cpu_count() or 1
