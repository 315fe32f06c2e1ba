"""Coupled vehicle–track simulation in the time domain (paper §3, Eqs. 7–8; docs/dynamics.md, Model).

Two integrators of the same problem (z positive downward, F_j = C_H ⟨δ_j⟩^{3/2},
δ_j = w_wheel,j − w_rail(x_j) − r_j, r > 0 a dip):

* :func:`simulate_modal` — the production path: the track in complex modal coordinates
  (``ModalBasis``), the equivalent moving-Hertz-force ODE of docs/dynamics.md, Model, with exact exponential
  integration of the modes, Newmark for the vehicle and Newton on the Hertz law every step
  (:mod:`slabtrack.dynamics.kernels`, compiled with numba).
* :func:`slabtrack.dynamics.newmark.simulate_newmark` — the reference: Newmark (β = ¼, γ = ½) on the full FE matrices
  K, C, M of a :class:`~slabtrack.fe.model.TrackModel` with the same contact treatment (docs/verification.md, The 2D regression case
  "full FE"); meant for small (2D) models.

The contact points are interpolated on their rail with the Rayleigh–Timoshenko shape functions
(``fe.elements.beam.rail_point_weights``); forces go back to the rail DOFs through the same N_wᵀ.
Both start from static equilibrium (docs/dynamics.md, Model: η_0 = −Λ⁻¹ G F_0, consistent with the retained modes).
The result is a :class:`Passage` (netCDF via :mod:`slabtrack.io.results`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from slabtrack.dynamics.irregularity import Irregularity
from slabtrack.dynamics.kernels import (
    HAVE_NUMBA,
    foh_coefficients,
    passage_loop_numba,
    passage_loop_numpy,
)
from slabtrack.dynamics.receivers import UNITS as RECEIVER_UNITS
from slabtrack.dynamics.receivers import Receivers
from slabtrack.dynamics.vehicle import VehicleModel
from slabtrack.dynamics.wheel_defects import WheelDefects
from slabtrack.errors import NumericalCheckError, SlabtrackInputError
from slabtrack.fe.elements.beam import rail_point_weights
from slabtrack.fe.model import RailLine, RailSection, resolve_rail_section
from slabtrack.io.results import provenance, summary_variables, write_netcdf
from slabtrack.modal.basis import ModalBasis

#: Newton tolerance on the Hertz deflection, m (δ_0 ≈ 9·10⁻⁵ m).
NEWTON_TOL = 1e-13
NEWTON_MAXIT = 50


@dataclass
class Passage:
    """Result of one vehicle passage.

    Time histories at every step: ``contact_force`` F_j (N, compression positive), ``contact_x``
    (m), ``rail_displacement`` w at the contact (m, downward), ``irregularity`` r (m, dip positive),
    ``vehicle_x`` (vehicle DOFs).  ``eta`` are the complex modal coordinates of the retained modes every
    ``eta_stride`` steps (times ``t_eta``), with ``lam`` and ``weight`` (q = Σ weight Re(φ η)) — what the
    stress recovery needs.  ``eval_mask`` marks the samples of the evaluation zone."""

    t: np.ndarray
    contact_force: np.ndarray
    contact_x: np.ndarray
    rail_displacement: np.ndarray
    irregularity: np.ndarray
    vehicle_x: np.ndarray
    eval_mask: np.ndarray
    static_wheel_load: float
    contact_names: tuple[str, ...]
    dof_names: tuple[str, ...]
    contact_rail: np.ndarray
    eta: np.ndarray | None = None
    t_eta: np.ndarray | None = None
    lam: np.ndarray | None = None
    weight: np.ndarray | None = None
    n_newton_failures: int = 0
    wall_time_s: float = 0.0
    inputs: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    receivers: Receivers | None = None
    wheel_path: np.ndarray | None = None  # (n_t, n_c) drop of the wheel centres over their defects, m
    defects: WheelDefects | None = None

    @property
    def n_modes(self) -> int:
        return 0 if self.lam is None else int(self.lam.size)

    def force_ratio(self) -> np.ndarray:
        """F / P_0 over the evaluation zone, pooled over the wheels (1-D)."""
        return self.contact_force[self.eval_mask] / self.static_wheel_load

    def summary(self) -> dict[str, float | int]:
        """max/min/std of F/P_0 over the evaluation zone, pooled over the wheels (docs/verification.md, The 2D regression case)."""
        fr = self.force_ratio()
        if fr.size == 0:
            raise NumericalCheckError("evaluation zone", "no samples in the evaluation zone")
        per_wheel = [float(np.max(self.contact_force[self.eval_mask[:, j], j], initial=0.0)) / self.static_wheel_load
                     for j in range(self.contact_force.shape[1])]
        return {
            "max_contact_force_ratio": float(fr.max()),
            "min_contact_force_ratio": float(fr.min()),
            "std_contact_force_ratio": float(fr.std()),
            "mean_contact_force_ratio": float(fr.mean()),
            "max_contact_force_ratio_per_wheel": per_wheel,
            "static_wheel_load_N": float(self.static_wheel_load),
            "n_modes": self.n_modes,
            "n_newton_failures": int(self.n_newton_failures),
            "wall_time_s": float(self.wall_time_s),
        }

    def to_dataset(self, modal_coordinates: bool = True) -> xr.Dataset:
        """xarray Dataset with CF attributes (``slabtrack.io.results.describe`` completes them on write);
        with ``modal_coordinates`` the complex η (as real and imaginary parts: netCDF has no complex
        type), the eigenvalues and a ``mode_frequency`` coordinate (Hz) — what a stress recovery from the
        file needs, and most of its size."""
        data = {
            "contact_force": (("time", "contact"), self.contact_force, {"units": "N", "sign": "compression positive"}),
            "contact_x": (("time", "contact"), self.contact_x, {"units": "m"}),
            "rail_displacement": (("time", "contact"), self.rail_displacement, {"units": "m", "sign": "downward positive"}),
            "irregularity": (("time", "contact"), self.irregularity, {"units": "m", "sign": "r > 0 is a dip"}),
            "vehicle_x": (("time", "vehicle_dof"), self.vehicle_x, {"units": "m", "note": "rotations in rad"}),
            "eval_mask": (("time", "contact"), self.eval_mask.astype(np.int8)),
            "contact_rail": (("contact",), np.asarray(self.contact_rail, dtype=np.int32)),
        }
        if self.wheel_path is not None:
            data["wheel_path"] = (("time", "contact"), self.wheel_path,
                                  {"units": "m", "sign": "drop of the wheel centre over its tread defects"})
        coords: dict[str, Any] = {"time": self.t, "contact": list(self.contact_names), "vehicle_dof": list(self.dof_names)}
        if self.eta is not None and modal_coordinates:
            coords["mode_frequency"] = (("mode",), self.lam.imag / (2 * np.pi))
            data["eta_real"] = (("time_eta", "mode"), self.eta.real)
            data["eta_imag"] = (("time_eta", "mode"), self.eta.imag)
            data["lam_real"] = (("mode",), self.lam.real)
            data["lam_imag"] = (("mode",), self.lam.imag)
            data["mode_weight"] = (("mode",), self.weight)
            coords["time_eta"] = self.t_eta
        if self.receivers is not None:
            rdata, rcoords = self.receivers.dataset_variables()
            data |= rdata
            coords |= rcoords
            coords.setdefault("time_eta", self.receivers.t)
        data |= summary_variables(self.summary(), {"max_contact_force_ratio_per_wheel": "contact"})
        irr = {k: self.inputs[k] for k in ("irregularity_scaling", "realised_sd_m", "evaluation")
               if self.inputs.get(k) is not None}
        attrs = provenance(self.inputs, self.seed, static_wheel_load_N=float(self.static_wheel_load), **irr,
                           summary=self.summary(), n_newton_failures=int(self.n_newton_failures),
                           modal_equations="deta/dt = lam eta + phi^T f; q = sum weight Re(phi eta)")
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save(self, path, modal_coordinates: bool = False) -> Any:
        """Write the netCDF file atomically (``slabtrack.io.results.write_netcdf``); the modal
        coordinates only with ``modal_coordinates`` (``output.save_modal_coordinates``)."""
        return write_netcdf(self.to_dataset(modal_coordinates), path)

    def plot(self, path=None, *, ax=None) -> Any:
        """Contact forces F/P_0 against the contact position (evaluation zone shaded) and, if any, one
        panel per receiver quantity against time (``[[output.receivers]]``).

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there (PNG); None: only return it.
        ax : matplotlib.axes.Axes, optional
            Draw the contact forces into this axes (e.g. ``plt.subplots()[1]`` in a notebook); the
            receiver panels are then left out.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn (``ax.figure`` when ``ax`` is given); the backend is never switched.
        """
        from slabtrack.io.figures import save_png, subplots

        rc = self.receivers
        quantities = [] if rc is None or ax is not None else list(rc.values)
        n = 1 + len(quantities)
        if ax is None:
            fig, axes = subplots(n, 1, figsize=(7.0, 2.4 * n), squeeze=False)
            ax = axes[0, 0]
        else:
            fig, axes = ax.figure, np.array([[ax]])
        for j, name in enumerate(self.contact_names):
            ax.plot(self.contact_x[:, j], self.contact_force[:, j] / self.static_wheel_load, lw=0.7, label=f"wheel {name}")
        ev = self.contact_x[self.eval_mask]
        if ev.size:
            ax.axvspan(ev.min(), ev.max(), color="0.9", zorder=0, label="evaluation")
        ax.set_xlabel("contact position x [m]")
        ax.set_ylabel("F / P$_0$ [-]")
        ax.legend(fontsize=7)
        for ax, q in zip(axes[1:, 0], quantities, strict=True):
            unit, long = RECEIVER_UNITS[q]
            scale, unit = (1e3, "mm") if unit == "m" else (1e-3, "kN·m/m") if unit == "N*m/m" else (1.0, unit)
            for k, name in enumerate(rc.names):
                if not np.all(np.isnan(rc.values[q][:, k])):
                    ax.plot(rc.t, rc.values[q][:, k] * scale, lw=0.7, label=name)
            ax.set_ylabel(f"{long} [{unit.replace('m/s2', 'm/s²')}]")
            ax.set_xlabel("time [s]")
            ax.legend(fontsize=7)
        if path is not None:
            save_png(fig, path, dpi=120)
        return fig


# ---------------------------------------------------------------------------------------------------
# geometry


@dataclass(frozen=True)
class RunGeometry:
    """Bogie centre at ``x_start`` at t = 0, moving at ``speed`` (m/s) for ``duration`` s, step ``h``.
    Samples count when t ≥ ``t_eval_min`` and the contact lies in ``eval_zone`` (None: everywhere)."""

    speed: float
    x_start: float
    duration: float
    time_step: float
    eval_zone: tuple[float, float] | None = None
    t_eval_min: float = 0.0
    eta_stride: int = 10

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.time_step))

    def validate(self) -> None:
        if not self.speed > 0:
            raise SlabtrackInputError("speed", f"must be > 0, got {self.speed}")
        if not self.time_step > 0:
            raise SlabtrackInputError("simulation.time_step", f"must be > 0, got {self.time_step}")
        if not self.duration > self.time_step:
            raise SlabtrackInputError("duration", "must exceed one time step")
        if self.eta_stride < 1:
            raise SlabtrackInputError("simulation.eta_stride", "must be ≥ 1")


def contact_rails(vehicle: VehicleModel, rail_y: list[float]) -> np.ndarray:
    """Rail index of each contact: a one-rail model takes all; otherwise left (s = +1) is the rail with
    the larger y [assumption: y positive to the left]."""
    if len(rail_y) == 1:
        return np.zeros(vehicle.n_contacts, dtype=np.int64)
    order = np.argsort(rail_y)
    left, right = int(order[-1]), int(order[0])
    side = vehicle.contact_rail_side
    if np.any(side == 0):
        raise SlabtrackInputError("vehicle", "a one-rail vehicle cannot run on a two-rail track")
    return np.where(side > 0, left, right).astype(np.int64)


def contact_positions(vehicle: VehicleModel, geo: RunGeometry) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(geo.n_steps + 1) * geo.time_step
    x = geo.x_start + geo.speed * t[:, None] + vehicle.contact_offset[None, :]
    return t, x


def check_on_rail(x: np.ndarray, rail_x: np.ndarray) -> None:
    if x.min() < rail_x[0] or x.max() > rail_x[-1]:
        raise SlabtrackInputError(
            "simulation", f"the wheels leave the rail ({x.min():.2f}–{x.max():.2f} m outside {rail_x[0]:.2f}–{rail_x[-1]:.2f} m)"
        )


def irregularity_at(irr: Irregularity, rails: np.ndarray, x: np.ndarray, dx: float = 0.005) -> np.ndarray:
    """r at the contact positions.  Long runs with many components evaluate the sum of cosines on a
    grid of ``dx`` and interpolate with a cubic spline (≥ 200 points per 1 m wavelength: relative
    error ~ (Ω dx)⁴/384 < 10⁻⁸), because the direct sum costs n_steps × n_contacts × N cosines."""
    from scipy.interpolate import CubicSpline

    r = np.empty_like(x)
    for rail in np.unique(rails):
        cols = np.flatnonzero(rails == rail)
        prof = irr.rails[int(rail)]
        xs = x[:, cols]
        if xs.size * prof.n_terms <= 2e6:
            r[:, cols] = prof(xs)
            continue
        x0 = xs.min() - 2 * dx
        n = int((xs.max() + 3 * dx - x0) / dx) + 1
        grid = x0 + np.arange(n) * dx
        r[:, cols] = CubicSpline(grid, prof.sample_uniform(x0, dx, n))(xs)
    return r


def evaluation_mask(t: np.ndarray, x: np.ndarray, geo: RunGeometry) -> np.ndarray:
    mask = np.broadcast_to((t >= geo.t_eval_min - 1e-12)[:, None], x.shape).copy()
    if geo.eval_zone is not None:
        mask &= (x >= geo.eval_zone[0]) & (x <= geo.eval_zone[1])
    return mask


# ---------------------------------------------------------------------------------------------------
# static equilibrium


def static_equilibrium(
    vehicle: VehicleModel, flexibility: np.ndarray, r0: np.ndarray, tol: float = 1e-10
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vehicle on the track at rest: K x + Hᵀ F = f_ext, F = C_H⟨H x − R F − r_0⟩^{3/2}, where R is the
    static track flexibility at the contacts.  Newton on (x, δ).  Returns (x, F, δ)."""
    nv, nc = vehicle.n_dofs, vehicle.n_contacts
    ch = vehicle.hertz_constant
    P0 = vehicle.static_wheel_load
    F = np.full(nc, P0)
    delta = (F / ch) ** (2 / 3)
    # initial x from the wheel-point positions (least squares), then Newton on the full system
    x = np.linalg.lstsq(np.vstack([vehicle.H, vehicle.K]),
                        np.concatenate([delta + flexibility @ F + r0, vehicle.f_ext - vehicle.H.T @ F]), rcond=None)[0]
    for _ in range(50):
        dp = np.maximum(delta, 0.0)
        F = ch * dp**1.5
        D = np.diag(1.5 * ch * np.sqrt(dp))
        res = np.concatenate([vehicle.K @ x + vehicle.H.T @ F - vehicle.f_ext,
                              delta - (vehicle.H @ x - flexibility @ F - r0)])
        J = np.block([[vehicle.K, vehicle.H.T @ D], [-vehicle.H, np.eye(nc) + flexibility @ D]])
        step = np.linalg.solve(J, -res)
        x += step[:nv]
        delta += step[nv:]
        if np.max(np.abs(step[nv:])) < tol * 1e-3 and np.max(np.abs(res[:nv])) < tol * P0:
            break
    else:
        raise NumericalCheckError("static equilibrium", "Newton did not converge")
    dp = np.maximum(delta, 0.0)
    return x, ch * dp**1.5, delta


def _G_at(shapes: np.ndarray, rails: np.ndarray, i0: np.ndarray, N: np.ndarray) -> np.ndarray:
    """G (n_c, n_modes): N_w(ξ_j) · φ at the two nodes of the element under each contact."""
    sh0 = shapes[rails, i0]
    sh1 = shapes[rails, i0 + 1]
    return (N[:, 0, None] * sh0[:, 0] + N[:, 1, None] * sh0[:, 1]
            + N[:, 2, None] * sh1[:, 0] + N[:, 3, None] * sh1[:, 1])


def _residual_at_contacts(basis: ModalBasis, rails_dofs, rails: np.ndarray, enode: np.ndarray,
                          Nw: np.ndarray) -> np.ndarray:
    """R_jk(t) = N_j R_res N_kᵀ: the residual flexibility of the truncated modes between the contacts."""
    if basis.residual_flexibility is None or basis.residual_dofs is None:
        raise SlabtrackInputError("modal.static_correction", "the modal basis has no residual flexibility")
    if rails_dofs is None:
        raise SlabtrackInputError("rails_dofs", "the static correction needs the rail DOF maps (TrackModel.rails)")
    pos = -np.ones(int(max(basis.residual_dofs.max(), max(int(np.max(r.w_dofs)) for r in rails_dofs))) + 2, dtype=np.int64)
    pos[basis.residual_dofs] = np.arange(basis.residual_dofs.size)
    ns, nc = enode.shape
    idx = np.empty((ns, nc, 4), dtype=np.int64)
    for j in range(nc):
        rl = rails_dofs[int(rails[j])]
        e = enode[:, j]
        d = np.stack([rl.w_dofs[e], rl.theta_dofs[e], rl.w_dofs[e + 1], rl.theta_dofs[e + 1]], axis=1)
        idx[:, j] = np.where(d >= 0, pos[np.maximum(d, 0)], -1)
    N = np.where(idx >= 0, Nw, 0.0)
    R = basis.residual_flexibility
    Rg = R[np.maximum(idx, 0)[:, :, :, None, None], np.maximum(idx, 0)[:, None, None, :, :]]  # (ns, nc, 4, nc, 4)
    return np.einsum("sja,sjakb,skb->sjk", N, Rg, N)


def vehicle_newmark_inverse(vehicle: VehicleModel, h: float) -> np.ndarray:
    Keff = vehicle.K + (2.0 / h) * vehicle.C + (4.0 / h**2) * vehicle.M
    return np.linalg.inv(Keff)


# ---------------------------------------------------------------------------------------------------
# modal simulation


def simulate_modal(
    basis: ModalBasis,
    vehicle: VehicleModel,
    irregularity: Irregularity,
    geo: RunGeometry,
    *,
    rail_section: RailSection | None = None,
    rail_EI: float | None = None,
    rail_kappa_GA: float | None = None,
    rail_y: list[float] | None = None,
    backend: str = "numba",
    progress: Callable[[int], None] | None = None,
    n_chunks: int = 20,
    inputs: dict | None = None,
    seed: int | None = None,
    static_correction: bool = False,
    rails_dofs: tuple[RailLine, ...] | None = None,
    defects: WheelDefects | None = None,
) -> Passage:
    """Vehicle passage over the modal track (docs/dynamics.md, Model), see the module docstring.

    ``defects``: wheel tread defects; the contact then sees r + p, p the drop of the wheel centre
    (:mod:`slabtrack.dynamics.wheel_defects`, docs/dynamics.md "Wheel defects").

    ``static_correction``: add the quasi-static flexibility of the truncated modes at the contacts
    (``run_passage`` passes ``modal.static_correction``, on by default, docs/dynamics.md, Modal truncation;
    here False, the retained modes only, for the low-level checks), from ``basis.residual_flexibility`` at
    ``basis.residual_dofs``; ``rails_dofs`` (the ``TrackModel.rails``) maps rail nodes to those DOFs.

    ``rail_section`` (EI, κGA) gives Φ of the rail elements for the contact interpolation; None: the
    section the basis recorded from its model (``basis.meta``, from ``TrackModel.rail_section``).
    ``rail_EI``, ``rail_kappa_GA`` are deprecated (pass ``rail_section``);
    ``rail_y`` the lateral rail positions (to map left/right wheels; default: one rail per shape set).
    ``backend``: "numba" (compiled) or "numpy" (vectorised fallback).  ``progress(n)`` is called
    after each of ``n_chunks`` chunks."""
    geo.validate()
    t0 = time.perf_counter()
    h = geo.time_step
    shapes = np.ascontiguousarray(basis.rail_shapes, dtype=np.complex128)
    n_rails = shapes.shape[0]
    if rail_y is None:
        rail_y = [0.0] if n_rails == 1 else list(np.linspace(-1.0, 1.0, n_rails))
    rails = contact_rails(vehicle, rail_y)
    t, x = contact_positions(vehicle, geo)
    check_on_rail(x, basis.rail_x)
    recorded = RailSection(basis.meta["rail_EI"], basis.meta["rail_kappa_GA"]) if basis.meta.get("rail_EI") else None
    rs = resolve_rail_section(rail_section, rail_EI, rail_kappa_GA, recorded)
    nodes, Nw = rail_point_weights(basis.rail_x, x, rs.EI, rs.kappa_GA)
    enode = np.ascontiguousarray(nodes[..., 0], dtype=np.int64)
    Nw = np.ascontiguousarray(Nw)
    r = irregularity_at(irregularity, rails, x)
    path = None if defects is None else defects.path(x)
    rc = r if path is None else r + path  # the drop of the centre acts like a dip of the rail

    lam = np.asarray(basis.lam, dtype=np.complex128)
    wgt = np.asarray(basis.weight, dtype=float)
    E, a1, a2 = foh_coefficients(lam, h)
    # static equilibrium with the truncated static flexibility at t = 0
    G0 = _G_at(shapes, rails, enode[0], Nw[0])
    Rres = np.zeros((enode.shape[0], vehicle.n_contacts, vehicle.n_contacts))
    if static_correction:
        Rres = _residual_at_contacts(basis, rails_dofs, rails, enode, Nw)
    flex = ((G0 * (wgt / -lam)) @ G0.T).real + Rres[0]
    x0, F0, _ = static_equilibrium(vehicle, flex, rc[0])
    eta0 = -(F0 @ G0) / lam
    Keff_inv = vehicle_newmark_inverse(vehicle, h)
    loop = passage_loop_numba if (backend == "numba" and HAVE_NUMBA) else passage_loop_numpy
    if backend not in ("numba", "numpy"):
        raise SlabtrackInputError("backend", f"unknown backend {backend!r}")

    ns = geo.n_steps
    stride = geo.eta_stride
    # chunks aligned with the η stride so that progress can be reported from the compiled loop
    per = max(stride, int(np.ceil(ns / max(n_chunks, 1) / stride)) * stride)
    F_all, w_all, xv_all, eta_all = [], [], [], []
    eta, v, acc, xv = eta0.astype(np.complex128), np.zeros(vehicle.n_dofs), None, x0
    acc = np.linalg.solve(vehicle.M, vehicle.f_ext - vehicle.H.T @ F0 - vehicle.K @ x0)
    n_fail = 0
    start = 0
    while start < ns:
        stop = min(ns, start + per)
        sl = slice(start, stop + 1)
        out = loop(E, a1, a2, wgt, shapes, enode[sl], Nw[sl], rails, np.ascontiguousarray(rc[sl]),
                   np.ascontiguousarray(Rres[sl]), Keff_inv,
                   vehicle.M, vehicle.C, vehicle.f_ext, vehicle.H, float(vehicle.hertz_constant), h,
                   eta, xv, v, acc, stride, NEWTON_TOL, NEWTON_MAXIT)
        Fc, _dc, wc, xc, etac, nf, eta, v, acc = out
        skip = 0 if start == 0 else 1
        F_all.append(Fc[skip:])
        w_all.append(wc[skip:])
        xv_all.append(xc[skip:])
        eta_all.append(etac[skip:])
        xv = xc[-1].copy()
        n_fail += int(nf)
        start = stop
        if progress is not None:
            progress(1)
    F = np.concatenate(F_all)
    eta_hist = np.concatenate(eta_all)
    t_eta = t[::stride][: eta_hist.shape[0]]
    passage = Passage(
        t=t, contact_force=F, contact_x=x, rail_displacement=np.concatenate(w_all), irregularity=r,
        vehicle_x=np.concatenate(xv_all), eval_mask=evaluation_mask(t, x, geo),
        static_wheel_load=vehicle.static_wheel_load, contact_names=vehicle.contact_names,
        dof_names=vehicle.dof_names, contact_rail=rails, eta=eta_hist, t_eta=t_eta, lam=lam, weight=wgt,
        n_newton_failures=n_fail, inputs=dict(inputs or {}), seed=seed, wheel_path=path, defects=defects,
    )
    passage.wall_time_s = time.perf_counter() - t0
    return passage
