"""Receivers: time histories at fixed points of the track (``[[output.receivers]]``; docs/dynamics.md,
Receivers).

Every recorded quantity at a receiver is a linear functional of the reduced displacement vector,
r(t) = c · q(t), with a sparse row c built from the element under the point:

* rail deflection — the Rayleigh–Timoshenko N_w of the rail element (``fe.elements.beam``), the same
  interpolation as the contact points;
* 3D panel / roadbed — the S8R shell element under (x, y): vertical displacement Σ N_i(ξ) w_i and the
  bending moments M_xx, M_yy from ``fe.elements.shell8.resultant_operator`` (the operator the stress
  recovery uses: 2 × 2 Gauss values, bilinear field, evaluated at the point's natural coordinates);
* 2D panel / roadbed beam — N_w for the displacement and M = EI dψ/dx from the RT rotation shape
  functions, divided by the beam's width (the 2D model is half the track, so this is the moment per
  unit width, comparable with the 3D M_xx averaged over the width).

Sign conventions: displacements downward positive; moments sagging positive (bottom face in tension).

From the passage's modal coordinates r(t) = Re(Σ_r weight_r (c·φ_r) η_r(t)).  With the static
correction of the truncated modes (``modal.static_correction``, as for the contact forces) the
residual quasi-static response is added: r_res(t) = ρ · f(t), ρ = (K⁻¹cᵀ)|_rail − Re(Σ_r weight_r
(c·φ_r) φ_r|_rail / (−λ_r)), with f(t) the rail nodal loads of the contact forces (one factorisation
of K and one solve per functional).  Rail velocity and acceleration are central differences of the
deflection history (second order; one-sided at the ends).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from slabtrack.config import SlabtrackConfig
from slabtrack.config.output import RECEIVER_QUANTITIES, receiver_name
from slabtrack.dynamics.loads import rail_load_matrix
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.elements import shell8
from slabtrack.fe.elements.beam import (
    locate_on_beam,
    rail_point_weights,
    rt_shape_psi,
    rt_shape_w,
    shear_parameter,
)
from slabtrack.fe.model import rail_section
from slabtrack.modal.basis import ModalBasis

#: Units and long names of the recorded quantities (netCDF attributes, plot labels).
UNITS = {
    "rail_displacement": ("m", "rail deflection"), "rail_velocity": ("m/s", "rail velocity"),
    "rail_acceleration": ("m/s2", "rail acceleration"),
    "panel_displacement": ("m", "panel deflection"), "panel_moment_x": ("N*m/m", "panel moment M_x"),
    "panel_moment_y": ("N*m/m", "panel moment M_y"),
    "roadbed_displacement": ("m", "roadbed deflection"), "roadbed_moment_x": ("N*m/m", "roadbed moment M_x"),
    "roadbed_moment_y": ("N*m/m", "roadbed moment M_y"),
}
#: A rail quantity's y may be this far from the rail it reads (m; farther is an error, not a silent pick).
RAIL_Y_TOLERANCE = 0.5
#: Quantities computed as a functional of q (the rail velocity and acceleration derive from the deflection).
_DIRECT = tuple(q for q in RECEIVER_QUANTITIES if q not in ("rail_velocity", "rail_acceleration"))


@dataclass
class Receivers:
    """Time histories at fixed points (every ``simulation.eta_stride`` steps).  ``values[q]`` is
    (n_t, n_receivers), NaN for a receiver that does not record ``q``."""

    names: tuple[str, ...]
    x: np.ndarray
    y: np.ndarray  # NaN: not given
    rail: np.ndarray
    t: np.ndarray
    values: dict[str, np.ndarray] = field(default_factory=dict)
    static_correction: bool = False

    @property
    def displacement(self) -> np.ndarray:
        """Rail deflection (n_t, n_receivers), m."""
        return self.values["rail_displacement"]

    def summary(self) -> dict[str, dict[str, float]]:
        """Per receiver the extreme values of what it records (max and min; JSON output of ``simulate``)."""
        out: dict[str, dict[str, float]] = {}
        for k, name in enumerate(self.names):
            row: dict[str, float] = {}
            for q, v in self.values.items():
                col = v[:, k]
                if np.all(np.isnan(col)):
                    continue
                row[f"max_{q}"] = float(np.nanmax(col))
                row[f"min_{q}"] = float(np.nanmin(col))
            out[name] = row
        return out

    def dataset_variables(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """(data variables, coordinates) for the passage's netCDF."""
        data: dict[str, Any] = {}
        for q, v in self.values.items():
            unit, long = UNITS[q]
            sign = "downward positive" if q.endswith("displacement") else (
                "sagging positive" if "moment" in q else "")
            data[f"receiver_{q}"] = (("time_eta", "receiver"), v, {"units": unit, "long_name": long, "sign": sign})
        data["receiver_x"] = (("receiver",), self.x, {"units": "m"})
        data["receiver_y"] = (("receiver",), self.y, {"units": "m"})
        data["receiver_rail"] = (("receiver",), self.rail.astype(np.int32))
        return data, {"receiver": list(self.names)}


@dataclass(frozen=True)
class Functional:
    """c · q of one receiver quantity: reduced ``dofs`` and their ``coef``."""

    receiver: int
    quantity: str
    dofs: np.ndarray
    coef: np.ndarray


def _field(i: int) -> str:
    return f"output.receivers.{i}"


def _rail_index(track, y: float | None) -> int:
    ys = np.array([rl.y for rl in track.rails])
    return 0 if y is None else int(np.argmin(np.abs(ys - y)))


def _rail_functional(track, i: int, x: float, rail: int, EI: float, kGA: float) -> tuple[np.ndarray, np.ndarray]:
    rl = track.rails[rail]
    if not rl.x[0] <= x <= rl.x[-1]:
        raise SlabtrackInputError(f"{_field(i)}.x", f"{x:g} m is outside the track ({rl.x[0]:g}–{rl.x[-1]:g} m)")
    nodes, N = rail_point_weights(rl.x, np.array([x]), EI, kGA)
    a, b = nodes[0]
    return np.array([rl.w_dofs[a], rl.theta_dofs[a], rl.w_dofs[b], rl.theta_dofs[b]]), N[0]


def _beam_functional(track, config: SlabtrackConfig, i: int, x: float, layer: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """2D: deflection (N_w) or moment per unit width (EI/b · dψ/dx) of beam ``layer`` at ``x``."""
    parts = track.parts
    beam = parts.beams.get(layer) if parts is not None and hasattr(parts, "beams") else None
    if beam is None:
        raise SlabtrackInputError(f"{_field(i)}.quantities", f"the track model has no {layer} (base = rigid?)")
    xs = np.asarray(parts.x)
    if not xs[0] <= x <= xs[-1]:
        raise SlabtrackInputError(f"{_field(i)}.x", f"{x:g} m is outside the track ({xs[0]:g}–{xs[-1]:g} m)")
    e, xi, L = locate_on_beam(xs, np.array([x]))
    e, xi, L = int(e[0]), float(xi[0]), float(L[0])
    en = beam.element_nodes[e]
    fmap = np.asarray(parts.full_dof_map)
    dofs = np.array([fmap[2 * en[0]], fmap[2 * en[0] + 1], fmap[2 * en[1]], fmap[2 * en[1] + 1]])
    Phi = shear_parameter(L, beam.EI, beam.kappa_GA)
    if kind == "displacement":
        return dofs, rt_shape_w(xi, L, Phi)
    # N_ψ is quadratic in ξ, so this central difference is its exact derivative
    h = 0.25
    dpsi = (rt_shape_psi(xi + h, L, Phi) - rt_shape_psi(xi - h, L, Phi)) / (2 * h * L)
    width = (config.design.w1 if layer == "panel" else config.design.w2) / 2  # the half-track beam
    # w downward and θ = dw/dx: ψ' > 0 is hogging; sagging positive as for the shells
    return dofs, -beam.EI * dpsi / width


def _shell_functional(track, i: int, x: float, y: float, layer: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """3D: vertical displacement or M_xx / M_yy of the shell element of ``layer`` under (x, y)."""
    shell = track.shell
    if shell is None:
        raise SlabtrackInputError(f"{_field(i)}.quantities", f"the track model has no {layer} shells (base = rigid?)")
    nodes = np.asarray(shell.nodes, dtype=float)
    sel = np.flatnonzero(np.asarray(shell.is_panel, dtype=bool) == (layer == "panel"))
    conn = np.asarray(shell.elements, dtype=np.int64)[sel]
    xy = nodes[conn][..., :2]
    lo, hi = xy.min(axis=1), xy.max(axis=1)
    tol = 1e-9
    inside = np.flatnonzero((lo[:, 0] - tol <= x) & (x <= hi[:, 0] + tol) & (lo[:, 1] - tol <= y) & (y <= hi[:, 1] + tol))
    if inside.size == 0:
        x0, x1 = lo[:, 0].min(), hi[:, 0].max()
        y0, y1 = lo[:, 1].min(), hi[:, 1].max()
        if not x0 - tol <= x <= x1 + tol:
            raise SlabtrackInputError(f"{_field(i)}.x", f"{x:g} m is outside the {layer} shells ({x0:g}–{x1:g} m: "
                                      "the shell zone)")
        raise SlabtrackInputError(f"{_field(i)}.y", f"{y:g} m is outside the {layer} ({y0:g}–{y1:g} m)")
    k = int(inside[0])
    e = int(sel[k])
    N = shell8.point_weights(xy[k], np.array([x, y]))  # (8,)
    if kind == "displacement":
        c = np.zeros(40)
        c[2::5] = N  # node-major (u, v, w, θx, θy)
    else:
        op = shell8.resultant_operator(xy[k][None], shell.thickness[e], shell.E[e], shell.nu[e], at="nodes")[0]
        comp = shell8.RESULTANTS.index("Mxx" if kind == "moment_x" else "Myy")
        c = N @ op[:, comp, :]  # (40,)
    edofs = np.asarray(shell.element_dofs, dtype=np.int64)[e]
    if track.T is None:
        return edofs, c
    row = sp.csr_matrix(c[None, :]) @ sp.csr_matrix(track.T)[edofs]
    row = row.tocsr()
    return row.indices.astype(np.int64), row.data


def receiver_functionals(track, config: SlabtrackConfig) -> list[Functional]:
    """The functionals of ``config.output.receivers`` on ``track`` (bad positions raise
    :class:`SlabtrackInputError` naming the receiver)."""
    rs = rail_section(track, config)
    EI, kGA = rs.EI, rs.kappa_GA
    is3d = track.shell is not None
    out: list[Functional] = []
    for i, r in enumerate(config.output.receivers):
        for q in r.quantities:
            if q not in _DIRECT:
                q = "rail_displacement"  # velocity, acceleration: from the deflection
            if any(f.receiver == i and f.quantity == q for f in out):
                continue
            if q == "rail_displacement":
                ys = np.array([rl.y for rl in track.rails])
                if r.y is not None and len(ys) > 1 and np.min(np.abs(ys - r.y)) > RAIL_Y_TOLERANCE:
                    raise SlabtrackInputError(f"{_field(i)}.y", f"{r.y:g} m is not on a rail (rails at "
                                              f"{', '.join(f'{v:g}' for v in ys)} m ± {RAIL_Y_TOLERANCE:g} m)")
                d, c = _rail_functional(track, i, r.x, _rail_index(track, r.y), EI, kGA)
            else:
                layer, kind = q.split("_", 1)
                if is3d:
                    d, c = _shell_functional(track, i, r.x, 0.0 if r.y is None else r.y, layer, kind)
                else:
                    if kind == "moment_y":
                        raise SlabtrackInputError(f"{_field(i)}.quantities", f"{q} needs the 3D model (the 2D "
                                                  "beams carry no transverse moment)")
                    d, c = _beam_functional(track, config, i, r.x, layer, kind)
            keep = d >= 0  # constrained DOFs carry nothing
            out.append(Functional(i, q, np.asarray(d[keep], dtype=np.int64), np.asarray(c[keep], dtype=float)))
    return out


def receiver_dofs(track, config: SlabtrackConfig) -> np.ndarray:
    """Reduced DOFs the receivers read (to keep in the modal basis, ``modal_basis(keep_dofs=…)``)."""
    fs = receiver_functionals(track, config)
    if not fs:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate([f.dofs for f in fs]))


def receiver_histories(track, config: SlabtrackConfig, basis: ModalBasis, passage, *, static_correction: bool | None = None) -> Receivers:
    """The receiver histories of ``config.output.receivers`` from the stored modal coordinates of
    ``passage`` (module docstring); ``static_correction`` defaults to ``config.modal.static_correction``."""
    from slabtrack.modal.solve import rail_dofs as all_rail_dofs

    recs = config.output.receivers
    if passage.eta is None or passage.t_eta is None:
        raise SlabtrackInputError("output.receivers", "the passage has no modal coordinates")
    sc = config.modal.static_correction if static_correction is None else bool(static_correction)
    fs = receiver_functionals(track, config)
    dofs = np.unique(np.concatenate([f.dofs for f in fs]))
    try:
        phi = basis.shapes_at(dofs)  # (n_d, n_modes)
    except ValueError:
        raise SlabtrackInputError("output.receivers", "the modal basis does not keep the receiver DOFs (build it "
                                  "with dynamics.passage.track_and_basis)") from None
    C = np.zeros((len(fs), dofs.size))
    for k, f in enumerate(fs):
        np.add.at(C[k], np.searchsorted(dofs, f.dofs), f.coef)
    Cphi = C @ phi  # (n_f, n_modes)
    hist = ((passage.eta * basis.weight) @ Cphi.T).real  # (n_t, n_f)
    if sc:
        from slabtrack.modal.real import ShiftFactor

        rd = all_rail_dofs(track)
        K = sp.csc_matrix(track.K)
        fac = ShiftFactor(K, sp.csc_matrix(K.shape), 0.0)
        B = np.zeros((track.n_dofs, len(fs)))
        B[dofs] = C.T
        Kc = fac.solve(B)[rd].T  # (n_f, n_rd): c K⁻¹ at the rail DOFs (K symmetric)
        fac.free()
        phr = basis.shapes_at(rd)
        rho = Kc - ((Cphi * (basis.weight / -basis.lam)) @ phr.T).real
        idx = np.clip(np.searchsorted(passage.t, passage.t_eta - 1e-12), 0, passage.t.size - 1)
        rsec = rail_section(track, config)
        hist = hist + (rho @ rail_load_matrix(track, passage, idx, rd, rsec.EI, rsec.kappa_GA)).T
    t = passage.t_eta
    n_t, n_r = t.size, len(recs)
    wanted = {q for r in recs for q in r.quantities}
    values = {q: np.full((n_t, n_r), np.nan) for q in RECEIVER_QUANTITIES if q in wanted}
    for k, f in enumerate(fs):
        r = recs[f.receiver]
        h = hist[:, k]
        if f.quantity in r.quantities:
            values[f.quantity][:, f.receiver] = h
        if f.quantity == "rail_displacement":
            v = np.gradient(h, t, edge_order=2) if t.size > 2 else np.zeros_like(h)
            if "rail_velocity" in r.quantities:
                values["rail_velocity"][:, f.receiver] = v
            if "rail_acceleration" in r.quantities:
                values["rail_acceleration"][:, f.receiver] = (np.gradient(v, t, edge_order=2) if t.size > 2
                                                              else np.zeros_like(h))
    names = tuple(receiver_name(r) for r in recs)
    return Receivers(names=names, x=np.array([r.x for r in recs], dtype=float),
                     y=np.array([np.nan if r.y is None else r.y for r in recs], dtype=float),
                     rail=np.array([_rail_index(track, r.y) for r in recs], dtype=np.int64), t=t,
                     values=values, static_correction=sc)
