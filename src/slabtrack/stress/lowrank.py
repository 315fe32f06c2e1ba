"""Low-rank operators of the point groups for the coarse pass of the stress maxima (docs/stress.md,
"Low-rank coarse pass").

Why: the per-mode resultants S of one point group of :func:`slabtrack.stress.superposition.superpose_maxima`
(one 0.65 m x-bin of a panel or of the roadbed: ≈ 450 points, 2 700 rows × 3 529 modes at the reference
mesh) are fields on a patch much smaller than the bending wavelength of the slab in the modal band
(≈ 1.3 m at 1 000 Hz for a 0.24 m C25/30 slab), so their numerical rank is low: the singular values of the
stress-scaled rows fall below 10⁻⁶ of the largest at ≈ 300.  With S_g ≈ L_g W_g (rank r), the coarse
samples cost r·(rows + modes) instead of rows·modes multiply-adds per step, ≈ 1/5 at the reference mesh.

Exactness is kept by a bound, not by the rank: the residual E_g = S_g − L_g W_g is formed explicitly and
its row norms ‖E_i‖₂ give |(S x)_i − (L W x)_i| ≤ ‖E_i‖₂ ‖x‖₂ (Cauchy–Schwarz) at every coarse sample.
The coarse-to-fine passes widen their interval estimates by that bound
(:func:`slabtrack.stress.refinement.interval_estimates`), so their candidate intervals contain those of the
full operator, and every maximum they report exactly is evaluated with the full rows.  Only "headline"
uses it: "refine" compares each interval with the point's *own* maximum, and relative to that the bound is
large where the maximum is small, so the extra exact steps cost more than the cheaper coarse pass saves
(benchmarks/RESULTS.md).

Construction (once per basis and grouping, cached next to the resultants of the modal cache): a
randomised range finder (Halko, Martinsson & Tropp, SIAM Rev. 53 (2011) 217, Alg. 4.1 with a fixed
Gaussian test matrix of :data:`SKETCH` columns) on the stress-scaled rows (N/t, 6M/t²: each row in Pa),
the SVD of the small projected matrix (from the eigenpairs of its Gram matrix), and the rank
r = #{σ_j > ``tol`` σ_1}.  A group whose rank does not
pay (r·(rows + modes) ≥ rows·modes) keeps its full rows.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from slabtrack.caches import ProcessCache
from slabtrack.io.atomic import atomic_path
from slabtrack.modal.stream import take_rows
from slabtrack.stress.recovery import N_COMP
from slabtrack.stress.refinement import LowRank

#: Columns of the Gaussian test matrix of the range finder (the largest rank a group can get).
SKETCH = 448
#: Seed of the test matrices (group k uses ``default_rng([SEED, k])``): the operators are reproducible.
SEED = 20221
#: Layout version of the cached operators (a change makes old side files misses).
FORMAT = 1
#: Resultant entries (points · 6 · modes) below which the full operator is used: the build (≈ 2·(2·SKETCH + r)
#: multiply-adds per entry, a side file) then costs more than the coarse passes of a basis's passages save.
#: Measured: the design's quick model (2 867 points × 500 modes, 8.6·10⁶ entries) made `design --quick` 8 %
#: slower (6 min 11 s against 5 min 44 s); the reference model has 8.3·10⁸ (benchmarks/RESULTS.md).
MIN_ENTRIES = 50_000_000
#: |Δσ_I| ≤ (1 + √2)·e when every plane-stress component moves by at most e.
SIGMA1_LIPSCHITZ = 1.0 + np.sqrt(2.0)


@dataclass
class GroupOperators:
    """The low-rank operators of the point groups (group k: rows ``groups[k]`` of the recovery, in
    that order).  ``left[k]`` (6·n_k, r_k) in the resultants' units (N/m, N·m/m per unit modal
    coordinate), ``right[k]`` (r_k, n_modes); both None where the group keeps its full rows.
    ``residual`` (n_pts, 6): ‖E_i‖₂ of every resultant row (0 for a group with full rows)."""

    groups: list[np.ndarray]
    left: list[np.ndarray | None]
    right: list[np.ndarray | None]
    residual: np.ndarray
    tol: float

    def coarse_operator(self, k: int, t_inv: np.ndarray, t_inv6: np.ndarray, step_norms: np.ndarray,
                        dtype) -> LowRank | None:
        """Group ``k``'s operator for the coarse pass (None: it keeps its full rows); ``step_norms``: ‖x(t)‖₂
        at every step."""
        if self.right[k] is None:
            return None
        return LowRank(self.left[k].astype(dtype, copy=False), self.right[k].astype(dtype, copy=False),
                       partial(self.errors, k, t_inv, t_inv6), step_norms)

    def errors(self, k: int, t_inv: np.ndarray, t_inv6: np.ndarray, x_norm: float) -> np.ndarray:
        """Bounds of the error of the coarse samples of group ``k`` at modal coordinates of norm ≤ ``x_norm``:
        (n_k, 6) for +M_xx, −M_xx, +M_yy, −M_yy (N·m/m), σ_I on the top and on the bottom face (Pa)."""
        e = self.residual[self.groups[k]].astype(np.float64) * x_norm  # (n_k, 6)
        a = t_inv.astype(np.float64)
        c = t_inv6.astype(np.float64)
        comp = np.max([e[:, j] * a + e[:, j + 3] * c for j in range(3)], axis=0)  # any face, any component
        s1 = SIGMA1_LIPSCHITZ * comp
        return np.stack([e[:, 3], e[:, 3], e[:, 4], e[:, 4], s1, s1], axis=1)


def compress(A: np.ndarray, scale: np.ndarray, tol: float, rng: np.random.Generator,
             sketch: int = SKETCH) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray]:
    """(L, W, ‖E_i‖₂) of one group's rows ``A`` (m, n) float32, ranked on the rows scaled by ``scale`` (m,).

    L (m, r) and W (r, n) are float32 with A ≈ L W; None, None and zero residuals where the rank does not
    pay.  The residual norms are those of the float32 product the coarse pass evaluates."""
    m, n = A.shape
    As = A * scale.astype(np.float32)[:, None]
    k = min(sketch, n)  # the rank is at most the number of modes
    Q = None  # rows ≤ k: the rows span the range exactly
    B = As
    if m > k:
        Q = np.linalg.qr(As @ rng.standard_normal((n, k)).astype(np.float32))[0]
        B = Q.T @ As
    # the SVD of B from the eigenpairs of B Bᵀ (float64; resolves σ_j/σ_1 down to ≈ 10⁻⁷, which is the
    # float32 noise of B anyway): W = U_rᵀ B = Σ_r V_rᵀ, L = Q U_r
    lam, U = np.linalg.eigh(B.astype(np.float64) @ B.T.astype(np.float64))
    lam, U = lam[::-1], U[:, ::-1]
    s = np.sqrt(np.maximum(lam, 0.0))
    r = max(1, int(np.count_nonzero(s > tol * s[0]))) if s.size and s[0] > 0 else 1
    if r * (m + n) >= m * n:
        return None, None, np.zeros(m, dtype=np.float32)
    Ur = np.ascontiguousarray(U[:, :r]).astype(np.float32)
    W = Ur.T @ B
    L = ((Ur if Q is None else Q @ Ur) / scale.astype(np.float32)[:, None]).astype(np.float32)
    E = A - L @ W
    return L, W, np.linalg.norm(E, axis=1).astype(np.float32)


def _identity(S: np.ndarray) -> str:
    """What names the resultants themselves: their file in the modal cache (its name carries the basis's
    cache key; size and modification time guard a rewrite), else a digest of their bytes."""
    fn = getattr(S, "filename", None)
    if isinstance(S, np.memmap) and fn is not None:
        st = os.stat(fn)
        return f"{Path(fn).name}:{st.st_size}:{st.st_mtime_ns}"
    h = hashlib.blake2b(digest_size=20)
    flat = np.ascontiguousarray(S).reshape(-1)
    step = 1 << 24
    for a in range(0, flat.size, step):
        h.update(flat[a : a + step].tobytes())
    return h.hexdigest()


def _signature(S: np.ndarray, groups: list[np.ndarray], thickness: np.ndarray, tol: float) -> str:
    # the resultants' identity too: two bases of one geometry (e.g. two concrete classes) share shapes,
    # groups and thicknesses, and a worker process may evaluate both
    h = hashlib.sha256(json.dumps([FORMAT, SKETCH, SEED, float(tol), list(S.shape), str(S.dtype),
                                   _identity(S)]).encode())
    for g in groups:
        h.update(np.ascontiguousarray(g, dtype=np.int64).tobytes())
        h.update(b"|")
    h.update(np.ascontiguousarray(thickness, dtype=np.float64).tobytes())
    return h.hexdigest()[:20]


def _side_path(S: np.ndarray, sig: str) -> Path | None:
    """Next to the resultants' file of the modal cache (the operators derive from it alone)."""
    fn = getattr(S, "filename", None)
    if not isinstance(S, np.memmap) or fn is None:
        return None
    p = Path(fn)
    return p.with_name(f"{p.stem}.coarse-{sig}.npz")


def _save(path: Path, ops: GroupOperators, sig: str) -> None:
    arrays = {"signature": np.frombuffer(sig.encode(), dtype=np.uint8), "residual": ops.residual,
              "tol": np.array(ops.tol)}
    for k, (L, W) in enumerate(zip(ops.left, ops.right, strict=True)):
        if L is not None:
            arrays[f"L{k}"] = L
            arrays[f"W{k}"] = W
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)


def _load(path: Path, groups: list[np.ndarray], sig: str) -> GroupOperators | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            if bytes(data["signature"]).decode() != sig:
                return None
            left = [data[f"L{k}"] if f"L{k}" in data.files else None for k in range(len(groups))]
            right = [data[f"W{k}"] if f"W{k}" in data.files else None for k in range(len(groups))]
            return GroupOperators(groups, left, right, data["residual"], float(data["tol"]))
    except Exception:  # noqa: BLE001 - an unreadable side file is a miss (rebuilt), never an error
        return None


_MEMO = ProcessCache("stress.group_operators", maxsize=1)  # one basis's operators at a time (they are large)


def group_operators(S: np.ndarray, groups: list[np.ndarray], thickness: np.ndarray, tol: float) -> GroupOperators:
    """The low-rank operators of ``groups`` (point indices) of the resultants ``S`` (n_pts, 6, n_modes):
    memoised in-process, and for resultants mapped from the modal cache read from (or written to) a side
    file next to them, named by a digest of the grouping, the thicknesses and ``tol``."""
    sig = _signature(S, groups, thickness, tol)
    if sig in _MEMO:
        return _MEMO[sig]
    path = _side_path(S, sig)
    ops = _load(path, groups, sig) if path is not None and path.is_file() else None
    if ops is None:
        n_pts, _, n_modes = S.shape
        residual = np.zeros((n_pts, N_COMP), dtype=np.float32)
        left: list[np.ndarray | None] = []
        right: list[np.ndarray | None] = []
        for k, rows in enumerate(groups):
            A = take_rows(S, rows).reshape(rows.size * N_COMP, n_modes)
            t = thickness[rows]
            scale = np.stack([1.0 / t] * 3 + [6.0 / t**2] * 3, axis=1).ravel()
            L, W, res = compress(A, scale, tol, np.random.default_rng([SEED, k]))
            left.append(L)
            right.append(W)
            residual[rows] = res.reshape(rows.size, N_COMP)
        ops = GroupOperators(groups, left, right, residual, tol)
        if path is not None:
            try:
                _save(path, ops, sig)
            except OSError:  # e.g. a full cache disk: the operators are kept in memory, rebuilt next time
                pass
    _MEMO.clear()  # one basis's operators at a time (they are large)
    _MEMO[sig] = ops
    return ops
