"""Study tasks: what a run computes, as :class:`Task` objects in one registry.

A task is ``task(config: SlabtrackConfig, **options) -> xr.Dataset | dict[str, float]``.  What the
executor needs to know about it beyond the call (which basis it shares with other runs, whether its
result depends on the seed, which modules a Dask worker should import ahead of the first run) is part
of the :class:`Task`, not attributes stuck on a function.

Tasks are named by string, so only strings cross process boundaries: a built-in short name
(:data:`BUILTIN_TASKS`, e.g. ``"simulate"``) or ``"package.module:attribute"`` naming a :class:`Task`
object (the report's sections define theirs that way).

A config file must not be able to run code: a task outside slabtrack (``"package.module:function"``)
is run only by consent — ``--allow-plugin-tasks`` (``allow_plugins=True``) or a registration in the
Python entry-point group :data:`PLUGIN_GROUP` (its name is then usable like a built-in one).  Inside
the slabtrack package only :class:`Task` objects are accepted (:func:`check_task_allowed`).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from slabtrack.errors import SlabtrackInputError
from slabtrack.types import PANEL_STATES

if TYPE_CHECKING:
    from slabtrack.config import SlabtrackConfig
    from slabtrack.study.spec import RunSpec


@dataclass(frozen=True)
class Task:
    """One kind of study run.

    ``run(config, **options)`` computes the result.  ``basis`` names the task computing the basis shared
    by a group of runs (signature ``basis(config, **basis_options) -> token``; it fills the on-disk
    modal cache); ``basis_options`` are the names of the run options that select the basis (e.g. the
    panel state; they enter the basis key); ``basis_sections(options)`` adds config sections the basis
    depends on; ``uses_seed`` records ``simulation.seed`` in the results; ``imports`` are modules a Dask
    worker imports while the basis is computed elsewhere.

    Checked when the study is planned, before anything runs (:meth:`check_plan`): the options are among
    the keyword parameters of ``run`` (its signature declares them), an option listed in ``choices`` has
    one of its values, and ``check(config, **options)`` (the task's own up-front checks of a run's
    config, e.g. the time-step limit) passes."""

    run: Callable[..., Any]
    basis: str | None = None
    basis_options: tuple[str, ...] = ()
    basis_sections: Callable[[dict[str, Any]], tuple[str, ...]] | None = None
    uses_seed: bool = False
    imports: tuple[str, ...] = ()
    choices: tuple[tuple[str, tuple[str, ...]], ...] = ()
    check: Callable[..., None] | None = None

    def __call__(self, config: SlabtrackConfig, **options: Any) -> Any:
        return self.run(config, **options)

    def option_names(self) -> tuple[str, ...] | None:
        """The options ``run`` accepts after the config; ``None`` if it takes any (``**kwargs``)."""
        try:
            params = list(inspect.signature(self.run).parameters.values())[1:]
        except (TypeError, ValueError):  # a builtin without a signature: not checked
            return None
        if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
            return None
        return tuple(p.name for p in params if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                                          inspect.Parameter.KEYWORD_ONLY))

    def check_options(self, options: dict[str, Any], field: str, name: str = "") -> None:
        """Raise :class:`SlabtrackInputError` (``<field>.<option>``) for an option ``run`` does not take
        or a value outside its ``choices``."""
        accepted = self.option_names()
        for key, value in options.items():
            if accepted is not None and key not in accepted:
                takes = ", ".join(accepted) if accepted else "no options"
                raise SlabtrackInputError(f"{field}.{key}", f"task {name or 'this task'!r} takes no option {key!r} "
                                          f"(it takes: {takes})")
            allowed = dict(self.choices).get(key)
            if allowed is not None and value not in allowed:
                raise SlabtrackInputError(f"{field}.{key}", f"must be one of {', '.join(allowed)}, got {value!r}")

    def check_plan(self, config: SlabtrackConfig, options: dict[str, Any]) -> None:
        """The task's own up-front checks of one run (see the class docstring); field names are dotted
        config paths."""
        if self.check is not None:
            self.check(config, **options)


#: Built-in task names usable in ``[[study.sweeps]]`` (``task = "simulate"``).
BUILTIN_TASKS: dict[str, str] = {
    "co2": "slabtrack.study.tasks:co2",
    "static_check": "slabtrack.study.tasks:static_check",
    "simulate": "slabtrack.study.tasks:simulate",
    "stress": "slabtrack.study.tasks:stress",
}


#: Entry-point group through which installed packages register tasks (name → "module:attribute").
PLUGIN_GROUP = "slabtrack.tasks"


def registered_tasks() -> dict[str, str]:
    """Tasks registered by installed packages in the :data:`PLUGIN_GROUP` entry-point group."""
    from importlib.metadata import entry_points

    try:
        return {ep.name: ep.value for ep in entry_points(group=PLUGIN_GROUP)}
    except Exception:  # noqa: BLE001 — broken package metadata must not break the built-in tasks
        return {}


def _own_module(module_name: str) -> bool:
    return module_name == "slabtrack" or module_name.startswith("slabtrack.")


def check_task_allowed(name: str, allow_plugins: bool = False, field: str = "task") -> None:
    """Raise :class:`SlabtrackInputError` unless ``name`` may run without importing foreign code: a
    built-in or registered name, a :class:`Task` object of the slabtrack package, or (with
    ``allow_plugins``) any ``package.module:function``.  Nothing outside slabtrack is imported here."""
    if not isinstance(name, str):
        raise SlabtrackInputError(field, f"must be a task name, got {name!r}")
    if name in BUILTIN_TASKS or allow_plugins:
        return
    registered = registered_tasks()
    if name in registered or name in registered.values():
        return
    module_name, sep, attr = name.partition(":")
    if not sep or not module_name or not attr:
        return  # resolve_task reports the unknown name
    if _own_module(module_name):
        try:
            obj = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError):
            return  # resolve_task reports it
        if isinstance(obj, Task):
            return
        raise SlabtrackInputError(field, f"{name!r} is not a slabtrack task")
    raise SlabtrackInputError(
        field, f"task {name!r} would import and run code from {module_name!r}; pass --allow-plugin-tasks "
        f"to allow it, or register it in the {PLUGIN_GROUP!r} entry-point group")


def resolve_task(name: str, field: str = "task") -> Task:
    """The :class:`Task` for a built-in or registered short name or ``"package.module:attribute"``.  A
    plain function found there becomes a task without a basis.  (Consent is checked before, by
    :func:`check_task_allowed`: this imports the module.)"""
    target = BUILTIN_TASKS.get(name)
    if target is None:
        target = registered_tasks().get(name, name) if ":" not in name else name
    module_name, sep, attr = target.partition(":")
    if not sep or not module_name or not attr:
        known = ", ".join(BUILTIN_TASKS)
        raise SlabtrackInputError(field, f"unknown task {name!r}; use one of {known} or 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
        fn = getattr(module, attr)
    except (ImportError, AttributeError) as err:
        raise SlabtrackInputError(field, f"cannot load task {name!r}: {err}") from None
    if isinstance(fn, Task):
        return fn
    if not callable(fn):
        raise SlabtrackInputError(field, f"task {name!r} is not callable")
    return Task(run=fn)


def basis_task_of(run: RunSpec) -> str | None:
    """Name of the basis task the run's task declares, else ``None``."""
    return resolve_task(run.task).basis


def basis_options_of(run: RunSpec) -> dict[str, Any]:
    """The run options that select its basis (e.g. the panel state and model); they are passed to the
    basis task and enter the basis key."""
    names = resolve_task(run.task).basis_options
    return {k: run.options[k] for k in names if k in run.options}


def basis_sections_of(run: RunSpec) -> tuple[str, ...]:
    """Config sections the run's basis depends on: ``spec.BASIS_SECTIONS`` plus the task's own (so runs
    that differ there get separate basis tasks)."""
    from slabtrack.study.spec import BASIS_SECTIONS

    extra = resolve_task(run.task).basis_sections
    return BASIS_SECTIONS + (tuple(extra(basis_options_of(run))) if extra is not None else ())


# ----------------------------------------------------------------------------------- built-in tasks
def _co2(config: SlabtrackConfig) -> dict[str, float]:
    """Cement CO2 per metre of the config's design (paper Eq. 1); a cheap task for tests and examples."""
    from slabtrack.codes.co2 import concrete_co2_per_m

    d = config.design
    mat = config.materials
    c_panel = mat.concrete_class(d.panel_class, field="design.panel_class").require_cement_content()
    co2 = concrete_co2_per_m(mat.alpha_c, c_panel, d.w1, d.t1, mat.roadbed.cement_content, d.w2, d.t2)
    return {"co2_kg_per_m": float(co2), "t1_m": d.t1, "t2_m": d.t2}


def _static_check(config: SlabtrackConfig) -> dict[str, float]:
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


def _basis_simulate(config: SlabtrackConfig, panel_state: str = "uncracked") -> str:
    """Track model and modal basis of a passage, once per design (on-disk cache ``modal.cache_dir``)."""
    from slabtrack.dynamics.passage import track_and_basis

    _, basis = track_and_basis(config, panel_state, config.simulation.model)
    return str(basis.meta.get("cache_key", ""))


def _simulate(config: SlabtrackConfig, panel_state: str = "uncracked") -> dict[str, Any]:
    """One vehicle passage (``irregularity.track_class``, ``simulation.speed/seed/model``): the
    contact-force statistics of ``Passage.summary`` (F/P0 over the evaluation zone)."""
    from slabtrack.dynamics.passage import run_passage

    p = run_passage(config, config.irregularity.track_class, config.simulation.speed, config.simulation.seed,
                    panel_state, config.simulation.model, n_chunks=1)
    s = p.summary()
    out: dict[str, Any] = {k: v for k, v in s.items() if isinstance(v, (int, float))}
    out["max_contact_force_ratio_per_wheel"] = np.asarray(s["max_contact_force_ratio_per_wheel"], dtype=float)
    if p.defects is not None:  # wheel defects: P1, P2 (docs/dynamics.md, Wheel defects)
        from slabtrack.dynamics.impacts import impact_summary

        out |= {k: float("nan") if v is None else v for k, v in impact_summary(p).items() if k in ("p1_N", "p2_N")}
    return out


def cracked_panel_sections(options: dict[str, Any]) -> tuple[str, ...]:
    """A cracked panel's stiffness comes from the RC model (``rc`` section); an uncracked one's not."""
    return () if options.get("panel_state", "uncracked") == "uncracked" else ("rc",)


def _stress(config: SlabtrackConfig, panel_state: str = "uncracked") -> dict[str, float]:
    """Stress maxima in the panel for one passage on the 3D model (paper Figs 9–11 numbers)."""
    from slabtrack.stress.analysis import stress_analysis

    f = stress_analysis(config, panel_state=panel_state, frames=0)
    return {k: float(v) for k, v in f.summary().items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def _basis_stress(config: SlabtrackConfig, panel_state: str = "uncracked") -> str:
    from slabtrack.stress.analysis import stress_setup

    _, _, basis = stress_setup(config, panel_state)
    return str(basis.meta.get("cache_key", ""))


def _stress_basis_sections(options: dict[str, Any]) -> tuple[str, ...]:
    """The stress basis also stores per-mode resultants at the ``stress`` section's points."""
    return ("stress",) + cracked_panel_sections(options)


def _check_design(config: SlabtrackConfig, **_options: Any) -> None:
    """Up-front check of every built-in task: the design's concrete class exists."""
    config.materials.concrete_class(config.design.panel_class, field="design.panel_class")


def _check_passage(config: SlabtrackConfig, panel_state: str = "uncracked") -> None:
    """Up-front checks of a passage (simulate, stress): the design, the time-step limit of the retained
    modes, a measured profile that can be read, and a panel state the track has."""
    from slabtrack.dynamics.passage import check_time_step

    _check_design(config)
    check_time_step(config)
    if config.irregularity.file is not None:
        from slabtrack.dynamics.irregularity import check_profile_file

        check_profile_file(config.irregularity.file)
    if config.track.base == "rigid" and panel_state != "uncracked":
        raise SlabtrackInputError("track.base", f"the rigid-base track has no panel to be {panel_state}")
    if config.output.receivers:
        _check_receivers(config, panel_state)


_RECEIVERS_CHECKED: set[str] = set()


def _check_receivers(config: SlabtrackConfig, panel_state: str) -> None:
    """Receivers on the run's track model (built, not solved: the basis is the expensive stage), once per
    distinct track and receiver set of the plan."""
    import json

    from slabtrack.dynamics.passage import build_track
    from slabtrack.dynamics.receivers import receiver_functionals

    key = json.dumps([config.model_dump(mode="json", include={"design", "materials", "track", "rc", "output"}),
                      panel_state, config.simulation.model], sort_keys=True, default=str)
    if key in _RECEIVERS_CHECKED:
        return
    receiver_functionals(build_track(config, panel_state, config.simulation.model), config)
    _RECEIVERS_CHECKED.add(key)


_PANEL_STATE_CHOICE = (("panel_state", tuple(PANEL_STATES)),)
_PASSAGE_IMPORTS = ("slabtrack.dynamics.passage",)
_STRESS_IMPORTS = ("slabtrack.dynamics.passage", "slabtrack.stress.analysis")

co2 = Task(run=_co2, check=_check_design)
static_check = Task(run=_static_check, check=_check_design)
basis_simulate = Task(run=_basis_simulate, imports=_PASSAGE_IMPORTS, choices=_PANEL_STATE_CHOICE)
simulate = Task(run=_simulate, basis="slabtrack.study.tasks:basis_simulate", basis_options=("panel_state",),
                basis_sections=cracked_panel_sections, uses_seed=True, imports=_PASSAGE_IMPORTS,
                choices=_PANEL_STATE_CHOICE, check=_check_passage)
basis_stress = Task(run=_basis_stress, imports=_STRESS_IMPORTS, choices=_PANEL_STATE_CHOICE)
stress = Task(run=_stress, basis="slabtrack.study.tasks:basis_stress", basis_options=("panel_state",),
              basis_sections=_stress_basis_sections, uses_seed=True, imports=_STRESS_IMPORTS,
              choices=_PANEL_STATE_CHOICE, check=_check_passage)
