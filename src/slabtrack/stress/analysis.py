"""One stress analysis (paper Figs. 9–11), the spread over realisations (Table 8), and the
maximum moment fed to the RC panel check (docs/stress.md, Model; docs/verification.md, Paper results of Section 5.2).

Chain: 3D track (``fe.track3d`` via ``dynamics.passage.build_track``) → :class:`ShellRecovery` →
modal basis with the per-mode resultant hook (cached on disk) → passage (``run_passage``: contact
forces and modal coordinates) → :func:`superpose_maxima` → :class:`StressField`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from slabtrack import paper
from slabtrack.caches import ProcessCache
from slabtrack.dynamics.loads import rail_load_matrix
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.model import rail_section
from slabtrack.stress.field import StressField
from slabtrack.stress.maps import bed_outlines
from slabtrack.stress.recovery import ShellRecovery, shell_recovery
from slabtrack.stress.static_cases import (
    constant_columns,
    curling_cases_for,
    curling_differences,
    dead_weight_for,
    merge_maxima,
)
from slabtrack.stress.superposition import (
    passage_samples,
    shell_zone_rail_dofs,
    static_correction_operator,
    superpose_history,
    superpose_maxima,
)
from slabtrack.types import PANEL_STATES, TRACK_CLASSES

#: Paper §5.2 (Figs. 9–11, Table 8), C25/30, t1 0.19, t2 0.26 m, 250 km/h, class C, uncracked.
PAPER_MAXIMA = paper.STRESS_MAXIMA

_SETUP = ProcessCache("stress.stress_setup", maxsize=1)  # (track, recovery, basis): one reference model at a time


def _setup_key(config, panel_state: str) -> str:
    return json.dumps([config.model_dump(mode="json", exclude={"simulation", "irregularity", "vehicle", "study"}),
                       panel_state], sort_keys=True, default=str)


def stress_setup(config, panel_state: str = "uncracked", progress: Callable[[int], None] | None = None):
    """(TrackModel, ShellRecovery, ModalBasis with per-mode resultants), memoised in-process; the
    basis is cached on disk by :func:`slabtrack.modal.modal_basis` (key includes the hook).  Panel and
    roadbed receivers (``[[output.receivers]]``) add the DOFs they read, as in
    :func:`slabtrack.dynamics.passage.track_and_basis`."""
    from slabtrack.dynamics.passage import build_track, defect_settings
    from slabtrack.dynamics.receivers import receiver_dofs
    from slabtrack.modal import modal_basis

    config = defect_settings(config)  # wheel defects: the automatic modal cut-off (docs/dynamics.md)
    key = _setup_key(config, panel_state)
    if key not in _SETUP:
        track = build_track(config, panel_state, "3d")
        rec = shell_recovery(track, config.stress.points, tuple(config.stress.parts))
        dtype = np.dtype(config.stress.precision)
        extras_key = rec.extras_key if dtype == np.float32 else f"{rec.extras_key}-{dtype.name}"
        keep = receiver_dofs(track, config) if config.output.receivers else None
        basis = modal_basis(track, config.modal, keep_dofs=keep if keep is not None and keep.size else None,
                            extras=rec.modal_extras(dtype), extras_key=extras_key, progress=progress)
        _SETUP.clear()  # one reference model in memory at a time (they are large)
        _SETUP[key] = (track, rec, basis)
    return _SETUP[key]


def field_from_passage(config, track, rec: ShellRecovery, basis, passage, *, frames: int | None = None,
                       progress: Callable[[int], None] | None = None) -> StressField:
    """Maxima (and VTK frames) of one passage over the track."""
    sc = config.stress
    t0 = time.perf_counter()
    lay = track.layout
    correction = None
    idx = passage_samples(passage, sc.output_stride)
    if sc.static_correction:
        rs = rail_section(track, config)
        EI, kGA = rs.EI, rs.kappa_GA
        rd = shell_zone_rail_dofs(track, sc.static_correction_margin)
        R_res = static_correction_operator(track, rec, basis, rd)
        correction = (R_res, rail_load_matrix(track, passage, idx, rd, EI, kGA))
    dead = dead_weight_for(config, track, rec)  # static state on the actual support (None: off)
    if dead is not None:
        correction = constant_columns(correction, dead.resultants, idx.size)
    # curling (stress.curling): one combination per temperature case, enveloped point by point
    curl = curling_cases_for(config, track, rec)
    combos = [constant_columns(correction, c.resultants, idx.size) for c in curl] or [correction]
    t1 = time.perf_counter()
    mxs = [superpose_maxima(rec, basis, passage, stride=sc.output_stride, chunk=sc.chunk_size,
                            dtype=np.dtype(sc.precision), window_margin=sc.time_window_margin,
                            correction=corr, panel_length=float(lay.panel_length),
                            x0=float(lay.shell_x[0]), method=sc.maxima_method, coarse_stride=sc.coarse_stride,
                            refine_safety=sc.refine_safety, coarse_rank_tol=sc.coarse_rank_tol, progress=progress)
           for corr in combos]
    mx, picks = merge_maxima(mxs) if curl else (mxs[0], None)
    t2 = time.perf_counter()
    n_frames = sc.vtk_frames if frames is None else frames
    frame_t = np.zeros(0)
    frame_R = None
    if n_frames > 0:
        # frames while the bogie is over the shell zone
        x0, x1 = lay.shell_x
        xm = passage.contact_x[idx].mean(axis=1)
        inside = np.flatnonzero((xm >= x0) & (xm <= x1))
        if inside.size:
            pick = inside[np.unique(np.linspace(0, inside.size - 1, n_frames).round().astype(int))]
            samples = np.arange(passage.t_eta.size)[:: sc.output_stride][pick]
            corr = None
            if correction is not None:
                corr = (correction[0], correction[1][:, pick])
            frame_R = superpose_history(basis, passage, samples, correction=corr)
            frame_t = passage.t[idx[pick]]
    meta = {
        "n_modes": int(basis.n_modes), "n_real": int(basis.extras["stress_resultants"].shape[2]),
        "element_size_m": float(config.track.mesh.element_size),
        "time_static_correction_s": t1 - t0, "time_maxima_s": t2 - t1,
        "gflop_maxima": mx.flops / 1e9, "static_correction": bool(sc.static_correction),
        "maxima_method": sc.maxima_method, "maxima_refine_fraction": mx.refine_fraction,
        "coarse_rank_tol": sc.coarse_rank_tol,
        "time_window_margin_m": sc.time_window_margin, "output_stride": sc.output_stride,
        "precision": sc.precision, "passage_wall_time_s": float(passage.wall_time_s),
        "modal_cache_hit": bool(basis.meta.get("cache_hit", False)),
        "modal_cache_key": basis.meta.get("cache_key"),
        # provenance of a reused basis (modal.reuse = "auto"): the seed basis and the certificate
        "modal_reuse": basis.meta.get("reuse"),
        "dead_weight": None if dead is None else dead.summary(),
        "curling_cases": [c.name for c in curl],
    }
    bed = bed_outlines(track.parts3d.foundation if track.parts3d is not None else None)
    return StressField(
        points_kind=rec.points, xyz=rec.xyz, point_panel=rec.point_panel, thickness=rec.thickness,
        cells=rec.cells, maxima=mx, frame_times=frame_t, frames=frame_R,
        seat_x=np.asarray(track.parts3d.pads.seat_x) if track.parts3d is not None else None,
        rail_y=np.asarray([rl.y for rl in track.rails]), inputs=dict(passage.inputs), seed=passage.seed, meta=meta,
        static_resultants=None if dead is None else dead.resultants,
        curling_resultants=np.stack([c.resultants for c in curl]) if curl else None, curling_picks=picks,
        bed_voids=bed[0], bed_zones=bed[1],
    )


def stress_analysis(
    config,
    *,
    track_class: str | None = None,
    speed: float | None = None,
    seed: int | None = None,
    panel_state: str = "uncracked",
    frames: int | None = None,
    progress: Callable[[int], None] | None = None,
    defect_shift: float = 0.0,
) -> StressField:
    """Stress maxima of one passage (paper Figs. 9–11).  Defaults: ``config.irregularity.track_class``,
    ``config.simulation.speed`` (m/s), ``config.simulation.seed``; ``defect_shift`` (m) moves the wheel
    defects (``dynamics.passage.run_passage``)."""
    from slabtrack.dynamics.passage import run_passage

    t0 = time.perf_counter()

    cls = config.irregularity.track_class if track_class is None else track_class
    v = config.simulation.speed if speed is None else speed
    s = config.simulation.seed if seed is None else seed
    # validated before the (expensive) modal basis
    if cls not in TRACK_CLASSES:
        raise SlabtrackInputError("track_class", f"unknown track class {cls!r} (expected A–E)")
    if not v > 0:
        raise SlabtrackInputError("speed", f"must be > 0, got {v}")
    if panel_state not in PANEL_STATES:
        raise SlabtrackInputError("panel_state", f"must be one of {', '.join(PANEL_STATES)}, got {panel_state!r}")
    if config.stress.curling:
        curling_differences(config, config.design.t1)  # refuses a temperature load the FE case cannot take
    track, rec, basis = stress_setup(config, panel_state)
    t_basis = time.perf_counter() - t0
    passage = run_passage(config, cls, v, s, panel_state, "3d", track_basis=(track, basis), defect_shift=defect_shift)
    f = field_from_passage(config, track, rec, basis, passage, frames=frames, progress=progress)
    f.receivers = passage.receivers
    f.meta |= {"time_setup_s": t_basis, "wall_time_s": time.perf_counter() - t0,
               "max_contact_force_ratio": passage.summary()["max_contact_force_ratio"],
               "track_class": cls, "speed_m_s": float(v), "panel_state": panel_state}
    return f


@dataclass(frozen=True)
class Table8:
    """Normalised standard deviation (std/mean, ddof = 1) of the three maxima over realisations."""

    seeds: tuple[int, ...]
    maxima: dict[str, tuple[float, ...]]
    std_over_mean: dict[str, float]
    paper: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        return {"seeds": list(self.seeds), "maxima": {k: list(v) for k, v in self.maxima.items()},
                "std_over_mean": self.std_over_mean, "paper_std_over_mean": self.paper}


def table8(config, *, n: int | None = None, seed: int | None = None, track_class: str | None = None,
           speed: float | None = None, panel_state: str = "uncracked",
           progress: Callable[[int], None] | None = None) -> Table8:
    """Table 8: the three maxima for ``n`` realisations (seeds seed … seed + n − 1)."""
    n = config.stress.realisations if n is None else int(n)
    if n < 2:
        raise SlabtrackInputError("stress.realisations", "needs at least 2 realisations")
    s0 = config.simulation.seed if seed is None else seed
    seeds = tuple(int(s0) + i for i in range(n))
    rows = []
    for s in seeds:
        rows.append(stress_analysis(config, track_class=track_class, speed=speed, seed=s,
                                    panel_state=panel_state, frames=0).summary())
        if progress is not None:
            progress(1)
    maxima = {k: tuple(float(r[k]) for r in rows) for k in PAPER_MAXIMA}
    som = {k: float(np.std(v, ddof=1) / np.mean(v)) for k, v in maxima.items()}
    return Table8(seeds, maxima, som, dict(paper.TABLE8_BY_FIELD))


def rc_check_of_field(config, field: StressField, *, restraint: str = "none", term: str = "long"):
    """Feed the largest panel bending moment (max of the longitudinal and lateral maxima) into the
    RC panel check (``slabtrack.rc.check_panel``, its moment input)."""
    from slabtrack.rc import check_panel

    s = field.summary()
    M = max(s["max_moment_longitudinal_Nm_per_m"], s["max_moment_lateral_Nm_per_m"])
    return check_panel(config, moment_per_m=M, restraint=restraint, term=term)
