"""The full-FE reference integrator of the coupled vehicle–track problem (docs/verification.md, The 2D
regression case "full FE"; docs/dynamics.md, Model).

:func:`simulate_newmark` integrates the full FE matrices K, C, M of a :class:`~slabtrack.fe.model.TrackModel`
with Newmark (β = ¼, γ = ½) and solves the Hertz law with Newton every step — the same contact treatment,
geometry and static start as the production path :func:`slabtrack.dynamics.interaction.simulate_modal`, so
the two can be compared run for run.  Meant for small (2D or rigid-base) models: it keeps K_eff⁻¹ on the rail
DOFs as a dense block.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.dynamics.interaction import (
    NEWTON_MAXIT,
    NEWTON_TOL,
    Passage,
    RunGeometry,
    check_on_rail,
    contact_positions,
    contact_rails,
    evaluation_mask,
    irregularity_at,
    static_equilibrium,
    vehicle_newmark_inverse,
)
from slabtrack.dynamics.irregularity import Irregularity
from slabtrack.dynamics.kernels import HAVE_NUMBA, contact_newton, contact_newton_np
from slabtrack.dynamics.vehicle import VehicleModel
from slabtrack.dynamics.wheel_defects import WheelDefects
from slabtrack.fe.elements.beam import rail_point_weights
from slabtrack.fe.model import RailSection, TrackModel, resolve_rail_section
from slabtrack.fe.model import rail_section as model_rail_section


def _contact_operator(model: TrackModel, rails: np.ndarray, nodes: np.ndarray, Nw: np.ndarray) -> sp.csr_matrix:
    """B (n_c × n_dofs): w at contact j = B_j q, through the RT shape functions of the rail element."""
    nc = rails.size
    rows, cols, vals = [], [], []
    for j in range(nc):
        rl = model.rails[int(rails[j])]
        i0, i1 = nodes[j]
        dofs = np.array([rl.w_dofs[i0], rl.theta_dofs[i0], rl.w_dofs[i1], rl.theta_dofs[i1]])
        keep = dofs >= 0
        rows += [j] * int(keep.sum())
        cols += list(dofs[keep])
        vals += list(Nw[j][keep])
    return sp.csr_matrix((vals, (rows, cols)), shape=(nc, model.n_dofs))


class _BRows:
    """The contact operator B (w at contact j = B_j q) as gathered indices and weights."""

    def __init__(self, N: np.ndarray, idx: np.ndarray):
        self.N, self.idx = N, idx

    def __matmul__(self, v: np.ndarray) -> np.ndarray:
        return np.einsum("ja,ja...->j...", self.N, v[self.idx])


def simulate_newmark(
    model: TrackModel,
    vehicle: VehicleModel,
    irregularity: Irregularity,
    geo: RunGeometry,
    *,
    rail_section: RailSection | None = None,
    rail_EI: float | None = None,
    rail_kappa_GA: float | None = None,
    inputs: dict | None = None,
    seed: int | None = None,
    defects: WheelDefects | None = None,
) -> Passage:
    """Direct Newmark (β = ¼, γ = ½) integration of the full FE track plus vehicle, Newton on Hertz each
    step (the reference of the 2D regression case in docs/verification.md).  The effective track matrix is factorised once; its inverse on the
    rail DOFs is precomputed, so each step costs one sparse solve.  The rail section is the model's
    (``TrackModel.rail_section``) unless ``rail_section`` is given; ``rail_EI``/``rail_kappa_GA`` are
    deprecated."""
    geo.validate()
    t0 = time.perf_counter()
    h = geo.time_step
    rails = contact_rails(vehicle, [rl.y for rl in model.rails])
    rail_x = model.rails[0].x
    t, x = contact_positions(vehicle, geo)
    check_on_rail(x, rail_x)
    rs = resolve_rail_section(rail_section, rail_EI, rail_kappa_GA, model_rail_section(model))
    nodes, Nw = rail_point_weights(rail_x, x, rs.EI, rs.kappa_GA)
    r = irregularity_at(irregularity, rails, x)
    path = None if defects is None else defects.path(x)  # wheel-centre path over tread defects
    rc = r if path is None else r + path  # the drop of the centre acts like a dip of the rail
    K, C, M = (sp.csc_matrix(a) for a in (model.K, model.C, model.M))
    c4, c2 = 4.0 / h**2, 2.0 / h
    lu = sla.splu((K + c2 * C + c4 * M).tocsc())
    lu_static = sla.splu(K)
    rail_dofs = np.unique(np.concatenate([np.concatenate([rl.w_dofs, rl.theta_dofs]) for rl in model.rails]))
    rail_dofs = rail_dofs[rail_dofs >= 0]
    P = sp.csc_matrix((np.ones(rail_dofs.size), (rail_dofs, np.arange(rail_dofs.size))), shape=(model.n_dofs, rail_dofs.size))
    Z = lu.solve(P.toarray())  # Keff⁻¹ on the rail DOFs (dense, n_dofs × n_rail_dofs)
    col_of = -np.ones(model.n_dofs, dtype=np.int64)
    col_of[rail_dofs] = np.arange(rail_dofs.size)

    B0 = _contact_operator(model, rails, nodes[0], Nw[0])
    flex = (B0 @ lu_static.solve(B0.T.toarray()))
    xv, F, delta = static_equilibrium(vehicle, flex, rc[0])
    q = lu_static.solve(B0.T @ F)
    vq = np.zeros_like(q)
    aq = np.zeros_like(q)
    Keff_inv = vehicle_newmark_inverse(vehicle, h)
    KiHT = Keff_inv @ vehicle.H.T
    Av = vehicle.H @ KiHT
    vv = np.zeros(vehicle.n_dofs)
    av = np.linalg.solve(vehicle.M, vehicle.f_ext - vehicle.H.T @ F - vehicle.K @ xv)
    ns, nc = geo.n_steps, vehicle.n_contacts
    F_out = np.empty((ns + 1, nc))
    w_out = np.empty((ns + 1, nc))
    x_out = np.empty((ns + 1, vehicle.n_dofs))
    F_out[0], w_out[0], x_out[0] = F, B0 @ q, xv
    ch = vehicle.hertz_constant
    n_fail = 0
    newton = contact_newton if HAVE_NUMBA else contact_newton_np

    def predictor(q, vq, aq):
        return lu.solve(M @ (c4 * q + 2 * c2 * vq + aq) + C @ (c2 * q + vq))

    # per step: the 4 rail DOFs under each contact and their N_w weights (0 where eliminated)
    idx = np.empty(nodes.shape[:2] + (4,), dtype=np.int64)
    for j in range(nc):
        rl = model.rails[int(rails[j])]
        e0, e1 = nodes[:, j, 0], nodes[:, j, 1]
        idx[:, j] = np.stack([rl.w_dofs[e0], rl.theta_dofs[e0], rl.w_dofs[e1], rl.theta_dofs[e1]], axis=1)
    Nz = np.where(idx >= 0, Nw, 0.0)
    zcol = np.where(idx >= 0, col_of[np.maximum(idx, 0)], 0)
    idx = np.maximum(idx, 0)
    for n in range(ns):
        N1, i1 = Nz[n + 1], idx[n + 1]
        Zc = np.einsum("dja,ja->dj", Z[:, zcol[n + 1]], N1)  # (n_dofs, nc): Keff⁻¹ Bᵀ
        B = _BRows(N1, i1)
        qs = predictor(q, vq, aq)
        At = B @ Zc
        xs = Keff_inv @ (vehicle.f_ext + vehicle.M @ (c4 * xv + 2 * c2 * vv + av) + vehicle.C @ (c2 * xv + vv))
        d = vehicle.H @ xs - B @ qs - rc[n + 1]
        delta, F, its = newton(d, Av + At, ch, delta, NEWTON_TOL, NEWTON_MAXIT)
        n_fail += its > NEWTON_MAXIT
        qn = qs + Zc @ F
        an = c4 * (qn - q) - 2 * c2 * vq - aq
        vq = vq + 0.5 * h * (aq + an)
        aq, q = an, qn
        xn = xs - KiHT @ F
        anv = c4 * (xn - xv) - 2 * c2 * vv - av
        vv = vv + 0.5 * h * (av + anv)
        av, xv = anv, xn
        F_out[n + 1], w_out[n + 1], x_out[n + 1] = F, B @ q, xv
    passage = Passage(
        t=t, contact_force=F_out, contact_x=x, rail_displacement=w_out, irregularity=r, vehicle_x=x_out,
        eval_mask=evaluation_mask(t, x, geo), static_wheel_load=vehicle.static_wheel_load,
        contact_names=vehicle.contact_names, dof_names=vehicle.dof_names, contact_rail=rails,
        n_newton_failures=int(n_fail), inputs=dict(inputs or {}), seed=seed, wheel_path=path, defects=defects,
    )
    passage.wall_time_s = time.perf_counter() - t0
    return passage
