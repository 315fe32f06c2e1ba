"""``[study]``: parameter sweeps, the results store, the executor and the reproduction report.

A sweep names a task (a short built-in name such as ``"simulate"`` or any ``"package.module:function"``)
and the config fields it varies, by dotted path (``"irregularity.track_class" = ["A", "B"]``,
``"simulation.speed" = [69.44, 83.33]``, ``"design" = [{t1 = 0.18}, {t1 = 0.19}]``).  The runs are the
Cartesian product of the value lists (or their element-wise zip), times the ``seeds``.  Every run is
validated as a full :class:`~slabtrack.config.SlabtrackConfig` before anything is computed.

``[study.reproduce]`` describes the paper reproduction (``slabtrack reproduce``); ``[study.quick]`` is
the same plan at reduced resolution used by ``slabtrack reproduce --quick``.
"""

from __future__ import annotations

import math
import re
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from slabtrack.config.base import StrictModel
from slabtrack.types import PANEL_STATES, TRACK_CLASSES, PanelState, TrackClass

_SAFE_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
_DOTTED = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_/]+)*$")

#: The config sections a sweep may vary (the ``study`` section itself is not a run input).
SWEEPABLE_SECTIONS = (
    "design",
    "materials",
    "static",
    "rc",
    "track",
    "modal",
    "vehicle",
    "irregularity",
    "simulation",
    "stress",
)

SectionName = Literal["static", "rc", "dynamics", "stress", "thickness", "design"]
ALL_SECTIONS: tuple[str, ...] = ("static", "rc", "dynamics", "stress", "thickness")


class SweepConfig(StrictModel):
    """One parameter sweep: a task evaluated for every combination of the listed config values."""

    name: str = Field(description="folder-safe name of the sweep (letters, digits, _ . -)")
    task: str = Field(
        description="built-in task name (co2, static_check, simulate, stress, ...) or 'package.module:function'"
    )
    parameters: dict[str, list[Any]] = Field(
        default_factory=dict,
        description="dotted config path → list of values; a whole section may be given as a list of tables",
    )
    combine: Literal["product", "zip"] = Field(
        default="product", description="Cartesian product of the value lists, or element-wise zip"
    )
    seeds: list[int] = Field(
        default_factory=list, description="shorthand for parameters['simulation.seed'] (always a product)"
    )
    options: dict[str, Any] = Field(default_factory=dict, description="keyword options passed to the task")

    @field_validator("name")
    @classmethod
    def _safe(cls, v: str) -> str:
        if not _SAFE_NAME.match(v):
            raise ValueError("must be 1–64 characters of letters, digits, '_', '.', '-'")
        return v

    @field_validator("parameters")
    @classmethod
    def _paths(cls, v: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for path, values in v.items():
            if not _DOTTED.match(path) or path.split(".")[0] not in SWEEPABLE_SECTIONS:
                raise ValueError(
                    f"parameter {path!r} must be a dotted config path in one of {', '.join(SWEEPABLE_SECTIONS)}"
                )
            if len(values) == 0:
                raise ValueError(f"parameter {path!r} has an empty value list")
        return v

    @field_validator("options")
    @classmethod
    def _finite(cls, v: dict[str, Any]) -> dict[str, Any]:
        stack: list[Any] = [v]
        while stack:
            node = stack.pop()
            if isinstance(node, float) and not math.isfinite(node):
                raise ValueError(f"must not contain non-finite numbers (got {node})")
            if isinstance(node, dict):
                stack.extend(node.values())
            elif isinstance(node, list):
                stack.extend(node)
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: list[int]) -> list[int]:
        if any(s < 0 or s > 2**32 - 1 for s in v):
            raise ValueError("seeds must be between 0 and 2**32 - 1")
        if len(set(v)) != len(v):
            raise ValueError("seeds must be distinct")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> SweepConfig:
        if self.combine == "zip":
            lengths = {len(vals) for vals in self.parameters.values()}
            if len(lengths) > 1:
                got = ", ".join(f"{k}: {len(v)}" for k, v in self.parameters.items())
                raise ValueError(f"combine = 'zip' needs value lists of equal length, got {got}")
        if self.seeds and "simulation.seed" in self.parameters:
            raise ValueError("give seeds either as 'seeds' or as parameters['simulation.seed'], not both")
        return self


class ReproduceConfig(StrictModel):
    """The paper reproduction plan: which grids, realisations and models each report section uses.

    The defaults are the paper's (§5); ``[study.quick]`` holds a reduced plan.  The stress and
    thickness studies take their grids from ``[stress]`` (``realisations``, ``thicknesses``,
    ``bed_moduli``, ``study_element_size``); a plan changes them through ``config_overrides``."""

    axle_load_t: float = Field(default=17.0, gt=0, description="axle load of Table 5 and Figs 6(a), 8–17, t")
    map_axle_loads_t: list[float] = Field(default=[17.0, 25.0], description="Fig. 6 (a), (b), t")
    map_points: int = Field(default=200, ge=5, le=2000, description="Fig. 6 grid points per thickness axis")
    axle_loads_t: list[float] = Field(
        default=[15.0, 17.0, 19.0, 21.0, 23.0, 25.0, 27.0, 30.0], description="Fig. 7 axle loads, t"
    )
    rc_points: int = Field(default=25, ge=3, le=1000, description="points per RC study curve (Figs 13–16)")
    speeds_kmh: list[float] = Field(default=[250.0, 300.0], description="Fig. 8, Tables 6–7, km/h")
    track_classes: list[TrackClass] = Field(default=list(TRACK_CLASSES))
    panel_states: list[PanelState] = Field(
        default=list(PANEL_STATES)
    )
    n_realisations: int = Field(default=5, ge=1, le=100, description="irregularity realisations per case")
    first_seed: int = Field(default=1, ge=0, description="realisation k uses seed first_seed + k")
    dynamics_model: Literal["3d", "2d"] = Field(default="3d", description="track model of Fig. 8/Tables 6–7")
    large_sample_realisations_2d: int = Field(
        default=50, ge=0, le=1000,
        description="Tables 6–7 large-sample column: realisations per cell on the 2D model (0: none)",
    )
    large_sample_realisations_3d: int = Field(
        default=20, ge=0, le=1000,
        description="large-sample realisations on the 3D model, class C, both speeds, uncracked (0: none)",
    )
    element_size: float | None = Field(
        default=None, gt=0, description="shell element size of the 3D runs, m; None: track.mesh.element_size"
    )
    config_overrides: dict[str, Any] = Field(
        default_factory=dict, description="nested config changes applied in this mode (e.g. a shorter track)"
    )
    stress_overrides: dict[str, Any] = Field(
        default_factory=dict,
        description="further config changes for the 3D stress and thickness sections only (e.g. a lower fmax)",
    )

    @field_validator("map_axle_loads_t", "axle_loads_t", "speeds_kmh")
    @classmethod
    def _positive_list(cls, v: list[float]) -> list[float]:
        if not v:
            raise ValueError("must not be empty")
        if any(not x > 0 for x in v):
            raise ValueError("all values must be > 0")
        return v

    @field_validator("config_overrides", "stress_overrides")
    @classmethod
    def _override_sections(cls, v: dict[str, Any]) -> dict[str, Any]:
        for key in v:
            if key not in SWEEPABLE_SECTIONS:
                raise ValueError(f"unknown config section {key!r}")
        return v

    @property
    def seeds(self) -> list[int]:
        return [self.first_seed + k for k in range(self.n_realisations)]


def _quick_plan() -> ReproduceConfig:
    """Reduced plan for ``reproduce --quick``: ≤ 10 min on 2 cores (see docs/user_guide.md)."""
    return ReproduceConfig(
        map_points=60,
        axle_loads_t=[15.0, 20.0, 25.0, 30.0],
        rc_points=11,
        dynamics_model="2d",
        n_realisations=5,
        large_sample_realisations_2d=0,
        large_sample_realisations_3d=0,
        element_size=0.22,
        config_overrides={
            "track": {"layout": {"n_seats": 72, "shell_panels": 3}},
            "stress": {"realisations": 3, "thicknesses": [0.08, 0.12, 0.19], "bed_moduli": [100e6]},
        },
        stress_overrides={
            "track": {"layout": {"n_seats": 48, "shell_panels": 2}},
            "modal": {"fmax": 400.0, "real_mode_factor": 1.25},
        },
    )


class ReportConfig(StrictModel):
    """Options of the reproduction report."""

    title: str = "slabtrack — reproduction of Aggestam et al. (2022)"
    sections: list[SectionName] = Field(default=list(ALL_SECTIONS), description="report sections, in order")
    formats: list[Literal["html", "markdown"]] = Field(default=["html", "markdown"])
    figure_dpi: int = Field(default=110, ge=50, le=600)

    @field_validator("sections", "formats")
    @classmethod
    def _non_empty_unique(cls, v: list[str]) -> list[str]:
        if not v:
            raise ValueError("must not be empty")
        if len(set(v)) != len(v):
            raise ValueError("entries must be distinct")
        return v


class StudyConfig(StrictModel):
    """The ``[study]`` section."""

    sweeps: list[SweepConfig] = Field(default_factory=list)
    output_dir: str = Field(default="results", description="default output folder of `slabtrack study`")
    executor: Literal["dask", "serial"] = Field(
        default="dask", description="dask: a LocalCluster (or scheduler_address); serial: in this process"
    )
    scheduler_address: str | None = Field(
        default=None, description="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786"
    )
    n_workers: int = Field(default=2, ge=1, le=256, description="LocalCluster worker processes")
    threads_per_worker: int = Field(default=1, ge=1, le=64)
    max_runs: int = Field(
        default=5000, ge=1, description="a study of more runs needs --yes or confirm_large (runaway guard)"
    )
    confirm_large: bool = Field(default=False, description="allow studies of more than max_runs runs")
    scheduler_timeout_s: float = Field(
        default=10.0, gt=0, le=600, description="connection timeout to scheduler_address, s"
    )
    max_parallel_bases: int | None = Field(
        default=None, ge=1, description="at most this many modal bases computed at once (memory); None: no limit"
    )
    max_worker_losses: int = Field(
        default=2, ge=0, le=10, json_schema_extra={"key_neutral": 2},
        description="a run whose Dask worker process dies is retried on another worker this many times, then "
                    "reported failed (LocalCluster; an external scheduler applies its own allowed-failures)",
    )
    reproduce: ReproduceConfig = ReproduceConfig()
    quick: ReproduceConfig = Field(default_factory=_quick_plan)
    report: ReportConfig = ReportConfig()

    @model_validator(mode="after")
    def _unique_sweeps(self) -> StudyConfig:
        names = [s.name for s in self.sweeps]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"duplicate sweep names: {', '.join(sorted(dup))}")
        return self
