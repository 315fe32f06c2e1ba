"""The supported Python entry points of slabtrack, one function per step of the workflow.

Everything here is SI (m, s, N, Pa, kg; speeds in m/s), as the config files are.  The functions are
thin, documented front doors to the modules that do the work; their results are typed objects with
``to_dataset()`` (xarray) or ``to_frame()``-style exports, and plots that accept ``ax=`` and return the
figure.

A short track, its 2D passage and the contact force (docs/api.md, "Quick start")::

    import slabtrack as st

    config = st.load_config(overrides={"track": {"layout": {"n_seats": 48, "shell_panels": 2}}})
    track = st.build_track(config, model="2d")
    basis = st.modal_basis(track, config)
    passage = st.run_passage(config, "C", speed=250 / 3.6, seed=1, model="2d", track_basis=(track, basis))
    fig = passage.plot()

Workflow: :func:`load_config` → :func:`check_static_design` / :func:`optimise_static_design` (paper
§5.1) → :func:`build_track`, :func:`build_vehicle`, :func:`modal_basis` (paper §3) →
:func:`run_passage` (paper §5.2) → :func:`stress_field` (paper Figs 9–11) → :func:`run_study` (sweeps,
resumable) → :func:`run_design` (CO2-optimal design under dynamic constraints, docs/design.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the heavy modules load when a function is first called
    import pandas as pd

    from slabtrack.config import SlabtrackConfig
    from slabtrack.design.result import DesignResult
    from slabtrack.dynamics.interaction import Passage
    from slabtrack.dynamics.vehicle import VehicleModel
    from slabtrack.fe.model import TrackModel
    from slabtrack.modal.basis import ModalBasis
    from slabtrack.static.check import DesignCheck
    from slabtrack.static.optimise import OptimalDesign
    from slabtrack.stress.field import StressField
    from slabtrack.study.store import StudyResult

__all__ = [
    "build_track",
    "build_vehicle",
    "check_static_design",
    "load_config",
    "modal_basis",
    "optimise_static_design",
    "run_design",
    "run_passage",
    "run_study",
    "stress_field",
    "study_table",
]


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> SlabtrackConfig:
    """Load and validate a configuration (TOML), then apply nested overrides.

    Parameters
    ----------
    path : str or Path, optional
        A TOML file (SI units, docs/config_reference.md); None: the defaults, which are the paper's case.
    overrides : dict, optional
        Nested changes, e.g. ``{"design": {"t1": 0.2}}`` (t1 in m).

    Returns
    -------
    SlabtrackConfig
        The validated, immutable configuration.

    Raises
    ------
    SlabtrackInputError
        A value out of range, a wrong type or an unknown key; the message names the dotted field.

    Examples
    --------
    >>> import slabtrack as st
    >>> st.load_config(overrides={"design": {"t1": 0.2}}).design.t1
    0.2
    """
    from slabtrack.config import load_config as _load

    return _load(path, overrides)


def check_static_design(config: SlabtrackConfig, axle_load_kg: float | None = None) -> DesignCheck:
    """Static EN 16432-2-style check of ``config.design`` (paper §2, Fig. 1; docs/static_method.md).

    Parameters
    ----------
    config : SlabtrackConfig
        The design (``config.design``: panel class, t1, t2, w1, w2 in m) and the method.
    axle_load_kg : float, optional
        Axle load, kg; None: ``config.static.load.axle_load``.

    Returns
    -------
    DesignCheck
        Safety factors (dimensionless) per check, stresses (Pa), CO2 (kg/m) and the verdict.

    Raises
    ------
    SlabtrackInputError
        A non-positive axle load.

    Examples
    --------
    >>> import slabtrack as st
    >>> chk = st.check_static_design(st.load_config())
    >>> round(chk.co2_kg_per_m) > 0
    True
    """
    from slabtrack.static.check import check_design

    return check_design(config, axle_load_kg=axle_load_kg)


def optimise_static_design(config: SlabtrackConfig, axle_load_kg: float | None = None,
                           classes: Sequence[str] | None = None) -> list[OptimalDesign]:
    """The CO2-optimal dimensions of each panel concrete class (paper Eq. 1, Table 5).

    Parameters
    ----------
    config : SlabtrackConfig
        Method, materials and bounds of the dimensions.
    axle_load_kg : float, optional
        Axle load, kg; None: ``config.static.load.axle_load``.
    classes : sequence of str, optional
        Panel concrete classes (e.g. ``("C40/50",)``); None: the paper's three (C25/30, C40/50, C50/60).

    Returns
    -------
    list of OptimalDesign
        Per class: t1, t2, w1, w2 (m), CO2 (kg/m), the limiting check and feasibility.

    Raises
    ------
    SlabtrackInputError
        A non-positive axle load.

    Examples
    --------
    >>> import slabtrack as st
    >>> [d.concrete_class for d in st.optimise_static_design(st.load_config(), classes=("C40/50",))]
    ['C40/50']
    """
    from slabtrack.paper import PANEL_CLASSES
    from slabtrack.static.optimise import optimise_classes

    return optimise_classes(config, axle_load_kg, tuple(classes) if classes is not None else PANEL_CLASSES)


def build_track(config: SlabtrackConfig, panel_state: str = "uncracked", model: str | None = None) -> TrackModel:
    """The finite-element track of ``config`` (paper §3; docs/fe_model.md).

    Parameters
    ----------
    config : SlabtrackConfig
        Track layout, rail, pads, layers and mesh (``[track]``).
    panel_state : {"uncracked", "cracked_short", "cracked_long"}
        The panel's stiffness: uncracked, or the cracked equivalent panel (docs/stress.md, Model).
    model : {"3d", "2d"}, optional
        The 3D shell model of the paper or the 2D beam stack (half track, fast); None:
        ``config.simulation.model``, **3d** by default (the one default of the API and the CLI).

    Returns
    -------
    TrackModel
        K, C, M (SI), the rail lines with their DOFs, typed parts and the rail section.

    Raises
    ------
    SlabtrackInputError
        An unknown panel state or model.

    Examples
    --------
    >>> import slabtrack as st
    >>> track = st.build_track(st.load_config(), model="2d")
    >>> len(track.rails)
    1
    """
    from slabtrack.dynamics.passage import build_track as _build

    return _build(config, panel_state, model)


def build_vehicle(config: SlabtrackConfig, model: str | None = None) -> VehicleModel:
    """The vehicle of ``config.vehicle``: the 11-DOF bogie (3D), the half bogie (2D) or moving loads.

    Parameters
    ----------
    config : SlabtrackConfig
        Masses (kg), stiffnesses (N/m), dampings (N·s/m), the Hertz contact (``[vehicle]``).
    model : {"3d", "2d"}, optional
        The track model the vehicle runs on; None: ``config.simulation.model`` (3d by default).

    Returns
    -------
    VehicleModel
        M, C, K, the external (gravity) load in N and the contacts.

    Raises
    ------
    SlabtrackInputError
        An unknown model.

    Examples
    --------
    >>> import slabtrack as st
    >>> round(st.build_vehicle(st.load_config()).static_wheel_load)
    83876
    """
    from slabtrack.dynamics.passage import vehicle_for

    return vehicle_for(config, config.simulation.model if model is None else model)


def modal_basis(track: TrackModel, config: SlabtrackConfig, *, cache: bool = True) -> ModalBasis:
    """The complex modal basis of ``track`` below ``config.modal.fmax`` (paper §3; docs/modal.md).

    Parameters
    ----------
    track : TrackModel
        From :func:`build_track`.
    config : SlabtrackConfig
        ``[modal]``: fmax (Hz), solver, cache folder.
    cache : bool
        Reuse and store the basis in the on-disk cache (``SLABTRACK_CACHE_DIR``).

    Returns
    -------
    ModalBasis
        Complex eigenvalues ``lam`` (1/s), the rail mode shapes and what the passage needs.

    Raises
    ------
    NumericalCheckError
        The eigen-solution fails its orthogonality or count checks.

    Examples
    --------
    >>> import slabtrack as st
    >>> cfg = st.load_config(overrides={"track": {"layout": {"n_seats": 48, "shell_panels": 2}}})
    >>> basis = st.modal_basis(st.build_track(cfg, model="2d"), cfg)
    >>> basis.n_modes > 0
    True
    """
    from slabtrack.modal.solve import modal_basis as _basis

    return _basis(track, config.modal, cache)


def run_passage(
    config: SlabtrackConfig,
    track_class: str | None = None,
    speed: float | None = None,
    seed: int | None = None,
    panel_state: str = "uncracked",
    model: str | None = None,
    *,
    track_basis: tuple[TrackModel, ModalBasis] | None = None,
    progress: Callable[[int], None] | None = None,
) -> Passage:
    """One bogie passage over a random irregularity (paper §3, §5.2; docs/dynamics.md).

    Parameters
    ----------
    config : SlabtrackConfig
        Track, modal, vehicle, irregularity and simulation settings.
    track_class : {"A", "B", "C", "D", "E"}, optional
        Irregularity class; None: ``config.irregularity.track_class``.
    speed : float, optional
        Vehicle speed, m/s (250 km/h = 69.44 m/s); None: ``config.simulation.speed``.
    seed : int, optional
        Seed of the random irregularity; None: ``config.simulation.seed``.
    panel_state : {"uncracked", "cracked_short", "cracked_long"}
        The panel's stiffness.
    model : {"3d", "2d"}, optional
        The track model: 3D, the paper's shell model, or 2D, quick beams; None:
        ``config.simulation.model``, **3d** by default (a 3D basis of the paper's track takes minutes
        and several GiB once, then comes from the cache; pass ``"2d"`` for a quick look).
    track_basis : tuple, optional
        A prebuilt ``(TrackModel, ModalBasis)`` to reuse.
    progress : callable, optional
        Called with 1 after each chunk of the time integration.

    Returns
    -------
    Passage
        Contact forces (N), rail deflection (m), irregularity (m) per time step (s);
        ``summary()`` (F/P_0 statistics over the evaluation zone), ``to_dataset()`` (xarray, CF
        attributes), ``plot(ax=...)`` (matplotlib figure).

    Raises
    ------
    SlabtrackInputError
        An unknown track class, panel state or model, a non-positive speed, a non-integer seed or a
        time step above the limit of the retained modes.

    Examples
    --------
    >>> import slabtrack as st
    >>> cfg = st.load_config(overrides={"track": {"layout": {"n_seats": 48, "shell_panels": 2}}})
    >>> p = st.run_passage(cfg, track_class="C", speed=250 / 3.6, seed=1, model="2d")
    >>> 1.0 < p.summary()["max_contact_force_ratio"] < 2.0
    True
    """
    from slabtrack.dynamics.passage import run_passage as _run

    cls = config.irregularity.track_class if track_class is None else track_class
    v = config.simulation.speed if speed is None else speed
    s = config.simulation.seed if seed is None else seed
    return _run(config, cls, v, s, panel_state, model, track_basis=track_basis, progress=progress)


def stress_field(
    config: SlabtrackConfig,
    track_class: str | None = None,
    speed: float | None = None,
    seed: int | None = None,
    panel_state: str = "uncracked",
    *,
    frames: int | None = None,
) -> StressField:
    """Stress maxima in the concrete during one passage on the 3D model (paper Figs 9–11; docs/stress.md).

    Parameters
    ----------
    config : SlabtrackConfig
        As for :func:`run_passage`, plus ``[stress]``.
    track_class : {"A", "B", "C", "D", "E"}, optional
        None: ``config.irregularity.track_class``.
    speed : float, optional
        m/s; None: ``config.simulation.speed``.
    seed : int, optional
        None: ``config.simulation.seed``.
    panel_state : {"uncracked", "cracked_short", "cracked_long"}
        The panel's stiffness.
    frames : int, optional
        Also keep this many time frames of the stress resultants (for VTK output).

    Returns
    -------
    StressField
        Per point of the panel and roadbed shells the maxima over time of M_xx, M_yy (N·m/m) and the
        principal stress (Pa); ``summary()``, ``to_dataset()``, ``plot_maps(axes=...)`` (a matplotlib figure), ``save_maps(folder)``.

    Raises
    ------
    SlabtrackInputError
        An unknown track class or panel state, a non-positive speed.

    Examples
    --------
    >>> import slabtrack as st
    >>> cfg = st.load_config(overrides={"track": {"layout": {"n_seats": 48, "shell_panels": 2}}})
    >>> field = st.stress_field(cfg, track_class="C", speed=250 / 3.6)  # doctest: +SKIP
    """
    from slabtrack.stress.analysis import stress_analysis

    return stress_analysis(config, track_class=track_class, speed=speed, seed=seed, panel_state=panel_state,
                           frames=frames)


def run_study(config: SlabtrackConfig, out_dir: str | Path, sweeps: Sequence[str] | None = None, *,
              executor: str = "serial", n_workers: int = 1) -> StudyResult:
    """Run the sweeps of ``[[study.sweeps]]`` into a resumable, checksummed store (docs/user_guide.md).

    Parameters
    ----------
    config : SlabtrackConfig
        The base configuration and its ``[[study.sweeps]]``.
    out_dir : str or Path
        The study folder; runs already stored there are skipped (verified first).
    sweeps : sequence of str, optional
        Only these sweeps (by name); None: all.
    executor : {"serial", "dask"}
        In this process, or on a local Dask cluster of ``n_workers`` processes.
    n_workers : int
        Dask worker processes.

    Returns
    -------
    StudyResult
        Runs computed, skipped and failed, timings and checksums; the data are in
        ``out_dir/runs/*.nc`` (see :func:`study_table`).

    Raises
    ------
    SlabtrackInputError
        No sweep, too many runs, an unknown executor.

    Examples
    --------
    >>> import slabtrack as st
    >>> cfg = st.load_config(overrides={"study": {"sweeps": [
    ...     {"name": "co2", "task": "co2", "parameters": {"design.t1": [0.1, 0.2]}}]}})
    >>> st.run_study(cfg, "results/co2").computed  # doctest: +SKIP
    """
    from slabtrack.study.executor import run_study as _run
    from slabtrack.study.spec import expand_study

    return _run(expand_study(config, sweeps), out_dir, executor=executor, n_workers=n_workers)


def study_table(out_dir: str | Path) -> pd.DataFrame:
    """One row per stored run of a study folder: parameters, seed, status and every scalar result.

    Parameters
    ----------
    out_dir : str or Path
        A folder written by :func:`run_study` (or ``slabtrack study``).

    Returns
    -------
    pandas.DataFrame
        Indexed by run name.

    Raises
    ------
    SlabtrackInputError
        ``out_dir`` is not a study folder.

    Examples
    --------
    >>> import slabtrack as st
    >>> st.study_table("results/co2")  # doctest: +SKIP
    """
    import pandas as pd

    from slabtrack.study.listing import list_runs

    rows = list_runs(out_dir)
    return pd.DataFrame(rows).set_index("name") if rows else pd.DataFrame()


def run_design(config: SlabtrackConfig, out_dir: str | Path, *, quick: bool = True) -> DesignResult:
    """CO2-optimal dimensions under the dynamic constraints of ``[dynamic_design]`` (docs/design.md).

    Parameters
    ----------
    config : SlabtrackConfig
        Classes, constraints, track classes, speeds and realisations (``[dynamic_design]``).
    out_dir : str or Path
        Folder of the evaluation store (resumable).
    quick : bool
        Search on the quick model only (True) or refine each optimum on the reference model.

    Returns
    -------
    DesignResult
        Per class the optimum (t1, t2 in m; CO2 in kg/m), the governing constraint and every trial;
        ``save(folder)``, ``plot_region(path, ax=...)`` (a matplotlib figure).

    Raises
    ------
    SlabtrackInputError
        An inconsistent design request.

    Examples
    --------
    >>> import slabtrack as st
    >>> st.run_design(st.load_config(), "results/design")  # doctest: +SKIP
    """
    from slabtrack.design.optimise import run_design as _run

    return _run(config, out_dir, quick=quick)
