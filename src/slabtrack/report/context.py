"""What a report section sees: the run config, the reproduction plan, and the stored run results."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from slabtrack.config import SlabtrackConfig
from slabtrack.config.study import ReproduceConfig
from slabtrack.report.model import SectionUnavailable
from slabtrack.study import RunSpec, StudyResult, make_run


@dataclass
class ReportContext:
    """``config`` already carries the plan's ``config_overrides`` (and element size)."""

    config: SlabtrackConfig
    plan: ReproduceConfig
    quick: bool
    out_dir: Path
    dpi: int = 110
    extra: dict[str, Any] = field(default_factory=dict)

    def stress_config(self) -> SlabtrackConfig:
        """The config of the 3D stress and thickness sections (``plan.stress_overrides`` applied)."""
        if not self.plan.stress_overrides:
            return self.config
        return self.config.updated(self.plan.stress_overrides)

    def run(self, sweep: str, task: str, params: dict[str, Any] | None = None,
            options: dict[str, Any] | None = None, base: SlabtrackConfig | None = None) -> RunSpec:
        """A run of ``task`` on the context config with dotted ``params`` changed."""
        return make_run(base or self.config, sweep, task, params, options, field_prefix=f"reproduce.{sweep}")


class RunResults:
    """The datasets of a reproduction's runs (loaded lazily from the study folder)."""

    def __init__(self, study: StudyResult | None):
        self.study = study
        self._cache: dict[str, xr.Dataset] = {}

    def get(self, run: RunSpec) -> xr.Dataset | None:
        if self.study is None:
            return None
        if run.name in self._cache:
            return self._cache[run.name]
        path = self.study.path(run)
        if not path.exists():
            return None
        ds = self.study.load(run)
        self._cache[run.name] = ds
        return ds

    def failure(self, run: RunSpec) -> str | None:
        return None if self.study is None else self.study.failed.get(run.name)

    def require(self, runs: Sequence[RunSpec]) -> list[xr.Dataset]:
        """All datasets, or :class:`SectionUnavailable` naming the first failure."""
        out = []
        for r in runs:
            ds = self.get(r)
            if ds is None:
                raise SectionUnavailable(f"run {r.name} failed: {self.failure(r) or 'no result file'}")
            out.append(ds)
        return out

    def run_time(self, runs: Sequence[RunSpec]) -> float:
        total = 0.0
        for r in runs:
            ds = self.get(r)
            if ds is not None:
                total += float(ds.attrs.get("wall_time_s", 0.0))
        return total
