"""Real modes of a mirror-symmetric model, one parity subspace at a time.

Why: with the y → −y and x → L − x reflections of the 3D track (``slabtrack.fe.symmetry``), K and
M are block diagonal in the parity basis [V₁ … V₄]: four independent models of ≈ n/4 DOFs, each
holding ≈ m/4 of the modes.  Solving them one by one costs ≈ 1/4 of the whole (substructure and
Lanczos work grow faster than n), and every mode comes out of exactly one parity — so the damping
couples only modes of the same class and the complex step splits into four blocks by construction
(≈ 1/16 of one dense solve), independent of any decoupling threshold.

The full modes are ``Φ = V_χ Φ_χ``; ΦᵀMΦ = I holds because the V_χ are orthonormal and mutually
orthogonal and each Φ_χ is M_χ-orthonormal.  Completeness: K − λM is congruent to the block
diagonal ⊕ (K_χ − λM_χ), so its inertia is the sum of the classes' (each class solver checks its
own Sturm count) and ``sturm_count`` is that sum.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from slabtrack.fe.symmetry import ParityClass, SignedPermutation, is_symmetry_of, parity_classes
from slabtrack.jit import HAVE_NUMBA, njit, prange
from slabtrack.modal.blas import blas_threads
from slabtrack.modal.complex import (
    class_share_of_flexibility,
    class_static_flexibility,
    flexibility_columns,
    project_damping,
)
from slabtrack.modal.real import RealModes, check_m_orthonormal
from slabtrack.modal.request import ClassResult, ClassSeeds, ClassSolver, ClassStage, ModalRequest
from slabtrack.modal.stream import assemble, remove_parts, stream_part


def verified_symmetries(candidates: list[SignedPermutation], matrices: list[sp.spmatrix],
                        rtol: float = 1e-9) -> list[SignedPermutation]:
    """The candidates that leave every matrix invariant (``fe.symmetry.is_symmetry_of``), and that
    commute with the ones kept before them (the parity construction needs an abelian group)."""
    kept: list[SignedPermutation] = []
    for g in candidates:
        if not all(is_symmetry_of(g, A, rtol) for A in matrices):
            continue
        if all(_commute(g, h) for h in kept):
            kept.append(g)
    return kept


def _commute(g: SignedPermutation, h: SignedPermutation) -> bool:
    a, b = g.compose(h), h.compose(g)
    return bool(np.array_equal(a.perm, b.perm) and np.array_equal(a.sign, b.sign))


def symmetric_real_modes(
    K: sp.spmatrix, M: sp.spmatrix, dof_x: np.ndarray, solver: ClassSolver, request: ModalRequest, *,
    C: sp.spmatrix | None = None, workers: int = 1, progress: Callable[[int], None] | None = None,
    seeds: ClassSeeds | None = None, sink: Path | None = None,
) -> ClassStage:
    """Real modes of (K, M) from the parity subspaces of ``request.symmetry`` (module doc).

    Parameters
    ----------
    K, M : sparse matrix
        Stiffness (N/m) and mass (kg) of the whole model, invariant under the reflections.
    dof_x : ndarray
        x of every DOF, m (the parity classes and the CMS cuts use it).
    solver : ClassSolver
        The real-mode solve of each class (any method); with ``request.flexibility_dofs`` it gives the class's
        K_χ⁻¹ there when it declares ``provides_flexibility`` (CMS, from its partition), else one short job per
        class after the classes computes it (:func:`slabtrack.modal.complex.class_share_of_flexibility`).
    request : ModalRequest
        The reflections, the kept rows (with :attr:`ModalRequest.rows_only` the full Φ is not formed: each class
        worker returns only Φ at ``keep`` and the streamed ``resultants`` of its expanded columns V_χ Φ_χ,
        :mod:`slabtrack.modal.stream`), ``flexibility_dofs``, ``keep_full`` and the ``complex_step``, run on each
        class where it was solved with the class projection Φ_χᵀ C_χ Φ_χ of ``C`` (formed in the ≈ n/4-DOF class
        space: the blocks between classes are zero).
    C : sparse matrix, optional
        The damping (N·s/m), invariant under the group; needed with a ``complex_step``.
    workers : int
        > 1: the classes are solved in that many forked processes with one BLAS thread each
        (:func:`class_workers`).  Why processes: SciPy's LAPACK eigensolvers hold the GIL, and the dense
        eigensolvers that dominate a class solve gain only ≈ 1.3× from a second BLAS thread, while two classes
        side by side gain ≈ 2×.
    progress : callable, optional
        Called with each class's mode count as it finishes.
    seeds : ClassSeeds, optional
        Basis reuse (:mod:`slabtrack.modal.reuse`): a class basis from a neighbour's seed, the class solved
        afresh when its certificate fails; each class basis is stored as a seed for later designs.
    sink : Path, optional
        Folder of the on-disk outputs (the streamed resultants, and the full Φ with ``keep_full``); None: in
        memory.

    Returns
    -------
    ClassStage
        The modes in ascending order (``real.meta``: ``classes`` with name, DOFs, modes, wall time and the
        solver's own meta per class, ``method`` of the class solver, ``time_symmetric_s``), the class of each
        mode, the per-class step outputs with the positions of the class's modes, the kept rows and streamed
        outputs (rows-only), and the summed static flexibility."""
    t0 = time.perf_counter()
    K = sp.csr_matrix(K)
    M = sp.csr_matrix(M)
    n = K.shape[0]
    generators = list(request.symmetry)
    classes = parity_classes(generators, np.asarray(dof_x, dtype=float))
    solutions, shares, order_jobs = _solve_classes(K, M, C, classes, solver, request, seeds, sink, workers, progress)
    records = [sol.record for sol in solutions]
    lam_max = min(sol.lambda_max for sol in solutions)
    omega2 = np.concatenate([sol.omega2 for sol in solutions])
    label = np.concatenate([np.full(sol.omega2.size, k, dtype=np.int64) for k, sol in enumerate(solutions)])
    order = np.argsort(omega2, kind="stable")
    position = np.empty_like(order)
    position[order] = np.arange(order.size)
    outputs: list[tuple[Any, np.ndarray]] = []
    keep_shapes, streamed = None, {}
    start = 0
    if not request.rows_only:
        Phi = _full_phi(n, omega2.size, sink if request.keep_full else None)
        for k in range(len(solutions)):
            sol = solutions[k]
            solutions[k] = None  # each class basis is freed once it is scattered (peak memory)
            m_c = sol.omega2.size
            rows = position[start : start + m_c]
            scatter_modes(Phi, rows, classes[k].basis, sol.Phi)
            start += m_c
            outputs.append((sol.output, rows))
            del sol
        orth_err = check_m_orthonormal(Phi, M, 1e-6)
    else:
        # V_χ orthonormal and mutually orthogonal, Φ_χ M_χ-orthonormal (checked by each class solver)
        # ⇒ ΦᵀMΦ = I: the class checks stand for the whole basis, which is never formed.
        Phi = None
        keep_shapes, streamed = _assemble_lean(solutions, position, request, sink, outputs)
        solutions = []
        orth_err = max((float(rec["meta"].get("orthonormality_error") or 0.0) for rec in records), default=0.0)
    first = records[0]["meta"] if records else {}
    meta: dict[str, Any] = {
        "method": first.get("method"),
        "symmetry": [g.name for g in generators],
        "classes": records,
        "workers": int(workers),
        "orthonormality_error": orth_err,
        "slices": [s for rec in records for s in rec["meta"].get("slices", [])],
        "time_symmetric_s": time.perf_counter() - t0,
    }
    flex = None
    if request.flexibility_dofs is not None:
        # summed in the serial order of the jobs, whatever order forked workers finish them in (reproducible)
        total = 0.0
        for k in order_jobs:
            if k in shares:
                total = total + shares[k]
        flex = 0.5 * (total + total.T)
    real = RealModes(omega2[order], Phi, lam_max, int(sum(rec["sturm_count"] for rec in records)), meta=meta)
    return ClassStage(real, label[order], outputs if request.complex_step is not None else None, keep_shapes,
                      streamed, flex, meta["time_symmetric_s"])


def _solve_classes(K: sp.csr_matrix, M: sp.csr_matrix, C: sp.spmatrix | None, classes: list[ParityClass],
                   solver: ClassSolver, request: ModalRequest, seeds: ClassSeeds | None, sink: Path | None,
                   workers: int, progress: Callable[[int], None] | None,
                   ) -> tuple[list[ClassResult], dict[int, np.ndarray], list[int]]:
    """Run the class jobs (and the static-flexibility jobs where the solver gives none): the class results in
    class order, the shares of K⁻¹ by job index, and the job order (the serial order of the run)."""
    generators = list(request.symmetry)
    flex_dofs = request.flexibility_dofs
    # a solver that gives K_χ⁻¹ at given DOFs (CMS: from its substructure factorisations) computes the static
    # flexibility in the class jobs; otherwise short jobs of their own do
    in_class = flex_dofs is not None and solver.provides_flexibility
    jobs: list[Any] = [_ClassJob(cls, K, M, C, solver, request, seeds, sink, flex_dofs if in_class else None)
                       for cls in classes]
    # largest classes first: the odd-in-y classes hold ≈ 30 % more modes (load balance); but the classes
    # even in x go before the odd ones: a pair that differs only in the x parity shares its CMS substructures
    # off the plane x = 0 (slabtrack.modal.store.SubstructureStore), so the two must not run side by side
    xi = next((i for i, g in enumerate(generators) if g.name == "x"), None)
    n_cls = len(classes)
    order_jobs = sorted(range(n_cls), key=lambda k: (0 if xi is None else -jobs[k].cls.parity[xi], -jobs[k].cls.n_dofs))
    if flex_dofs is not None and not in_class:
        # last: the worker that finishes its classes first fills the other's tail with these short jobs (≈ 4 s
        # each at the reference mesh, where the classes odd in y hold more modes and take ≈ 10 s longer)
        jobs += [_FlexibilityJob(cls, K, flex_dofs) for cls in classes]
        order_jobs += list(range(n_cls, 2 * n_cls))
    solutions: list[ClassResult | None] = [None] * n_cls
    shares: dict[int, np.ndarray] = {}
    for k, sol in _run_jobs(jobs, order_jobs, workers):
        if k >= n_cls:
            shares[k] = sol
            continue
        solutions[k] = sol
        if sol.static_flexibility is not None:
            shares[k] = sol.static_flexibility
        if progress is not None:
            progress(sol.omega2.size)
    return solutions, shares, order_jobs


def _full_phi(n: int, m: int, sink: Path | None) -> np.ndarray:
    """The (n, m) array the class bases are scattered into: in memory, or memory-mapped in ``sink``."""
    if sink is None:
        return np.empty((n, m))
    return np.lib.format.open_memmap(sink / "Phi.npy", mode="w+", dtype=np.float64, shape=(n, m))


def _assemble_lean(solutions: list, position: np.ndarray, request: ModalRequest, sink: Path | None,
                   outputs: list) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The kept rows and the streamed outputs of the classes in the global mode order (``position`` of each
    class's modes, classes in order); appends (output, rows) per class to ``outputs``."""
    m = position.size
    keep = request.keep
    operator = request.resultants if request.streamed else None
    keep_shapes = np.empty((keep.size, m))
    parts: dict[str, list] = {name: [] for name in (operator.shapes if operator else {})}
    start = 0
    for sol in solutions:
        m_c = sol.omega2.size
        rows = position[start : start + m_c]
        start += m_c
        keep_shapes[:, rows] = sol.keep_shapes
        for name in parts:
            parts[name].append((sol.op_outputs[name], rows))
        outputs.append((sol.output, rows))
    final = {}
    try:
        for name, plist in parts.items():
            target = None if sink is None else sink / f"{name}.npy"
            final[name] = assemble(plist, operator.shapes[name], m, operator.dtype, target)
    finally:
        for plist in parts.values():
            remove_parts(plist)
    return keep_shapes, final


@dataclass
class _ClassJob:
    cls: ParityClass
    K: sp.csr_matrix
    M: sp.csr_matrix
    C: sp.spmatrix | None
    solver: ClassSolver
    request: ModalRequest
    seeds: ClassSeeds | None = None
    sink: Path | None = None
    flexibility_dofs: np.ndarray | None = None  # the solver gives K_χ⁻¹ there (``provides_flexibility``)

    def run(self) -> ClassResult:
        ts = time.perf_counter()
        V = self.cls.basis
        Kc = (V.T @ self.K @ V).tocsr()
        Mc = (V.T @ self.M @ V).tocsr()
        Kc, Mc = 0.5 * (Kc + Kc.T), 0.5 * (Mc + Mc.T)
        V_at = None if self.flexibility_dofs is None else sp.csr_matrix(V)[self.flexibility_dofs]
        r, cert = (None, None) if self.seeds is None else self.seeds.reuse(Kc, Mc, self.cls.name)
        inverse = None
        if r is None:  # no seed, or its certificate failed: the full class solve
            at = None if V_at is None else flexibility_columns(V_at)[0]
            solved = self.solver.solve(Kc, Mc, self.cls.dof_x, flexibility_dofs=at)
            r, inverse = solved.modes, solved.static_flexibility
        flex = None
        if V_at is not None:  # a reused basis brings none: then it is solved here
            flex = (class_share_of_flexibility(self.K, V, self.flexibility_dofs) if inverse is None
                    else class_static_flexibility(None, V_at, inverse=inverse))
        if self.seeds is not None:
            self.seeds.save(self.cls.name, r.Phi)
        projected = None
        if self.C is not None:
            Ac = (V.T @ self.C @ V).tocsr()
            projected = project_damping(r.Phi, 0.5 * (Ac + Ac.T))
        ta = time.perf_counter()
        step = self.request.complex_step
        output = step(r, projection=projected) if step is not None else None
        keep_shapes = op_outputs = None
        Phi = r.Phi
        if self.request.rows_only:
            keep_shapes = np.asarray(sp.csr_matrix(V)[self.request.keep] @ r.Phi)
            if self.request.streamed:
                op = self.request.resultants.composed(sp.csr_matrix(V))
                op_outputs = stream_part(op, lambda a, b: r.Phi[:, a:b], r.n_modes, self.sink)
            Phi = None  # only the rows the consumers asked for leave the worker
        te = time.perf_counter()
        record = {"name": self.cls.name, "n_dofs": self.cls.n_dofs, "n_modes": r.n_modes,
                  "sturm_count": r.sturm_count, "time_s": te - ts, "time_after_s": te - ta, "meta": r.meta}
        if cert is not None:
            record["reuse"] = cert
        return ClassResult(r.omega2, Phi, r.lambda_max, output, record, keep_shapes, op_outputs, flex)


@dataclass
class _FlexibilityJob:
    """One class's share of K⁻¹ at ``dofs`` (:func:`slabtrack.modal.complex.class_static_flexibility`)."""

    cls: ParityClass
    K: sp.csr_matrix
    dofs: np.ndarray

    def run(self) -> np.ndarray:
        return class_share_of_flexibility(self.K, self.cls.basis, self.dofs)  # as static_flexibility forms it


def class_workers(requested: int | None, n_classes: int) -> int:
    """Processes for the parity classes: ``requested`` (None: the usable cores), at most one per
    class, and 1 inside a daemonic process (a Dask or multiprocessing worker may not fork children)
    or where ``fork`` is unavailable."""
    if n_classes <= 1 or mp.current_process().daemon or "fork" not in mp.get_all_start_methods():
        return 1
    if requested is None:
        try:
            requested = len(os.sched_getaffinity(0))
        except AttributeError:  # pragma: no cover - not Linux
            requested = os.cpu_count() or 1
    return max(1, min(int(requested), n_classes))


#: The jobs of the running forked map (read by the children, which inherit it through fork).
_FORKED_JOBS: list[Any] = []


def _forked_job(k: int) -> tuple[int, Any]:
    # one thread per worker: MKL loaded after this point reads the variable, loaded libraries are set
    os.environ["MKL_NUM_THREADS"] = "1"
    with blas_threads(1):
        return k, _FORKED_JOBS[k].run()


def _run_jobs(jobs: list[Any], order: list[int], workers: int) -> Iterator[tuple[int, Any]]:
    if workers <= 1:
        for k in order:
            yield k, jobs[k].run()
        return
    global _FORKED_JOBS
    _FORKED_JOBS = jobs
    try:
        with mp.get_context("fork").Pool(workers) as pool:
            yield from pool.imap_unordered(_forked_job, order)
    finally:
        _FORKED_JOBS = []


def scatter_modes(Phi: np.ndarray, cols: np.ndarray, V: sp.spmatrix, Phi_c: np.ndarray) -> None:
    """``Phi[:, cols] = V Φ_χ`` for a parity basis V: each row of V has at most one entry (a DOF
    lies in one orbit, and a class has one basis vector per orbit), so this is a scaled row gather,
    done by a compiled kernel (NumPy's fancy-indexed column store took ≈ 1 s per GB)."""
    Vr = sp.csr_matrix(V)
    counts = np.diff(Vr.indptr)
    if np.any(counts > 1):
        raise ValueError("not a parity basis: a row has more than one entry")
    rows = np.full(Vr.shape[0], -1, dtype=np.int64)
    scale = np.zeros(Vr.shape[0])
    has = counts == 1
    rows[has] = Vr.indices
    scale[has] = Vr.data
    cols = np.asarray(cols, dtype=np.int64)
    if not HAVE_NUMBA:  # pragma: no cover
        Phi[:, cols] = np.where(has[:, None], scale[:, None] * Phi_c[np.maximum(rows, 0)], 0.0)
        return
    _scatter_rows(Phi, cols, rows, scale, np.ascontiguousarray(Phi_c))


@njit(cache=True, parallel=True)
def _scatter_rows(Phi, cols, rows, scale, Phi_c):  # pragma: no cover - compiled
    m = cols.size
    for i in prange(Phi.shape[0]):
        r = rows[i]
        if r < 0:
            for j in range(m):
                Phi[i, cols[j]] = 0.0
        else:
            s = scale[i]
            for j in range(m):
                Phi[i, cols[j]] = s * Phi_c[r, j]
