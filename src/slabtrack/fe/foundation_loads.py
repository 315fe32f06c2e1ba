"""Static states of the track on its foundation (docs/fe_model.md, Settlement): the differential
settlement of the ground as a load, the foundation pressure, the settled rail, and the one
factorisation of K the static load cases share.

Settlement u_s(x, y) (m, downward positive, like w): the bed springs join the roadbed to the settled
ground, so their force is k_f (w − u_s) per area, and the imposed ground motion is the load
f_s = ∫ k_f u_s N_wᵀ dA on the roadbed (shell zone: the 3 × 3 Gauss rule of the bed; beam zones:
∫∫ k_f u_s (N_w + y N_φ)ᵀ dy dx with the section rule of ``fe.foundation``; 2D half track: the
section average).  K q = f_s is the settled state: on a uniform bed a long sine of wavelength λ
gives w = u₀ k/(k + EI(2π/λ)⁴) sin(2πx/λ) (tests/test_foundation_settlement.py).  The bed cannot
pull: the foundation pressure p = k_f (w − u_s) of a state is checked for tension
(:func:`foundation_pressure`).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.elements import frame, shell8
from slabtrack.fe.elements.beam import GAUSS6_W, GAUSS6_XI, rail_point_weights, rt_shape_w, shear_parameter
from slabtrack.fe.foundation import FoundationSupport, foundation_support, section_points
from slabtrack.fe.model import Track2DParts, TrackModel

_TOL = 1e-9
_FIELD = "track.foundation.settlement.file"

# one factorisation of K per model, shared by the load cases and the static correction
_FACTOR: list = []


def static_factorisation(model: TrackModel) -> Any:
    """A sparse LU of ``model.K`` (SuperLU, symmetric mode) with ``solve``, kept for the last model only
    (weakly: it goes with the model)."""
    if _FACTOR and _FACTOR[0]() is model.K:
        return _FACTOR[1]
    lu = sla.splu(sp.csc_matrix(model.K), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    _FACTOR[:] = [weakref.ref(model.K), lu]
    return lu


def _read_settlement(path: str, length: float, width: float, limit: float) -> Callable:
    p = Path(path)
    if not p.is_file():
        raise SlabtrackInputError(_FIELD, f"{p}: file not found")
    try:
        data = np.atleast_1d(np.genfromtxt(p, delimiter=",", names=True, dtype=float, encoding="utf-8"))
    except ValueError as exc:
        raise SlabtrackInputError(_FIELD, f"{p}: not a numeric CSV ({exc})") from None
    names = tuple(n.lower() for n in (data.dtype.names or ()))
    if names not in (("x_m", "settlement_m"), ("x_m", "y_m", "settlement_m")):
        raise SlabtrackInputError(_FIELD, f"{p}: columns must be x_m,settlement_m or x_m,y_m,settlement_m")
    cols = [np.asarray(data[n], dtype=float) for n in data.dtype.names]
    if any(~np.isfinite(c).all() for c in cols):
        raise SlabtrackInputError(_FIELD, f"{p}: NaN or missing values")
    u = cols[-1]
    if np.any(np.abs(u) > limit):
        raise SlabtrackInputError(_FIELD, f"{p}: |settlement| {np.abs(u).max()} m above the limit {limit} m")
    ux = np.unique(cols[0])
    if ux.size < 2 or ux[0] > _TOL or ux[-1] < length - _TOL:
        raise SlabtrackInputError(_FIELD, f"{p}: x must cover the model 0…{length} m")
    if len(cols) == 2:
        if ux.size != cols[0].size:
            raise SlabtrackInputError(_FIELD, f"{p}: repeated x values")
        order = np.argsort(cols[0])
        xs, us = cols[0][order], u[order]
        return lambda x, y: np.interp(x, xs, us)
    from scipy.interpolate import RegularGridInterpolator

    uy = np.unique(cols[1])
    if ux.size * uy.size != u.size or uy.size < 2:
        raise SlabtrackInputError(_FIELD, f"{p}: not a complete x × y grid (gaps or duplicates)")
    if uy[0] > -0.5 * width + _TOL or uy[-1] < 0.5 * width - _TOL:
        raise SlabtrackInputError(_FIELD, f"{p}: y must cover the roadbed {-0.5 * width}…{0.5 * width} m")
    grid = np.full((ux.size, uy.size), np.nan)
    grid[np.searchsorted(ux, cols[0]), np.searchsorted(uy, cols[1])] = u
    if np.isnan(grid).any():
        raise SlabtrackInputError(_FIELD, f"{p}: gaps in the grid")
    f = RegularGridInterpolator((ux, uy), grid)

    def interp(x, y):
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        pts = np.stack([np.clip(x, ux[0], ux[-1]).ravel(), np.clip(y, uy[0], uy[-1]).ravel()], axis=-1)
        return f(pts).reshape(x.shape)

    return interp


def settlement_function(settlement, length: float, width: float) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """u_s(x, y) (m, downward positive) of a ``track.foundation.settlement`` section, checked."""
    from slabtrack.config.track import SETTLEMENT_LIMIT

    u0 = float(settlement.amplitude)
    if settlement.shape == "sine":
        k = 2 * np.pi / settlement.wavelength
        return lambda x, y: u0 * np.sin(k * (np.asarray(x, dtype=float) - settlement.x0)) + 0.0 * np.asarray(y)
    if settlement.shape == "ramp":
        return lambda x, y: u0 * np.clip((np.asarray(x, dtype=float) - settlement.x0) / settlement.ramp_length,
                                         0.0, 1.0) + 0.0 * np.asarray(y)
    return _read_settlement(settlement.file, length, width, SETTLEMENT_LIMIT)


def _bed(config, length: float, width: float) -> FoundationSupport:
    f = config.track.foundation
    sup = foundation_support(f, length, width)
    return sup if sup is not None else FoundationSupport(float(f.stiffness), float(f.damping), (), ())


def _road_beam(model: TrackModel, config):
    """(element ids, node DOFs (n, 12), x0, L, section) of the roadbed beams of a 3D model."""
    parts = model.parts3d
    be = np.asarray(parts.beams.elements)
    road = np.flatnonzero(~np.asarray(parts.beams.is_panel))
    x = np.asarray(parts.beams.nodes)[:, 0]
    L = x[be[road, 1]] - x[be[road, 0]]
    rb = model.inputs["roadbed"]
    sec = frame.rect_section(config.design.w2, rb["t"], rb["E"], rb["nu"], rb["rho"])
    dofs = np.asarray(parts.beams.node_dofs)[be[road]].reshape(-1, 12)
    return dofs, x[be[road, 0]], L, sec


def _gauss_fields(model: TrackModel, config, q_full: np.ndarray | None = None):
    """Points of the bed with their weights (m²), k_f, u_s and (given q_full) the deflection w there,
    plus the element-load pieces the settlement assembles: yields per zone (pts_x, pts_y, weight, k, u_s,
    w or None, scatter) where scatter(values (…)) → (dofs, element loads)."""
    length, width = model.parts3d.layout.length, config.design.w2
    sup = _bed(config, length, width)
    st = config.track.foundation.settlement
    u_s = settlement_function(st, length, width) if st is not None else (lambda x, y: 0.0 * np.asarray(x))
    parts = model.parts3d
    sh = parts.shell
    if sh is not None:
        el = np.arange(sh.n_panel_elements, np.asarray(sh.elements).shape[0])
        xy = np.asarray(sh.nodes)[np.asarray(sh.elements)[el]][..., :2]
        pts, N3, wdet = shell8.gauss3_points(xy)
        k, _ = sup.at(pts[..., 0], pts[..., 1])
        dofs = np.asarray(sh.element_dofs)[el][:, np.arange(8) * 5 + 2]
        w = None if q_full is None else np.einsum("pi,ei->ep", N3, q_full[dofs])
        yield pts[..., 0], pts[..., 1], wdet, k, u_s(pts[..., 0], pts[..., 1]), w, (dofs, N3, "shell")
    dofs, x0, L, sec = _road_beam(model, config)
    if L.size:
        y, wy = section_points(width)
        X = (x0[:, None] + L[:, None] * GAUSS6_XI[None, :])[..., None] + 0 * y  # (e, 6, ny)
        Y = np.broadcast_to(y, X.shape)
        k, _ = sup.at(X, Y)
        N = frame.frame_interpolation(GAUSS6_XI[:, None], L[None, :], sec)  # (6, e, 6, 12)
        Nw = np.moveaxis(N[..., 2, :], 0, 1)[:, :, None, :] + Y[..., None] * np.moveaxis(N[..., 3, :], 0, 1)[:, :, None, :]
        weight = (L[:, None] * GAUSS6_W[None, :])[..., None] * wy  # (e, 6, ny)
        w = None if q_full is None else np.einsum("egjc,ec->egj", Nw, q_full[dofs])
        yield X, Y, weight, k, u_s(X, Y), w, (dofs, Nw, "beam")


def settlement_load(model: TrackModel, config) -> np.ndarray:
    """f_s = ∫ k_f u_s N_wᵀ dA (N, reduced DOFs) of ``track.foundation.settlement`` (module doc); 3D or 2D."""
    if isinstance(model.parts, Track2DParts):
        return _settlement_load_2d(model, config)
    parts = model.parts3d
    f = np.zeros(parts.dofs.n_full_dofs)
    for _x, _y, wt, k, u, _w, (dofs, N, kind) in _gauss_fields(model, config):
        if kind == "shell":
            fe = np.einsum("ep,pi->ei", wt * k * u, N)
        else:
            fe = np.einsum("egj,egjc->ec", wt * k * u, N)
        np.add.at(f, dofs, fe)
    return np.asarray(model.T.T @ f).ravel()


def beam2d_settlement_load(model: TrackModel, beam: str, k_per_m: Callable, u_s: Callable) -> np.ndarray:
    """f_s = ∫ k(x) u_s(x) N_wᵀ dx on the beam ``beam`` of a 2D model (k per metre, N/m²; u_s in m),
    6-point Gauss per element; reduced DOFs."""
    parts = model.parts
    line = parts.beams[beam]
    x = np.asarray(parts.x)
    L = np.diff(x)
    xg = x[:-1, None] + L[:, None] * GAUSS6_XI[None, :]
    Nw = rt_shape_w(GAUSS6_XI[None, :], L[:, None], shear_parameter(L, line.EI, line.kappa_GA)[:, None])
    fe = np.einsum("eg,egi->ei", (L[:, None] * GAUSS6_W) * k_per_m(xg) * u_s(xg), Nw)
    en = np.asarray(line.element_nodes)
    full = np.stack([2 * en[:, 0], 2 * en[:, 0] + 1, 2 * en[:, 1], 2 * en[:, 1] + 1], axis=1)
    f = np.zeros(model.T.shape[0])
    np.add.at(f, full, fe)
    return np.asarray(model.T.T @ f).ravel()


def _settlement_load_2d(model: TrackModel, config) -> np.ndarray:
    d, f = config.design, config.track.foundation
    width = d.w1 if d.single_layer else d.w2
    length = float(np.asarray(model.parts.x)[-1])
    sup = _bed(config, length, width)
    u_s = settlement_function(f.settlement, length, width)
    y, wy = section_points(width)

    def ku(x):  # ∫ k u_s dy over the half section (the half-track model, section average)
        X = np.asarray(x)[..., None] + 0 * y
        k, _ = sup.at(X, np.broadcast_to(y, X.shape))
        return 0.5 * np.sum(k * u_s(X, np.broadcast_to(y, X.shape)) * wy, axis=-1)

    beam = "panel" if d.single_layer else "roadbed"
    return beam2d_settlement_load(model, beam, ku, lambda x: np.ones_like(x))


def foundation_pressure(model: TrackModel, config, q: np.ndarray, settled: bool = True) -> dict[str, Any]:
    """Minimum bed pressure p = k_f (w − u_s) (Pa, compression positive) of the state ``q`` of a 3D
    model over the supported points (k_f > 0), its location, and whether the bed would be in tension
    (p < 0: the linear model no longer holds there).  ``settled`` False: u_s = 0.

    With clamped ends the clamp, not the bed, carries the track next to it (w → 0 there, so p → 0 and
    may dip below): ``tension`` looks at the points at least one panel length from a clamped end;
    ``min_pressure_Pa`` is over all points, ``min_pressure_shell_zone_Pa`` over the shell zone."""
    q_full = np.asarray(model.T @ q).ravel()
    lay = model.parts3d.layout
    margin = lay.panel_length if config.track.layout.end_condition == "clamped" else -1.0
    best, shell_min, inner_min, scale = (np.inf, 0.0, 0.0), np.inf, np.inf, 0.0
    for x, y, _wt, k, u, w, (_, _, kind) in _gauss_fields(model, config, q_full):
        p = k * (w - (u if settled else 0.0))
        scale = max(scale, float(np.max(np.abs(p))), float(np.max(k * np.abs(w))))
        p = np.where(k > 0, p, np.inf)
        i = np.unravel_index(np.argmin(p), p.shape)
        if p[i] < best[0]:
            best = (float(p[i]), float(x[i]), float(y[i]))
        if kind == "shell":
            shell_min = float(p[i])
        inner = (x >= margin) & (x <= lay.length - margin)
        if inner.any():
            inner_min = min(inner_min, float(np.min(p[inner])))
    # tension beyond round-off of the pressures (a rigidly settled track has p = 0 to ~1e-12 relative)
    return {"min_pressure_Pa": best[0], "location_xy_m": [best[1], best[2]],
            "tension": bool(inner_min < -1e-9 * scale), "min_pressure_shell_zone_Pa": shell_min,
            "min_pressure_away_from_clamps_Pa": inner_min}


def rail_deflection(model: TrackModel, q: np.ndarray, rail: int, x: np.ndarray) -> np.ndarray:
    """Deflection (m, downward) of rail ``rail`` of the state ``q`` at points ``x``, interpolated with
    the rail's Rayleigh–Timoshenko shape functions."""
    rl = model.rails[rail]
    rs = model.rail_section
    nodes, N = rail_point_weights(rl.x, x, rs.EI, rs.kappa_GA)

    def val(d):
        return np.where(d >= 0, q[np.maximum(d, 0)], 0.0)

    ue = np.stack([val(rl.w_dofs[nodes[..., 0]]), val(rl.theta_dofs[nodes[..., 0]]),
                   val(rl.w_dofs[nodes[..., 1]]), val(rl.theta_dofs[nodes[..., 1]])], axis=-1)
    return np.einsum("...i,...i->...", N, ue)


def settlement_state(model: TrackModel, config) -> np.ndarray:
    """The settled state q (reduced, m and rad): K q = f_s, with the shared factorisation."""
    return static_factorisation(model).solve(settlement_load(model, config))

