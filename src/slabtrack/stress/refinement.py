"""Coarse-to-fine stress maxima: the exact reduction of resultant blocks into the running maxima, and the
"refine" / "headline" passes of :func:`slabtrack.stress.superposition.superpose_maxima` (docs/stress.md,
Maxima): a coarse pass over every ``coarse_stride``-th window step, upper estimates of the coarse
intervals from the coarse second difference, and exact passes over the intervals that can hold a maximum.

The estimate of an interval is the larger end sample plus ``refine_safety`` × the parabolic excess |Δ²q|/8
of the coarse second difference: exact for a parabolic peak, it holds while the coarse samples resolve the
response, i.e. while the coarse rate stays above the Nyquist rate of the modal band, 2·fmax (every 4th
sample of 10 kHz: 2.5 kHz > 2 kHz); it is checked against the brute force on the reference passage
(benchmarks/RESULTS.md).  "refine" evaluates exactly the intervals whose estimate reaches a point's own
coarse maximum.  "headline" serves a consumer of the maxima *per point type* only (``StressField.summary``:
the panel's and the roadbed's largest ±M_xx, ±M_yy and σ_I of each face, e.g. the dynamic design): after the
coarse pass of every group, an interval is evaluated exactly only if its estimate reaches the largest
coarse sample of its type and quantity (:func:`refine_headline`).  Its type maxima are those of "refine";
a point that cannot hold its type's maximum keeps the largest of its coarse samples — a lower bound of its
own maximum, within the estimated peak excess of it (maps drawn from it are coarse-sampled)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from slabtrack.stress.recovery import N_COMP, principal_max


def reduce_numpy(R, rows, tt, t_inv, t_inv2, out, targ, face) -> None:
    """The original vectorised reduction (backend "numpy"; float32 temporaries for float32 R)."""
    for name, comp in (("Mxx", 3), ("Myy", 4)):
        v = R[:, comp]
        j = np.argmax(v, axis=1)
        vmax = v[np.arange(rows.size), j]
        better = vmax > out[f"max_{name}"][rows]
        out[f"max_{name}"][rows[better]] = vmax[better]
        targ[name][rows[better]] = tt[j[better]]
        vmin = v.min(axis=1)
        out[f"min_{name}"][rows] = np.minimum(out[f"min_{name}"][rows], vmin)
    N = R[:, 0:3] * t_inv[:, :, None]
    M = R[:, 3:6] * t_inv2[:, :, None]
    best = None
    for fi, sgn in ((0, -1.0), (1, 1.0)):
        s3 = N + sgn * M
        p = principal_max(s3[:, 0], s3[:, 1], s3[:, 2])
        j = np.argmax(p, axis=1)
        pm = p[np.arange(rows.size), j]
        if best is None:
            best = (pm, j, np.zeros(rows.size, dtype=np.int8))
        else:
            up = pm > best[0]
            best = (np.where(up, pm, best[0]), np.where(up, j, best[1]), np.where(up, np.int8(fi), best[2]))
    pm, j, fc = best
    better = pm > out["max_sigma1"][rows]
    out["max_sigma1"][rows[better]] = pm[better]
    targ["sigma1"][rows[better]] = tt[j[better]]
    face[rows[better]] = fc[better]


def reduce_into(R, rows, t_inv, t_inv2, tt, fused: bool, out, targ, face) -> None:
    """Reduce the resultants R (len(rows)·6, len(tt)) at the steps ``tt`` into the running maxima."""
    from slabtrack.stress._kernels import reduce_block

    if fused:
        reduce_block(R, rows, t_inv, t_inv2, tt, out["max_Mxx"], out["min_Mxx"], targ["Mxx"],
                     out["max_Myy"], out["min_Myy"], targ["Myy"], out["max_sigma1"], targ["sigma1"], face)
    else:
        reduce_numpy(R.reshape(rows.size, N_COMP, tt.size), rows, tt, t_inv[:, None], t_inv2[:, None],
                      out, targ, face)


def exact_pass(Sg, XT, times, rows, t_inv, t_inv2, chunk, fused, out, targ, face, progress) -> float:
    """Resultants of the points ``rows`` (operator rows ``Sg``) at the saved steps ``times``, reduced
    into the running maxima; returns the flops."""
    if times.size == 0:
        return 0.0
    contiguous = times[-1] - times[0] + 1 == times.size
    flops = 0.0
    for s in range(0, times.size, chunk):
        tt = times[s : s + chunk]
        # XT is (n_t, n_cols): a step subset is a gather of contiguous rows, used transposed by BLAS
        Xt = XT[tt[0] : tt[-1] + 1].T if contiguous else XT[tt].T
        R = Sg @ Xt
        flops += 2.0 * Sg.shape[0] * Sg.shape[1] * tt.size
        reduce_into(R, rows, t_inv, t_inv2, tt, fused, out, targ, face)
        if progress is not None:
            progress(tt.size)
    return flops


def interval_estimates(Rc: np.ndarray, t_inv: np.ndarray, t_inv6: np.ndarray, safety: float,
                        starts: np.ndarray, own: bool = True, errors: np.ndarray | None = None,
                        fused: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Upper estimates of the coarse intervals of a group's sub-blocks after the coarse pass.

    ``Rc`` (n_p, 6, n_c): resultants at the coarse positions (ascending, first and last included);
    ``starts``: the first point of each sub-block.  For each point and each maximised quantity q (±M_xx,
    ±M_yy, σ_I on the top and on the bottom face) the coarse interval [k, k+1] gets the upper estimate
    U = max(q_k, q_k+1) + ``safety``·max(|Δ²q_k|, |Δ²q_k+1|)/8 (Δ²: the second difference of the coarse
    samples; for a parabolic peak the excess over the larger neighbouring sample is at most |Δ²q|/8,
    exactly).

    Returns, per sub-block: U per quantity, the largest over its points (n_b, N_HEADLINE, n_c − 1); the
    largest coarse sample per quantity (n_b, N_HEADLINE); with ``own`` the intervals "refine" evaluates
    (n_b, n_c − 1): U ≥ the point's own coarse maximum of q (σ_I: of the larger of the two faces, the
    quantity :class:`slabtrack.stress.superposition.Maxima` keeps) for some point of the sub-block and q.

    ``errors`` (n_p, N_HEADLINE): bounds of the error of approximate coarse samples (the low-rank coarse
    pass, :mod:`slabtrack.stress.lowrank`).  A sample error e moves U by at most e·(1 + ``safety``/2) (the
    larger sample by e, |Δ²q| by 4e), so U is raised by that and the largest samples are lowered by e:
    the estimates stay upper estimates and the largest samples lower bounds of the exact ones.

    ``fused`` (numba) and not ``own``: the same values in one compiled pass per point
    (:func:`slabtrack.stress._kernels.type_estimates`)."""
    if fused and not own and Rc.shape[2] >= 3:
        from slabtrack.stress._kernels import type_estimates

        n_b, n_p = starts.size, Rc.shape[0]
        err = np.zeros((n_p, N_HEADLINE)) if errors is None else np.ascontiguousarray(errors, dtype=np.float64)
        upper = np.full((n_b, N_HEADLINE, Rc.shape[2] - 1), -np.inf)
        qmax = np.full((n_b, N_HEADLINE), -np.inf)
        type_estimates(Rc.reshape(n_p * N_COMP, -1), t_inv, t_inv6, float(safety), starts.astype(np.int64), err,
                       upper, qmax)
        return upper, qmax, None
    Rc = Rc.astype(np.float64)
    a = t_inv.astype(np.float64)[:, None]
    c = t_inv6.astype(np.float64)[:, None]
    mxx, myy = Rc[:, 3], Rc[:, 4]
    sig = []
    for sg in (-1.0, 1.0):
        sx = Rc[:, 0] * a + sg * mxx * c
        sy = Rc[:, 1] * a + sg * myy * c
        txy = Rc[:, 2] * a + sg * Rc[:, 5] * c
        sig.append(principal_max(sx, sy, txy))
    n_b, n_c = starts.size, Rc.shape[2]
    n_int = max(n_c - 1, 1)
    quantities = (mxx, -mxx, myy, -myy, sig[0], sig[1])
    err = np.zeros((Rc.shape[0], N_HEADLINE)) if errors is None else np.asarray(errors, dtype=np.float64)
    widen = err * (1.0 + safety / 2.0)
    qmax = np.stack([np.maximum.reduceat(q.max(axis=1) - err[:, i], starts) for i, q in enumerate(quantities)],
                    axis=1)
    if n_c < 3:
        return np.full((n_b, N_HEADLINE, n_int), np.inf), qmax, np.ones((n_b, n_int), dtype=bool) if own else None

    def estimate(q):
        d2 = np.abs(q[:, 2:] - 2.0 * q[:, 1:-1] + q[:, :-2])
        d2 = np.concatenate([d2[:, :1], d2, d2[:, -1:]], axis=1)  # ends: the neighbouring curvature
        return np.maximum(q[:, :-1], q[:, 1:]) + safety * np.maximum(d2[:, :-1], d2[:, 1:]) / 8.0

    upper = np.stack([np.maximum.reduceat(estimate(q) + widen[:, i, None], starts, axis=0)
                      for i, q in enumerate(quantities)], axis=1)
    intervals = None
    if own:
        intervals = np.zeros((n_b, n_int), dtype=bool)
        # σ_I: the larger face (the errors of the two faces are bounded alike)
        for i, q in ((0, mxx), (1, -mxx), (2, myy), (3, -myy), (4, np.maximum(sig[0], sig[1]))):
            hit = (estimate(q) + widen[:, i, None] >= q.max(axis=1, keepdims=True) - err[:, i, None]).astype(np.int8)
            intervals |= np.maximum.reduceat(hit, starts, axis=0).astype(bool)
    return upper, qmax, intervals


def steps_of(interval: np.ndarray, cpos: np.ndarray) -> np.ndarray:
    """Window positions covered by the coarse intervals ``interval`` (bool per interval of ``cpos``)."""
    k = np.flatnonzero(interval)
    n = int(cpos[-1]) + 1
    cover = np.zeros(n + 1, dtype=np.int64)  # +1 at each interval start, −1 after its end
    np.add.at(cover, cpos[k], 1)
    np.add.at(cover, cpos[np.minimum(k + 1, cpos.size - 1)] + 1, -1)
    return np.flatnonzero(np.cumsum(cover[:n]) > 0)


def refine_group(Sg, XT, times, rows, t_inv, t_inv2, coarse_stride: int, refine_safety: float, block_points: int,
                  chunk: int, fused: bool, out, targ, face, progress, later: list | None = None,
                  kind: int = 0, low_rank: LowRank | None = None) -> tuple[float, int, int, int, int]:
    """The coarse-to-fine methods on one point group (see
    :func:`slabtrack.stress.superposition.superpose_maxima`): the coarse pass, then ("refine") the exact
    pass over each sub-block's candidate steps, or ("headline", ``later`` a list)
    the coarse samples reduced into the running maxima and each sub-block's interval estimates appended
    to ``later`` for :func:`refine_headline`.  ``kind``: the point type (0 panel, 1 roadbed).
    ``low_rank``: the group's low-rank operator for the coarse pass (``Sg`` may then be None for
    "headline", which reads the rows of its candidates only).  Returns (flops, steps, coarse steps, exact
    point-steps, window point-steps)."""
    # every stride-th window step and the last one (a peak at the end has an interval too)
    cpos = np.unique(np.append(np.arange(0, times.size, coarse_stride), times.size - 1))
    coarse = times[cpos]
    Xc = XT[coarse].T
    errors = None
    if low_rank is None:
        Rc = Sg @ Xc
        flops = 2.0 * Sg.shape[0] * Sg.shape[1] * coarse.size
    else:
        Rc = low_rank.left @ (low_rank.right @ Xc)
        flops = 2.0 * (low_rank.left.size + low_rank.right.size) * coarse.size
        errors = low_rank.errors(float(low_rank.step_norms[coarse].max()))
    if later is not None:
        reduce_into(Rc, rows, t_inv, t_inv2, coarse, fused, out, targ, face)
        if errors is not None:  # approximate samples: keep lower bounds of the points' maxima
            lower_by(out, rows, errors)
    Rc = Rc.reshape(rows.size, N_COMP, -1)
    steps = n_exact = n_window = 0
    # sub-blocks of points, each with the union of its own candidate steps (points of one group peak at
    # different times; one union for the whole group would be wider)
    starts = np.arange(0, rows.size, block_points)
    upper, qmax, intervals = interval_estimates(Rc, t_inv, t_inv2, refine_safety, starts, own=later is None,
                                                errors=errors, fused=fused)
    for b, p0 in enumerate(starts):
        sl = slice(p0, min(rows.size, p0 + block_points))
        n_window += times.size * (sl.stop - sl.start)
        if later is not None:
            later.append(Candidates(rows[sl], times, cpos, upper[b], qmax[b], kind, t_inv[sl], t_inv2[sl]))
            continue
        tt_all = times[steps_of(intervals[b], cpos)]
        n_exact += tt_all.size * (sl.stop - sl.start)
        flops += exact_pass(Sg[sl.start * N_COMP : sl.stop * N_COMP], XT, tt_all, rows[sl], t_inv[sl],
                             t_inv2[sl], chunk, fused, out, targ, face, progress)
        steps += tt_all.size
    return flops, steps, int(coarse.size), n_exact, n_window


#: The quantities maximised per point type in "headline": +M_xx, −M_xx, +M_yy, −M_yy, σ_I top, σ_I bottom.
N_HEADLINE = 6


@dataclass
class LowRank:
    """A group's operator for the coarse pass, ``left @ right`` ≈ its rows, with ``errors(x_norm)``
    the (n_p, :data:`N_HEADLINE`) bounds of the sample errors at modal coordinates of norm ≤ x_norm
    (:class:`slabtrack.stress.lowrank.GroupOperators`) and ``step_norms`` ‖x(t)‖₂ at every step."""

    left: np.ndarray
    right: np.ndarray
    errors: Callable[[float], np.ndarray]
    step_norms: np.ndarray


def lower_by(out, rows, errors: np.ndarray) -> None:
    """Lower the running maxima of ``rows`` (raise the minima) by the sample errors: lower bounds."""
    out["max_Mxx"][rows] -= errors[:, 0]
    out["min_Mxx"][rows] += errors[:, 1]
    out["max_Myy"][rows] -= errors[:, 2]
    out["min_Myy"][rows] += errors[:, 3]
    out["max_sigma1"][rows] -= np.maximum(errors[:, 4], errors[:, 5])


@dataclass
class Candidates:
    """One sub-block of a group after the coarse pass of "headline": its points, the group's window steps
    and coarse positions, and per quantity (:data:`N_HEADLINE`) the upper estimate of every coarse
    interval (``upper``, the largest over the points) and the largest coarse sample (``coarse_max``)."""

    rows: np.ndarray
    times: np.ndarray
    cpos: np.ndarray | None  # None: evaluated exactly already (nothing to refine)
    upper: np.ndarray | None  # (N_HEADLINE, n_intervals)
    coarse_max: np.ndarray  # (N_HEADLINE,)
    kind: int
    t_inv: np.ndarray | None = None
    t_inv2: np.ndarray | None = None

    @classmethod
    def exact(cls, rows, out, face, kind: int) -> Candidates:
        """A group evaluated at every window step: its maxima are exact and only set the thresholds
        (σ_I of a face: the points whose maximum lies on that face, a lower bound of the face's maximum)."""
        s1, fc = out["max_sigma1"][rows], face[rows]
        qmax = np.array([out["max_Mxx"][rows].max(), -out["min_Mxx"][rows].min(), out["max_Myy"][rows].max(),
                         -out["min_Myy"][rows].min(), np.max(s1, where=fc == 0, initial=-np.inf),
                         np.max(s1, where=fc == 1, initial=-np.inf)])
        return cls(rows, np.zeros(0, dtype=np.int64), None, None, qmax, kind)


def refine_headline(pending: list[Candidates], XT, chunk: int, fused: bool, out, targ, face, progress,
                     operator_rows) -> tuple[float, int, int]:
    """"headline", after the coarse pass of every group: the threshold of each point type and quantity is
    its largest coarse sample (a lower bound of the type's maximum); a sub-block's coarse interval is
    evaluated exactly only if its upper estimate reaches that threshold for some quantity, i.e. if it can
    hold the type's maximum.  Returns (flops, steps, exact point-steps)."""
    kinds = sorted({c.kind for c in pending})
    thr = {k: np.max([c.coarse_max for c in pending if c.kind == k], axis=0) for k in kinds}
    flops = 0.0
    steps = n_exact = 0
    for c in pending:
        if c.cpos is None:
            continue
        interval = np.any(c.upper >= thr[c.kind][:, None], axis=0)
        if not interval.any():
            continue
        tt = c.times[steps_of(interval, c.cpos)]
        Sg = np.ascontiguousarray(operator_rows(c.rows).reshape(c.rows.size * N_COMP, -1), dtype=XT.dtype)
        flops += exact_pass(Sg, XT, tt, c.rows, c.t_inv, c.t_inv2, chunk, fused, out, targ, face, progress)
        steps += tt.size
        n_exact += tt.size * c.rows.size
    return flops, steps, n_exact
