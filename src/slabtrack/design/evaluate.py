"""Evaluations of the dynamic design: one passage of one design on the 3D model, cached in a study store.

A :class:`PassageRequest` names everything a passage depends on (class, thicknesses, reinforcement of a
cracked panel, bed modulus, load case, seed, panel state).  An *evaluator* maps a batch of requests to
their panel / roadbed maxima:

* :class:`StudyEvaluator` — the real one: each request is a run of :data:`passage_task` in the study
  folder ``DIR/evaluations`` (``slabtrack.study.run_study``: Dask or serial, one modal basis per design
  and bed modulus shared by its passages, every finished run kept, so a re-run reuses them);
* :class:`FunctionEvaluator` — a plain function per request (tests, surrogates), memoised in-process.

Both count the distinct design points (= modal bases) and passages they computed or reused.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from slabtrack.config import SlabtrackConfig
from slabtrack.design.constraints import fe_curling
from slabtrack.study.tasks import Task, cracked_panel_sections

#: Maxima a passage reports (per realisation: the maximum over the panel / the roadbed and time).
QUANTITIES = ("max_principal_stress_Pa", "max_moment_longitudinal_Nm_per_m", "max_moment_lateral_Nm_per_m",
              "roadbed_max_principal_stress_Pa")


@dataclass(frozen=True)
class PassageRequest:
    panel_class: str
    t1: float
    t2: float
    w1: float
    w2: float
    bed_modulus: float
    track_class: str
    speed_kmh: float
    seed: int
    panel_state: str = "uncracked"
    bar_diameter: float | None = None  #: reinforcement of a cracked panel (its EI_II)
    spacing: float | None = None
    load_case: str | None = None  #: a named ``[[dynamic_design.load_cases]]`` entry (None: a plain case)

    @property
    def point(self) -> tuple:
        """The design point (one modal basis): everything except load case and seed."""
        return (self.panel_class, round(self.t1, 9), round(self.t2, 9), self.w1, self.w2, self.bed_modulus,
                self.panel_state, self.bar_diameter, self.spacing)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def request_config(config: SlabtrackConfig, req: PassageRequest, quick: bool) -> SlabtrackConfig:
    """The full config of one request: the design, the bed modulus (c_f scaled as in the thickness study,
    ``stress.thickness.study_config``) and, in quick mode, the study-size model of ``[stress]`` with
    ``dynamic_design.quick_overrides`` on top (:func:`quick_model`)."""
    from slabtrack.stress.thickness import study_config

    design: dict[str, Any] = {"panel_class": req.panel_class, "t2": float(req.t2), "w1": req.w1, "w2": req.w2}
    if req.bar_diameter is not None:
        design["reinforcement"] = {"bar_diameter": req.bar_diameter, "spacing": req.spacing}
    if req.load_case is not None:  # the named case's partial config, merged onto the design's
        config = config.updated(load_case_overrides(config, req.load_case))
    base = config.updated({"design": design})
    if base.stress.maxima_method == "refine":
        # a design passage reads only the panel's and the roadbed's maxima: "headline" gives the same ones
        # and evaluates exactly only where they can lie (slabtrack.stress.superposition.superpose_maxima)
        base = base.updated({"stress": {"maxima_method": "headline"}})
    if fe_curling(config):  # the temperature as FE load cases in the passages' σ_I (docs/design.md)
        base = base.updated({"stress": {"curling": True}})
    if not quick:
        base = base.updated({"stress": {"study_element_size": None, "study_n_seats": None, "study_shell_panels": None}})
        return study_config(base, req.t1, req.bed_modulus)
    return quick_model(study_config(base, req.t1, req.bed_modulus))


def load_case_overrides(config: SlabtrackConfig, name: str) -> dict[str, Any]:
    """The ``overrides`` of the named load case ``name`` of ``config.dynamic_design.load_cases``."""
    for case in config.dynamic_design.load_cases:
        if case.name == name:
            return case.overrides
    raise KeyError(name)


def quick_model(study_cfg: SlabtrackConfig) -> SlabtrackConfig:
    """The quick design model: a thickness-study config (``stress.thickness.study_config``) with
    ``dynamic_design.quick_overrides`` applied."""
    ov = study_cfg.dynamic_design.quick_overrides
    return study_cfg.updated(ov) if ov else study_cfg


def _passage(config: SlabtrackConfig, track_class: str, speed_kmh: float, seed: int, panel_state: str = "uncracked") -> dict[str, float]:
    """Panel and roadbed maxima of one passage (``stress.analysis.stress_analysis``); with wheel defects the
    worst over the defect phases (``dynamics.passage.defect_phase_shifts``), per quantity."""
    from slabtrack.dynamics.passage import defect_phase_shifts
    from slabtrack.stress.analysis import stress_analysis

    out: dict[str, float] = {}
    for shift in defect_phase_shifts(config):
        f = stress_analysis(config, track_class=track_class, speed=float(speed_kmh) / 3.6, seed=int(seed),
                            panel_state=panel_state, frames=0, defect_shift=shift)
        s = f.summary()
        for k in QUANTITIES:
            v = float(s.get(k, float("nan")))
            out[k] = v if k not in out or not v <= out[k] else out[k]
        out["wall_time_s"] = out.get("wall_time_s", 0.0) + float(f.meta.get("wall_time_s", float("nan")))
        out["modal_cache_hit"] = float(bool(f.meta.get("modal_cache_hit", False)))
    return out


def _basis_sections(options: dict[str, Any]) -> tuple[str, ...]:
    return ("stress",) + cracked_panel_sections(options)


#: One design passage as a study task (shares the stress basis task of ``slabtrack.study.tasks``).
passage_task = Task(run=_passage, basis="slabtrack.study.tasks:basis_stress", basis_options=("panel_state",),
                    basis_sections=_basis_sections, uses_seed=True,
                    imports=("slabtrack.dynamics.passage", "slabtrack.stress.analysis"))


@dataclass
class EvaluationStats:
    points: set = field(default_factory=set)
    points_computed: set = field(default_factory=set)
    passages: int = 0
    passages_computed: int = 0
    wall_time_s: float = 0.0
    batches: int = 0

    def to_dict(self) -> dict[str, Any]:
        n = len(self.points_computed)
        return {"n_design_points": len(self.points), "n_design_points_computed": n,
                "n_passages": self.passages, "n_passages_computed": self.passages_computed,
                "n_batches": self.batches, "evaluation_wall_time_s": self.wall_time_s,
                "time_per_computed_point_s": self.wall_time_s / n if n else None}


class FunctionEvaluator:
    """``fn(request) -> {quantity: value}`` per request, memoised (tests and surrogate models)."""

    def __init__(self, fn: Callable[[PassageRequest], dict[str, float]]):
        self.fn = fn
        self.cache: dict[PassageRequest, dict[str, float]] = {}
        self.stats = EvaluationStats()
        self.log: list[PassageRequest] = []

    def __call__(self, requests: Sequence[PassageRequest]) -> list[dict[str, float]]:
        t0 = time.perf_counter()
        self.stats.batches += 1
        for r in dict.fromkeys(requests):
            self.stats.points.add(r.point)
            self.stats.passages += 1
            if r not in self.cache:
                self.cache[r] = dict(self.fn(r))
                self.log.append(r)
                self.stats.points_computed.add(r.point)
                self.stats.passages_computed += 1
        self.stats.wall_time_s += time.perf_counter() - t0
        return [self.cache[r] for r in requests]

    def close(self) -> None:
        """Nothing to release (the evaluator interface of :class:`StudyEvaluator`)."""


class StudyEvaluator:
    """Requests as runs of :data:`passage_task` in the study folder ``out_dir`` (resumable, Dask)."""

    def __init__(self, config: SlabtrackConfig, out_dir: str | Path, *, quick: bool, executor: str | None = None,
                 progress: Callable[[int], None] | None = None):
        self.config = config
        self.out_dir = Path(out_dir)
        self.quick = quick
        self.executor = executor or config.study.executor
        self.progress = progress
        self.cache: dict[PassageRequest, dict[str, float]] = {}
        self.stats = EvaluationStats()
        self._cluster = self._client = None

    def _dask_client(self):
        """One LocalCluster for every batch of the search (a new one per batch costs ≈ 5–8 s of start-up
        and worker imports, and loses the workers' memoised bases), unless ``study.scheduler_address``."""
        st = self.config.study
        if self.executor != "dask" or st.scheduler_address is not None:
            return None
        if self._client is None:
            from distributed import Client

            from slabtrack.study.executor import local_cluster

            self._cluster = local_cluster(st.n_workers, st.threads_per_worker, max_worker_losses=st.max_worker_losses)
            self._client = Client(self._cluster, set_as_default=False)
        return self._client

    def close(self) -> None:
        """Shut the evaluator's Dask cluster down (if it started one)."""
        if self._client is not None:
            self._client.close()
            self._cluster.close()
        self._cluster = self._client = None

    def run_of(self, req: PassageRequest):
        from slabtrack.study import make_run

        cfg = request_config(self.config, req, self.quick)
        return make_run(cfg, "design", "slabtrack.design.evaluate:passage_task",
                        options={"track_class": req.track_class, "speed_kmh": float(req.speed_kmh),
                                 "seed": int(req.seed), "panel_state": req.panel_state})

    def __call__(self, requests: Sequence[PassageRequest]) -> list[dict[str, float]]:
        from slabtrack.study import run_study

        t0 = time.perf_counter()
        todo = [r for r in dict.fromkeys(requests) if r not in self.cache]
        if todo:
            self.stats.batches += 1
            runs = [self.run_of(r) for r in todo]
            st = self.config.study
            res = run_study(runs, self.out_dir, executor=self.executor, n_workers=st.n_workers,
                            threads_per_worker=st.threads_per_worker, scheduler_address=st.scheduler_address,
                            progress=self.progress, max_parallel_bases=st.max_parallel_bases,
                            manifest={"kind": "design", "quick": self.quick}, client=self._dask_client(),
                            existing="append")  # each batch extends the one design study of the folder
            if res.failed:
                name, why = next(iter(res.failed.items()))
                raise RuntimeError(f"design evaluation {name} failed: {why}")
            computed = set(res.computed)
            for r, run in zip(todo, runs, strict=True):
                ds = res.load(run)
                self.cache[r] = {k: float(ds[k].values) for k in ds.data_vars if ds[k].ndim == 0}
                self.stats.points.add(r.point)
                self.stats.passages += 1
                if run.name in computed:
                    self.stats.points_computed.add(r.point)
                    self.stats.passages_computed += 1
        self.stats.wall_time_s += time.perf_counter() - t0
        return [self.cache[r] for r in requests]
