"""Static load cases on the actual support, superposed on the dynamic stress resultants (docs/fe_model.md,
Dead weight and Non-uniform support).

Dead weight of the track (rails, panels, roadbed): the consistent body force f = g M u_z, with u_z the
unit rigid vertical translation (w = 1 on every translational w DOF, rotations 0) and M the assembled
consistent mass, so f_i = g ∫ ρ N_i dV — for the beams and rails including the consistent nodal moments
of a uniform load.  z is downward, so f > 0.  The static state K q = f is solved once per model with
one sparse factorisation of K, which the static correction of the truncated modes
(:func:`slabtrack.stress.superposition.static_correction_operator`) shares.  On a uniform bed the dead
weight only settles the track (moments ≪ the dynamic ones); over a void or a soft zone it bends the slab.

A linear Winkler bed cannot follow a gap: a void is modelled as no support at all.  With a
``gap_depth`` the dead-weight deflection of the roadbed in the void is compared with it: if it is
larger the roadbed would touch the ground, a contact the linear model does not have, and its answer
(no support) is then conservative.  Clamped ends: the rigid translation is zero at the fixed DOFs, so
the weight of the half element next to a clamp goes straight into the support (far from the shell zone).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slabtrack.fe.foundation_loads import foundation_pressure, settlement_load, static_factorisation
from slabtrack.fe.model import Track2DParts, Track3DParts, TrackModel
from slabtrack.fe.thermal import curling_load, curling_moment_offset


def vertical_translation(model: TrackModel) -> np.ndarray:
    """Reduced vector of a unit rigid vertical translation (w = 1, rotations 0) of the whole track.

    3D: the w of the rails, beams and shells (the rigid-section MPC gives w = 1 at its slaves too);
    2D: the w of every beam node (duplicated joint nodes included)."""
    u = np.zeros(model.n_dofs)
    parts = model.parts
    if isinstance(parts, Track3DParts):
        q = np.zeros(parts.dofs.n_full_dofs)
        q[np.asarray(parts.rails.node_dofs)[..., 0]] = 1.0
        q[np.asarray(parts.beams.node_dofs)[:, 2]] = 1.0
        if parts.shell is not None:
            q[np.asarray(parts.shell.node_dofs)[:, 2]] = 1.0
        return q[np.asarray(parts.dofs.retained)]
    if isinstance(parts, Track2DParts):
        for beam in parts.beams.values():
            d = np.asarray(beam.all_w_dofs)
            u[d[d >= 0]] = 1.0
        return u
    raise ValueError("the dead weight needs a track model built by fe.track3d or fe.track2d")


def dead_weight_load(model: TrackModel, gravity: float) -> np.ndarray:
    """Consistent dead-weight load f = g M u_z (N, reduced DOFs; z downward).

    Parameters
    ----------
    model : TrackModel
        Assembled track (3D or 2D).
    gravity : float
        g, m/s².

    Returns
    -------
    numpy.ndarray
        (n_dofs,) nodal forces (N) and moments (N·m)."""
    return float(gravity) * (model.M @ vertical_translation(model))


@dataclass(frozen=True)
class VoidGap:
    """Dead-weight deflection of the roadbed over one void (m) against its ``gap_depth`` (None: not
    given); ``closes``: the deflection exceeds the gap (the linear, unsupported answer is conservative)."""

    index: int
    max_deflection_m: float
    gap_depth_m: float | None
    closes: bool

    def to_dict(self) -> dict[str, Any]:
        return {"void": self.index, "max_deflection_m": self.max_deflection_m, "gap_depth_m": self.gap_depth_m,
                "closes_gap": self.closes}


@dataclass(frozen=True)
class StaticCase:
    """One static load case: ``q`` (n_dofs,) the reduced displacements (m, rad), ``resultants``
    (n_pts, 6) at the output points of a recovery (N/m, N·m/m; None without one), the total load (N)
    and the void checks."""

    name: str
    q: np.ndarray
    resultants: np.ndarray | None
    total_load_N: float
    voids: tuple[VoidGap, ...] = ()
    #: the bed pressure of the state (``fe.foundation_loads.foundation_pressure``), 3D models
    pressure: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-able record (no arrays)."""
        return {"name": self.name, "total_load_N": self.total_load_N, "voids": [v.to_dict() for v in self.voids],
                "gap_closed": any(v.closes for v in self.voids), "foundation_pressure": self.pressure}


def void_gaps(model: TrackModel, q: np.ndarray, void_config: tuple = ()) -> tuple[VoidGap, ...]:
    """Largest roadbed deflection (m, downward) at the nodes over each void of a 3D model (shell zone:
    roadbed nodes inside the rectangle; beam zones: w + y φx of the roadbed beam nodes at the void's
    lateral edges), against the void's ``gap_depth`` (``void_config``: ``track.foundation.voids``)."""
    parts = model.parts3d
    if parts is None or parts.foundation is None or not parts.foundation.voids:
        return ()
    qf = model.T @ q if model.T is not None else q
    out = []
    for i, (x0, x1, y0, y1) in enumerate(parts.foundation.voids):
        w = [np.zeros(0)]
        sh = parts.shell
        if sh is not None:
            nodes = np.asarray(sh.nodes)
            road = np.unique(np.asarray(sh.elements)[sh.n_panel_elements:])
            xy = nodes[road]
            sel = road[(xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)]
            w.append(qf[np.asarray(sh.node_dofs)[sel, 2]])
        bn = np.asarray(parts.beams.nodes)
        bsel = np.flatnonzero((bn[:, 2] > 0) & (bn[:, 0] >= x0) & (bn[:, 0] <= x1))
        if bsel.size:
            d = np.asarray(parts.beams.node_dofs)[bsel]
            for y in (y0, y1):
                w.append(qf[d[:, 2]] + y * qf[d[:, 3]])
        wmax = float(np.max(np.concatenate(w))) if sum(a.size for a in w) else 0.0
        gap = void_config[i].gap_depth if i < len(void_config) else None
        out.append(VoidGap(i, wmax, gap, bool(gap is not None and wmax >= gap)))
    return tuple(out)


def dead_weight_case(model: TrackModel, gravity: float, recovery=None, void_config: tuple = (),
                     settlement=None) -> StaticCase:
    """The dead-weight state of ``model`` on its support (module doc).

    Parameters
    ----------
    model : TrackModel
        Assembled track.
    gravity : float
        g, m/s² (``vehicle.gravity``).
    recovery : slabtrack.stress.recovery.ShellRecovery, optional
        Output points at which the resultants are recovered.
    void_config : tuple, optional
        ``track.foundation.voids`` (their ``gap_depth``).
    settlement : SlabtrackConfig, optional
        With ``track.foundation.settlement`` whose ``bending`` is on: the settled ground added to the
        case (dead weight + settlement, one state), and the bed pressure of that state reported.

    Returns
    -------
    StaticCase
        Displacements, resultants (N/m, N·m/m), total load (N) and the gap checks."""
    f = dead_weight_load(model, gravity)
    total = float(vertical_translation(model) @ f)
    name = "dead_weight"
    s = None if settlement is None else settlement.track.foundation.settlement
    if s is not None and s.bending:
        f = f + settlement_load(model, settlement)
        name = "dead_weight+settlement"
    q = static_factorisation(model).solve(f)
    R = None if recovery is None else recovery.resultants(q)
    pressure = {}
    if settlement is not None and model.parts3d is not None:
        pressure = foundation_pressure(model, settlement, q, settled=s is not None and s.bending)
    return StaticCase(name, q, R, total, void_gaps(model, q, void_config), pressure)


def curling_case(model: TrackModel, delta_T: float, alpha: float, recovery=None) -> StaticCase:
    """Curling of the panels (``fe.thermal``): a linear temperature drop ``delta_T`` = T_top − T_bottom
    (K) with expansion ``alpha`` (1/K) on the actual support, solved with the shared factorisation.
    The resultants are M = D_b (κ − κ₀) on the panel points (the stress-free curvature removed).

    Parameters
    ----------
    model : TrackModel
        A ``fe.track3d`` model.
    delta_T : float
        K.
    alpha : float
        1/K.
    recovery : slabtrack.stress.recovery.ShellRecovery, optional
        Output points.

    Returns
    -------
    StaticCase
        Displacements and resultants (N/m, N·m/m); no total load."""
    q = static_factorisation(model).solve(curling_load(model, delta_T, alpha))
    R = None
    if recovery is not None:
        R = recovery.resultants(q)
        R[recovery.point_panel >= 0, 3:6] -= curling_moment_offset(model, delta_T, alpha)
    return StaticCase("curling", q, R, 0.0)


def curling_differences(config, t1: float) -> tuple[float, ...]:
    """ΔT = T_top − T_bottom (K) of the panel's curling load cases from ``[static.temperature]`` (the
    values the Bradbury check uses): the warm top (+``positive_difference``, or +``positive_gradient``·t1)
    and the cool top (−``negative_difference`` or −``negative_gradient``·t1); () when the panel is not
    heated (``acts_on`` "none" or "roadbed").  The FE case heats the panel only (``fe.thermal``), so
    ``acts_on = "composite"`` (one gradient over panel and roadbed) is refused.

    Parameters
    ----------
    config : SlabtrackConfig
        The validated config.
    t1 : float
        Panel depth, m (for a ``gradient`` load).

    Returns
    -------
    tuple of float
        The temperature differences, K."""
    from slabtrack.errors import SlabtrackInputError

    T = config.static.temperature
    if T.acts_on in ("none", "roadbed"):
        return ()
    if T.acts_on == "composite":
        raise SlabtrackInputError("static.temperature.acts_on", "the FE curling case (stress.curling, "
                                  "dynamic_design.temperature_model = 'fe') heats the panel only: use 'panel' or "
                                  "'panel_and_roadbed'")
    if T.load == "gradient":
        return (float(T.positive_gradient) * t1, -float(T.negative_gradient) * t1)
    return (float(T.positive_difference), -float(T.negative_difference))


def curling_cases_for(config, model: TrackModel, recovery) -> tuple[StaticCase, ...]:
    """The curling load cases superposed on the stresses of ``model`` when ``stress.curling`` is on (one
    per temperature difference of :func:`curling_differences`, expansion ``static.temperature.alpha_T``);
    () when off.  Curling is linear in ΔT: the cool-top case is the warm-top one scaled."""
    if not config.stress.curling:
        return ()
    dts = [d for d in curling_differences(config, float(model.inputs["panel"]["t"])) if d != 0.0]
    if not dts:
        return ()
    alpha = float(config.static.temperature.alpha_T)
    unit = curling_case(model, 1.0, alpha, recovery)
    out = []
    for d in dts:
        R = None if unit.resultants is None else unit.resultants * d
        out.append(StaticCase(f"curling_{d:+g}K", unit.q * d, R, 0.0))
    return tuple(out)


def dead_weight_enabled(config) -> bool:
    """``stress.dead_weight``: "auto" → on when the support is non-uniform; True/False force it."""
    setting = config.stress.dead_weight
    if setting == "auto":
        return not config.track.foundation.uniform
    return bool(setting)


_CASES: list = []


def dead_weight_for(config, model: TrackModel, recovery) -> StaticCase | None:
    """The static case superposed on the stresses of ``model``: the dead weight if ``stress.dead_weight``
    asks for it, plus the settled ground if ``track.foundation.settlement.bending``; None if neither.
    Solved once per model (memoised for the last model, recovery and support)."""
    st = config.track.foundation.settlement
    bending = st is not None and st.bending
    on = dead_weight_enabled(config)
    if not (on or bending):
        return None
    g = float(config.vehicle.gravity) if on else 0.0
    key = (g, config.track.foundation.model_dump_json())
    if _CASES and _CASES[0]() is model.K and _CASES[1] is recovery and _CASES[2] == key:
        return _CASES[3]
    case = dead_weight_case(model, g, recovery, tuple(config.track.foundation.voids), settlement=config)
    if not on:
        case = StaticCase("settlement", case.q, case.resultants, 0.0, case.voids, case.pressure)
    _CASES[:] = [weakref.ref(model.K), recovery, key, case]
    return case


def constant_columns(correction: tuple[np.ndarray, np.ndarray] | None, resultants: np.ndarray,
                     n_t: int) -> tuple[np.ndarray, np.ndarray]:
    """Append a static case to the extra columns of the superposition (``correction`` of
    :func:`slabtrack.stress.superposition.superpose_maxima`): its resultants (n_pts, 6) as one more
    operator column, with coordinate 1 at every one of the ``n_t`` steps."""
    R = np.asarray(resultants, dtype=float)[:, :, None]
    ones = np.ones((1, n_t))
    if correction is None:
        return R, ones
    R0, f0 = correction
    return np.concatenate([R0, R], axis=2), np.concatenate([f0, ones], axis=0)


def merge_maxima(maxima: list) -> tuple[Any, dict[str, np.ndarray]]:
    """Point-by-point envelope of the maxima of several combinations (the dynamic field with each
    curling case): the largest maximum, the smallest minimum at every point, with the time and face of
    the combination that gives it.

    Parameters
    ----------
    maxima : list of slabtrack.stress.superposition.Maxima
        One per combination, on the same points.

    Returns
    -------
    (Maxima, dict)
        The envelope (cost counters summed) and, per quantity ("Mxx", "Myy", "sigma1"), the index of the
        combination that gives the maximum at each point (n_pts,)."""
    from dataclasses import replace

    first = maxima[0]
    picks = {}
    changes: dict[str, Any] = {}
    for q in ("Mxx", "Myy", "sigma1"):
        stack = np.stack([getattr(m, f"max_{q}") for m in maxima])
        k = np.argmax(stack, axis=0)
        picks[q] = k
        pts = np.arange(k.size)
        changes[f"max_{q}"] = stack[k, pts]
        changes[f"t_max_{q}"] = np.stack([getattr(m, f"t_max_{q}") for m in maxima])[k, pts]
        if q == "sigma1":
            changes["face_sigma1"] = np.stack([m.face_sigma1 for m in maxima])[k, pts]
        else:
            changes[f"min_{q}"] = np.min(np.stack([getattr(m, f"min_{q}") for m in maxima]), axis=0)
    for name in ("n_steps", "flops", "n_coarse_steps", "n_exact_steps", "n_window_steps"):
        changes[name] = sum(getattr(m, name) for m in maxima)
    return replace(first, **changes), picks
