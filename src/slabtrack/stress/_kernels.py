"""Fused reduction of one block of stress resultants to the running maxima over time (numba).

:func:`reduce_block` reads a block R (n_p·6 × n_t) of resultants (N_xx, N_yy, N_xy, M_xx, M_yy, M_xy
per point, rows in that order) once and updates, in place, the running max / min of M_xx and M_yy,
the max principal stress σ_I over both faces and the step index of every maximum.  It replaces the
≈ 30 vectorised NumPy passes (with float32 temporaries) of the original reduction by one pass with
float64 arithmetic; the tie rule is the same (the first step wins, the top face wins at equal σ_I).
"""

from __future__ import annotations

import math

import numpy as np

from slabtrack.jit import HAVE_NUMBA, njit  # noqa: F401  (HAVE_NUMBA re-exported)


@njit(cache=True, nogil=True, inline="always")
def _principal_max(sx, sy, txy):  # pragma: no cover - compiled
    """σ_I = (σ_x+σ_y)/2 + √(((σ_x−σ_y)/2)² + τ_xy²)."""
    d = 0.5 * (sx - sy)
    return 0.5 * (sx + sy) + math.sqrt(d * d + txy * txy)


@njit(cache=True, nogil=True, inline="always")
def _face_sigma1(R, r, j, a, c):  # pragma: no cover - compiled
    """σ_I on the top and on the bottom face of the point whose rows start at ``r``, at column ``j``
    (``a`` = 1/t, ``c`` = 6/t²): σ = N/t ∓ 6M/t²."""
    sx = np.float64(R[r, j]) * a
    sy = np.float64(R[r + 1, j]) * a
    txy = np.float64(R[r + 2, j]) * a
    mx = np.float64(R[r + 3, j]) * c
    my = np.float64(R[r + 4, j]) * c
    mt = np.float64(R[r + 5, j]) * c
    return _principal_max(sx - mx, sy - my, txy - mt), _principal_max(sx + mx, sy + my, txy + mt)


@njit(cache=True, nogil=True)
def reduce_block(R, rows, t_inv, t_inv6, steps, max_mxx, min_mxx, arg_mxx, max_myy, min_myy, arg_myy,
                 max_s1, arg_s1, face):  # pragma: no cover - compiled
    """Update the running maxima of the points ``rows`` with the block R (len(rows)·6, len(steps)).

    ``t_inv`` = 1/t, ``t_inv6`` = 6/t² per row point; ``steps`` the global step index of each column.
    σ = N/t ∓ 6M/t² (top −, bottom +), σ_I = (σ_x+σ_y)/2 + √(((σ_x−σ_y)/2)² + τ_xy²)."""
    n_t = steps.size
    for p in range(rows.size):
        g = rows[p]
        b = 6 * p
        a = np.float64(t_inv[p])
        c = np.float64(t_inv6[p])
        bx = max_mxx[g]
        ax = arg_mxx[g]
        lx = min_mxx[g]
        by = max_myy[g]
        ay = arg_myy[g]
        ly = min_myy[g]
        bs = max_s1[g]
        as_ = arg_s1[g]
        fs = face[g]
        for j in range(n_t):
            mxx = np.float64(R[b + 3, j])
            myy = np.float64(R[b + 4, j])
            if mxx > bx:
                bx = mxx
                ax = steps[j]
            if mxx < lx:
                lx = mxx
            if myy > by:
                by = myy
                ay = steps[j]
            if myy < ly:
                ly = myy
            p1, p2 = _face_sigma1(R, b, j, a, c)  # top face, bottom face
            if p1 > bs:
                bs = p1
                as_ = steps[j]
                fs = 0
            if p2 > bs:
                bs = p2
                as_ = steps[j]
                fs = 1
        max_mxx[g] = bx
        arg_mxx[g] = ax
        min_mxx[g] = lx
        max_myy[g] = by
        arg_myy[g] = ay
        min_myy[g] = ly
        max_s1[g] = bs
        arg_s1[g] = as_
        face[g] = fs


@njit(cache=True, nogil=True)
def type_estimates(R, t_inv, t_inv6, safety, starts, errors, upper, qmax):  # pragma: no cover - compiled
    """The interval upper estimates and the largest coarse samples of
    :func:`slabtrack.stress.refinement.interval_estimates` (``own=False``) in one pass per point.

    R (n_p·6, n_c) coarse resultants, n_c ≥ 3; ``starts`` the first point of each sub-block; ``errors``
    (n_p, 6) the sample-error bounds; ``upper`` (n_b, 6, n_c − 1) and ``qmax`` (n_b, 6) are filled
    (the caller initialises them to −∞).  Quantities: +M_xx, −M_xx, +M_yy, −M_yy, σ_I top, σ_I bottom."""
    n_p = t_inv.size
    n_c = R.shape[1]
    q = np.empty((6, n_c))
    d2 = np.empty(n_c)
    b = 0
    for p in range(n_p):
        while b + 1 < starts.size and p >= starts[b + 1]:
            b += 1
        r = 6 * p
        a = np.float64(t_inv[p])
        c = np.float64(t_inv6[p])
        for j in range(n_c):
            mxx = np.float64(R[r + 3, j])
            myy = np.float64(R[r + 4, j])
            q[0, j] = mxx
            q[1, j] = -mxx
            q[2, j] = myy
            q[3, j] = -myy
            q[4, j], q[5, j] = _face_sigma1(R, r, j, a, c)
        for i in range(6):
            e = errors[p, i]
            top = -np.inf
            for j in range(n_c):
                if q[i, j] > top:
                    top = q[i, j]
            if top - e > qmax[b, i]:
                qmax[b, i] = top - e
            for j in range(1, n_c - 1):
                d2[j] = abs(q[i, j + 1] - 2.0 * q[i, j] + q[i, j - 1])
            d2[0] = d2[1]  # ends: the neighbouring curvature
            d2[n_c - 1] = d2[n_c - 2]
            widen = e * (1.0 + 0.5 * safety)
            for k in range(n_c - 1):
                u = max(q[i, k], q[i, k + 1]) + safety * max(d2[k], d2[k + 1]) / 8.0 + widen
                if u > upper[b, i, k]:
                    upper[b, i, k] = u
