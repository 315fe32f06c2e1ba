"""Time-varying stress resultants under the computed contact forces (docs/stress.md, Model).

Modal superposition (the production path).  With complex modes φ_r = Φ Z[:, r] and the passage's
modal coordinates η_r(t) (``q = Σ_r weight_r Re(φ_r η_r)``), the real-mode coordinates are
x(t) = Re(Z (weight ∘ η(t))) and the resultants at every output point are R(t) = S x(t), where S
(n_pts·6 × n_real) are the per-real-mode resultants stored by the modal-basis hook
(:meth:`slabtrack.stress.recovery.ShellRecovery.modal_extras`).  R is evaluated in BLAS blocks
of time steps and reduced on the fly to the maxima over time.

Static correction [assumption, option]: the truncated modes respond quasi-statically; their stress
is R_res f(t), where f(t) are the rail nodal loads of the contact forces (Rayleigh–Timoshenko N_w,
docs/modal.md, Rayleigh–Timoshenko rail element) and R_res = S_static − S_kept,static is the residual of unit loads at the rail DOFs near
the shell zone: S_static from one factorisation of K, S_kept,static = S Re(Z diag(−weight/λ) φ_railᵀ).

Direct reference (tests, small models): Newmark (β = ¼, γ = ½) on the full K, C, M driven by the
same rail nodal loads, started from the static solution (the passage starts from static
equilibrium, docs/dynamics.md, Model).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.caches import register
from slabtrack.dynamics.loads import rail_load_matrix
from slabtrack.errors import NumericalCheckError
from slabtrack.fe.foundation_loads import static_factorisation
from slabtrack.fe.model import TrackModel
from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.stream import take_rows
from slabtrack.stress.lowrank import MIN_ENTRIES, group_operators
from slabtrack.stress.recovery import N_COMP, ShellRecovery
from slabtrack.stress.refinement import Candidates, exact_pass, refine_group, refine_headline

EXTRAS_NAME = "stress_resultants"
#: Points per block when all rows of the (possibly memory-mapped) per-mode resultants are read.
ROW_BLOCK = 2048


def passage_samples(passage, stride: int = 1) -> np.ndarray:
    """Indices into ``passage.t`` of the saved modal samples used (every ``stride``-th)."""
    if passage.eta is None or passage.t_eta is None:
        raise NumericalCheckError("passage", "the passage holds no modal coordinates (eta)")
    idx = np.searchsorted(passage.t, passage.t_eta - 1e-12)
    idx = np.clip(idx, 0, passage.t.size - 1)
    return idx[::stride]


def modal_coordinates(basis: ModalBasis, eta: np.ndarray, dtype: Any = np.float64) -> np.ndarray:
    """Real-mode coordinates x = Re(Z (weight ∘ η)), (n_real, n_t), for η (n_t, n_modes): the transpose
    (a view) of the step-major array of :func:`step_coordinates`."""
    return step_coordinates(basis, eta, dtype).T


def step_coordinates(basis: ModalBasis, eta: np.ndarray, dtype: Any = np.float64) -> np.ndarray:
    """x(t)ᵀ step by step, (n_t, n_real) C-contiguous: a subset of steps is a gather of whole rows."""
    if basis.projection is None:
        raise NumericalCheckError("modal basis", "the basis keeps no projection Z")
    Z = basis.projection
    # η as interleaved (Re, Im) float64 columns: the columns of a block are one gather, no complex temporaries
    eta_ri = np.ascontiguousarray(eta, dtype=np.complex128).view(np.float64)  # (n_t, 2·n_modes)
    out = np.empty((eta.shape[0], Z.shape[0]), dtype=dtype)
    # Z of a parity-class basis is block diagonal (each class's complex modes combine only its real
    # modes): one product per block costs ≈ 1/4 of the whole.  x(t)ᵀ = Re(η w) Re(Z)ᵀ − Im(η w) Im(Z)ᵀ,
    # with the weights folded into Z.
    for r, c in _projection_blocks(Z):
        Zw = Z[np.ix_(r, c)] * basis.weight[c][None, :]
        A = np.empty((2 * c.size, r.size), dtype=dtype)
        A[0::2] = Zw.real.T
        A[1::2] = -Zw.imag.T
        B = eta_ri[:, np.stack([2 * c, 2 * c + 1], axis=1).ravel()].astype(dtype)
        out[:, r] = B @ A
    return out


#: (weak reference to Z, its blocks) of the last basis: the connected components cost ≈ 0.1 s per call.
_BLOCKS: list = []
register(_BLOCKS.clear)


def _projection_blocks(Z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(real rows, complex columns) of the connected blocks of the nonzero pattern of Z."""
    from scipy.sparse.csgraph import connected_components

    if _BLOCKS and _BLOCKS[0]() is Z:
        return _BLOCKS[1]
    nr, nc = Z.shape
    A = sp.csr_matrix(Z != 0)
    n_comp, lab = connected_components(sp.bmat([[None, A], [A.T, None]]), directed=False)
    if n_comp == 1:
        out = [(np.arange(nr), np.arange(nc))]
    else:
        labels = [(np.flatnonzero(lab[:nr] == k), np.flatnonzero(lab[nr:] == k)) for k in range(n_comp)]
        out = [(r, c) for r, c in labels if r.size and c.size]
    _BLOCKS[:] = [weakref.ref(Z), out]
    return out


def shell_zone_rail_dofs(model: TrackModel, margin: float) -> np.ndarray:
    """Reduced rail DOFs (w, θ) of the nodes within ``margin`` of the shell zone."""
    x0, x1 = model.layout.shell_x if model.layout is not None else (-np.inf, np.inf)
    out = []
    for rl in model.rails:
        sel = (rl.x >= x0 - margin) & (rl.x <= x1 + margin)
        out += [rl.w_dofs[sel], rl.theta_dofs[sel]]
    d = np.concatenate(out)
    return np.unique(d[d >= 0])


def static_correction_operator(
    model: TrackModel, recovery: ShellRecovery, basis: ModalBasis, rail_dofs: np.ndarray, *, block: int = 64
) -> np.ndarray:
    """Residual resultants of unit loads at ``rail_dofs``: (n_pts, 6, n_rd), S_static − S_kept,static."""
    S = basis.extras[EXTRAS_NAME]
    n_pts = S.shape[0]
    lu = static_factorisation(model)  # shared with the static load cases (stress.static_cases)
    out = np.empty((n_pts, N_COMP, rail_dofs.size))
    n = model.n_dofs
    for s in range(0, rail_dofs.size, block):
        cols = rail_dofs[s : s + block]
        B = np.zeros((n, cols.size))
        B[cols, np.arange(cols.size)] = 1.0
        out[:, :, s : s + block] = recovery.resultants(lu.solve(B))
    phi = basis.shapes_at(rail_dofs)  # (n_rd, n_modes)
    lam, w = basis.lam, basis.weight
    Xs = (basis.projection @ ((-w / lam)[:, None] * phi.T)).real  # (n_real, n_rd)
    for p0 in range(0, n_pts, ROW_BLOCK):  # row blocks: S may be memory-mapped (never read whole)
        rows = slice(p0, min(n_pts, p0 + ROW_BLOCK))
        Sb = take_rows(S, rows).astype(np.float64)
        out[rows] -= (Sb.reshape(-1, Sb.shape[2]) @ Xs).reshape(Sb.shape[0], N_COMP, -1)
    return out


@dataclass
class Maxima:
    """Maxima over time at every output point (SI; moments N·m/m, stresses Pa)."""

    max_Mxx: np.ndarray
    min_Mxx: np.ndarray
    max_Myy: np.ndarray
    min_Myy: np.ndarray
    max_sigma1: np.ndarray
    face_sigma1: np.ndarray  # 0 top, 1 bottom
    t_max_Mxx: np.ndarray
    t_max_Myy: np.ndarray
    t_max_sigma1: np.ndarray
    n_steps: int
    flops: float
    n_coarse_steps: int = 0  # point-group steps evaluated in the coarse pass ("refine")
    n_exact_steps: int = 0  # point-group steps evaluated exactly
    n_window_steps: int = 0  # point-group steps of the windows (what "brute" evaluates)

    @property
    def refine_fraction(self) -> float:
        """Share of the window steps evaluated exactly (1 for "brute")."""
        return float(self.n_exact_steps / self.n_window_steps) if self.n_window_steps else 1.0


#: The methods of :func:`superpose_maxima` (``stress.maxima_method``).
METHODS = ("refine", "brute", "headline")

#: Points per sub-block of the refinement (each evaluates its own candidate steps: the points of a
#: group peak at different times, so smaller blocks evaluate fewer steps; 16 points = 96 rows).
REFINE_POINTS = 16

#: Default x-extent (m) of the window groups of :func:`superpose_maxima` (one rail-seat spacing).
WINDOW_BIN = 0.65


def _groups(recovery: ShellRecovery, panel_length: float, x0: float, window_bin: float | None = None) -> np.ndarray:
    """Group id per point: the panel for panel points, x-bins of one panel length for the roadbed;
    with ``window_bin`` each of these is split further into x-bins of that length."""
    x = recovery.xyz[:, 0]
    rb = np.floor((x - x0) / panel_length + 1e-9).astype(np.int64)
    g = np.where(recovery.point_panel >= 0, recovery.point_panel, 10_000 + rb)
    if window_bin is not None:
        sb = np.floor((x - x0) / window_bin + 1e-9).astype(np.int64)
        g = np.unique(np.stack([g, sb], axis=1), axis=0, return_inverse=True)[1].ravel()
    return g


def superpose_maxima(
    recovery: ShellRecovery,
    basis: ModalBasis,
    passage,
    *,
    stride: int = 1,
    chunk: int = 512,
    dtype: Any = np.float32,
    window_margin: float | None = 3.0,
    window_bin: float | None = WINDOW_BIN,
    correction: tuple[np.ndarray, np.ndarray] | None = None,
    panel_length: float = 5.2,
    x0: float = 0.0,
    backend: str = "numba",
    method: str = "brute",
    coarse_stride: int = 4,
    refine_safety: float = 2.0,
    refine_points: int = 0,
    coarse_rank_tol: float = 0.0,
    progress: Callable[[int], None] | None = None,
) -> Maxima:
    """Maxima over the saved steps of M_xx, M_yy and σ_I (both faces) at every output point.

    ``correction``: (R_res (n_pts, 6, n_rd), f (n_rd, n_t)) of the static correction, appended to
    the modal operator as extra columns.

    Time window [assumption]: with ``window_margin`` (m) the points are evaluated in groups — the
    panel (roadbed: x-bins of one panel length), split into x-bins of ``window_bin`` m (None: whole
    panels) — and a group only at the steps when a contact lies within ``window_margin`` of the
    group's x-extent.  Every point is thus evaluated at least at every step with a wheel within
    ``window_margin`` of the point.  ``window_margin=None``: every point at every saved step (exact).

    ``backend``: "numba" (fused one-pass reduction, :func:`slabtrack.stress._kernels.reduce_block`)
    or "numpy" (the original vectorised reduction; reference and benchmark baseline).

    ``method``: "brute" evaluates every (windowed) saved step — the reference.  "refine" evaluates every
    ``coarse_stride``-th window step, then exactly only the coarse intervals whose upper estimate
    (``refine_safety`` × the parabolic excess of the coarse second difference) can hold a point's maximum;
    "headline" only those that can hold a point type's maximum (exact type maxima, coarse-sampled maps);
    ``refine_points``: points per sub-block (0: :data:`REFINE_POINTS`).  Both are maxima over a subset of
    the steps, never above the brute force (:mod:`slabtrack.stress.refinement`, where the estimate and its
    validity — coarse rate above 2·fmax — are stated; ``Maxima.refine_fraction``: the share of window steps
    evaluated exactly).

    ``coarse_rank_tol`` > 0 ("headline" without ``correction``, resultants of at least
    :data:`slabtrack.stress.lowrank.MIN_ENTRIES` entries): the coarse pass uses each group's low-rank
    operator (:mod:`slabtrack.stress.lowrank`: singular values above this fraction of the largest, and the
    bound of its error, by which the estimates widen and kept coarse samples are lowered).
    """
    from slabtrack.stress._kernels import HAVE_NUMBA

    if backend not in ("numba", "numpy"):
        raise ValueError(f"backend must be 'numba' or 'numpy', got {backend!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    S = basis.extras.get(EXTRAS_NAME)
    if S is None or S.shape[0] != recovery.n_points:
        raise NumericalCheckError("modal basis", "the basis holds no stress resultants for this recovery")
    fused = backend == "numba" and HAVE_NUMBA
    idx = passage_samples(passage, stride)
    eta = passage.eta[::stride]
    XT = step_coordinates(basis, eta, dtype)
    n_pts = recovery.n_points
    Sop = S.reshape(n_pts, N_COMP, -1)
    if correction is not None:
        R_res, f = correction
        Sop = np.concatenate([Sop.astype(dtype), R_res.astype(dtype)], axis=2)
        XT = np.concatenate([XT, f.T.astype(dtype)], axis=1)
    n_t = XT.shape[0]
    g = _groups(recovery, panel_length, x0, None if window_margin is None else window_bin)
    xc = passage.contact_x[idx]  # (n_t, n_c)
    # within a group by x: neighbouring points peak at nearby times (narrower refinement unions)
    order = np.lexsort((recovery.xyz[:, 0], g))
    groups = np.split(order, np.flatnonzero(np.diff(g[order])) + 1)
    use_rank = coarse_rank_tol > 0 and method == "headline" and correction is None and S.size >= MIN_ENTRIES
    ops = group_operators(S, groups, recovery.thickness, coarse_rank_tol) if use_rank else None
    out = {k: np.full(n_pts, -np.inf) for k in ("max_Mxx", "max_Myy", "max_sigma1")}
    out |= {k: np.full(n_pts, np.inf) for k in ("min_Mxx", "min_Myy")}
    face = np.zeros(n_pts, dtype=np.int8)
    targ = {k: np.zeros(n_pts, dtype=np.int64) for k in ("Mxx", "Myy", "sigma1")}
    n_cols = Sop.shape[2]
    t_all = np.arange(n_t)
    t_s = passage.t[idx]
    stored = S if correction is None else None  # operator rows read from the stored resultants
    tally = np.zeros(5)  # flops, steps, coarse steps, exact point-steps, window point-steps
    step_norms = None if ops is None else np.sqrt(np.einsum("ij,ij->i", XT, XT, dtype=np.float64))
    pending: list[Candidates] = []  # "headline": the sub-blocks' interval estimates, refined after the pass
    for k, rows in enumerate(groups):
        times = t_all if window_margin is None else t_all[_near(recovery.xyz[rows, 0], xc, window_margin)]
        if times.size == 0:
            continue
        t_inv = (1.0 / recovery.thickness[rows]).astype(dtype)
        t_inv2 = (6.0 / recovery.thickness[rows] ** 2).astype(dtype)
        kind = int(recovery.point_panel[rows[0]] < 0)
        coarse = method != "brute" and times.size > 2 * coarse_stride
        low_rank = ops.coarse_operator(k, t_inv, t_inv2, step_norms, dtype) if coarse and ops is not None else None
        Sg = None  # "headline" with a low-rank coarse pass reads the rows of its candidates only
        if low_rank is None or method != "headline":
            Sg = np.ascontiguousarray(_rows(Sop, rows, stored).reshape(rows.size * N_COMP, n_cols), dtype=dtype)
        if coarse:
            bp = refine_points if refine_points > 0 else REFINE_POINTS
            later = pending if method == "headline" else None
            tally += refine_group(Sg, XT, times, rows, t_inv, t_inv2, coarse_stride, refine_safety, bp, chunk,
                                  fused, out, targ, face, progress, later, kind, low_rank)
            continue
        fl = exact_pass(Sg, XT, times, rows, t_inv, t_inv2, chunk, fused, out, targ, face, progress)
        tally += (fl, times.size, 0, times.size * rows.size, times.size * rows.size)
        if method == "headline":  # an exactly evaluated group also sets its type's thresholds
            pending.append(Candidates.exact(rows, out, face, kind))
    if pending:
        fl, st, ex = refine_headline(pending, XT, chunk, fused, out, targ, face, progress,
                                     lambda r: _rows(Sop, r, stored))
        tally += (fl, st, 0, ex, 0)
    flops, steps, n_coarse, n_exact, n_window = float(tally[0]), *(int(v) for v in tally[1:])
    return Maxima(
        max_Mxx=out["max_Mxx"], min_Mxx=out["min_Mxx"], max_Myy=out["max_Myy"], min_Myy=out["min_Myy"],
        max_sigma1=out["max_sigma1"], face_sigma1=face, t_max_Mxx=t_s[targ["Mxx"]], t_max_Myy=t_s[targ["Myy"]],
        t_max_sigma1=t_s[targ["sigma1"]], n_steps=steps, flops=flops,
        n_coarse_steps=n_coarse, n_exact_steps=n_exact, n_window_steps=n_window,
    )


def _near(x: np.ndarray, xc: np.ndarray, margin: float) -> np.ndarray:
    """Steps (rows of the contact positions ``xc``) with a contact within ``margin`` of the x-extent of ``x``."""
    return np.any((xc >= x.min() - margin) & (xc <= x.max() + margin), axis=1)


def _rows(Sop: np.ndarray, rows: np.ndarray, S: np.ndarray | None) -> np.ndarray:
    """Rows of the operator; read from the stored (possibly mapped) resultants ``S`` when given."""
    return take_rows(S, rows) if S is not None else Sop[rows]


def superpose_history(
    basis: ModalBasis, passage, samples: np.ndarray | None = None, *, correction: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Resultants (n_t, n_pts, 6) at the saved samples ``samples`` (indices into ``passage.t_eta``;
    None: all) by modal superposition, float64 (frames, tests)."""
    S = basis.extras[EXTRAS_NAME]
    n_pts = S.shape[0]
    sel = np.arange(passage.t_eta.size) if samples is None else np.asarray(samples)
    X = modal_coordinates(basis, passage.eta[sel])
    R = np.empty((n_pts * N_COMP, X.shape[1]))
    for p0 in range(0, n_pts, ROW_BLOCK):  # row blocks: S may be memory-mapped (never read whole)
        p1 = min(n_pts, p0 + ROW_BLOCK)
        R[p0 * N_COMP : p1 * N_COMP] = take_rows(S, slice(p0, p1)).reshape(-1, S.shape[2]).astype(np.float64) @ X
    if correction is not None:
        R_res, f = correction
        R += R_res.reshape(n_pts * N_COMP, -1) @ f
    return np.moveaxis(R.reshape(n_pts, N_COMP, -1), 2, 0)


def direct_history(
    model: TrackModel, recovery: ShellRecovery, passage, *, rail_EI: float, rail_kappa_GA: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Reference: Newmark (β = ¼, γ = ½) on the full FE track under the passage's contact forces.

    Returns (times, resultants (n_t, n_pts, 6)) at the passage's saved modal samples.  Small models
    only (one sparse solve per step)."""
    t = passage.t
    h = float(t[1] - t[0])
    all_dofs = np.arange(model.n_dofs)
    f_all = rail_load_matrix(model, passage, np.arange(t.size), all_dofs, rail_EI, rail_kappa_GA)
    K, C, M = (sp.csc_matrix(a) for a in (model.K, model.C, model.M))
    c4, c2 = 4.0 / h**2, 2.0 / h
    lu = sla.splu((K + c2 * C + c4 * M).tocsc())
    q = sla.splu(K).solve(f_all[:, 0])
    v = np.zeros_like(q)
    a = np.zeros_like(q)  # static start
    want = passage_samples(passage, 1)
    pos = {int(i): k for k, i in enumerate(want)}
    out = np.empty((want.size, recovery.n_points, N_COMP))
    if 0 in pos:
        out[pos[0]] = recovery.resultants(q)
    for n in range(t.size - 1):
        rhs = f_all[:, n + 1] + M @ (c4 * q + 2 * c2 * v + a) + C @ (c2 * q + v)
        qn = lu.solve(rhs)
        an = c4 * (qn - q) - 2 * c2 * v - a
        v = v + 0.5 * h * (a + an)
        a, q = an, qn
        k = pos.get(n + 1)
        if k is not None:
            out[k] = recovery.resultants(q)
    return t[want], out
