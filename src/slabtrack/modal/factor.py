"""Factorisations of K − σM with their inertia (Sturm) count, for the shift-invert modal solvers.

For a shift σ, ``K − σM`` is factorised once; the same factorisation gives the Sturm count ν(σ) (the
number of eigenvalues of K φ = λ M φ below σ, Sylvester's law of inertia) and is the shift-invert
operator of the Lanczos runs of :func:`slabtrack.modal.real.sliced_modes` (docs/modal.md, Real modes).

* **SuperLU** with a symmetric ordering (``MMD_AT_PLUS_A``), ``diag_pivot_thresh = 0`` and
  ``SymmetricMode``.  When SuperLU keeps the diagonal pivots (``perm_r == perm_c``, checked every
  time) the factorisation is ``P (K − σM) Pᵀ = L U`` with ``U = D Lᵀ``, so the number of negative
  diagonal entries of U is ν(σ).
* **PARDISO** (MKL, when ``pypardiso`` is installed): real symmetric indefinite, METIS ordering,
  Bunch–Kaufman pivots; it reports the inertia itself.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from slabtrack.errors import NumericalCheckError

#: "auto" uses PARDISO (if installed) from this many DOFs on.  Measured, one thread, modes to 3000 Hz
#: of a shell-panel CMS substructure: 4 800 DOFs PARDISO 4.5 s / SuperLU 5.7 s; 19 199 DOFs 19.1 s /
#: 30.2 s (2026-12-15).  Below ≈ 4000 DOFs the substructures are solved dense anyway.
PARDISO_MIN_DOFS = 4000


def _pardiso_available() -> bool:
    try:
        import pypardiso  # noqa: F401
    except Exception:  # noqa: BLE001 - optional accelerator (MKL wheels are x86-64 only)
        return False
    return True


class _SuperLUFactor:
    """SuperLU with symmetric ordering and diagonal pivots: U = D Lᵀ, so sign(diag U) is the inertia."""

    backend = "superlu"

    def __init__(self, A: sp.csc_matrix, sigma: float):
        self.lu = sla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        if not np.array_equal(self.lu.perm_r, self.lu.perm_c):
            # An off-diagonal pivot breaks U = D Lᵀ; the sign count would not be an inertia.
            raise NumericalCheckError("sturm count", f"SuperLU left the symmetric pivot order at σ = {sigma:.6g}")
        d = self.lu.U.diagonal()
        if np.any(d == 0):
            raise NumericalCheckError("sturm count", f"singular K − σM at σ = {sigma:.6g}")
        self.nu = int(np.count_nonzero(d < 0))
        self.nnz = int(self.lu.L.nnz + self.lu.U.nnz)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(b)

    def free(self) -> None:
        self.lu = None


class _PardisoFactor:
    """MKL PARDISO, real symmetric indefinite (mtype −2, METIS ordering, Bunch–Kaufman pivots).

    The inertia is reported by PARDISO itself (iparm(22)/(23)); perturbed pivots (iparm(14) > 0) make
    the count unreliable, so the caller falls back to SuperLU for that shift."""

    backend = "pardiso"

    _template = None  # one PyPardisoSolver: its constructor searches the file system for mkl_rt

    def __init__(self, A: sp.spmatrix, sigma: float):
        import copy

        from pypardiso.pardiso_wrapper import PyPardisoSolver

        if _PardisoFactor._template is None:
            _PardisoFactor._template = PyPardisoSolver(mtype=-2)
        U = sp.triu(A, format="csr")
        U.sort_indices()
        self._U = U
        self._ia = (U.indptr + 1).astype(np.int32)
        self._ja = (U.indices + 1).astype(np.int32)
        self._s = copy.copy(_PardisoFactor._template)
        self._s.pt = np.zeros_like(self._s.pt)  # a fresh PARDISO handle and parameters
        self._s.iparm = np.zeros_like(self._s.iparm)
        self._s.perm = np.zeros(0, dtype=np.int32)
        self._call(12, np.zeros((U.shape[0], 1)))
        if int(self._s.get_iparm(14)) > 0:
            n_pert = int(self._s.get_iparm(14))
            self.free()
            raise NumericalCheckError("sturm count", f"PARDISO perturbed {n_pert} pivots at σ = {sigma:.6g}")
        self.nu = int(self._s.get_iparm(23))
        self.nnz = int(self._s.get_iparm(18))
        # Solve phase: keep the defaults PARDISO filled in, but no iterative refinement (the default
        # two steps per solve cost ≈ 3 solves, for a residual of 10⁻¹² instead of ≈ 10⁻¹⁰ — far
        # below the Lanczos tolerance) and the parallel forward/backward substitution.
        self._s.iparm[0] = 1
        self._s.iparm[7] = 0
        self._s.iparm[24] = 1

    def _call(self, phase: int, b: np.ndarray) -> np.ndarray:
        import ctypes

        s = self._s
        b = np.asfortranarray(b, dtype=float)
        x = np.zeros_like(b)
        err = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        f64 = ctypes.POINTER(ctypes.c_double)
        s._mkl_pardiso(
            s.pt.ctypes.data_as(ctypes.POINTER(s._pt_type[0])), ctypes.byref(ctypes.c_int32(1)),
            ctypes.byref(ctypes.c_int32(1)), ctypes.byref(ctypes.c_int32(-2)), ctypes.byref(ctypes.c_int32(phase)),
            ctypes.byref(ctypes.c_int32(self._U.shape[0])), self._U.data.ctypes.data_as(f64),
            self._ia.ctypes.data_as(i32), self._ja.ctypes.data_as(i32), s.perm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])), s.iparm.ctypes.data_as(i32),
            ctypes.byref(ctypes.c_int32(0)), b.ctypes.data_as(f64), x.ctypes.data_as(f64), ctypes.byref(err),
        )
        if err.value != 0:
            raise NumericalCheckError("PARDISO", f"error code {err.value} in phase {phase}")
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = self._call(33, b)
        return np.ascontiguousarray(x)

    def free(self) -> None:
        if getattr(self, "_s", None) is not None:
            try:
                self._call(-1, np.zeros((self._U.shape[0], 1)))
            finally:
                self._s = None

    def __del__(self) -> None:  # release the MKL memory with the object
        try:
            self.free()
        except Exception:  # noqa: BLE001
            pass


class ShiftFactor:
    """``K − σM`` factorised once: Sturm count ``nu`` and the solve ``(K − σM)⁻¹ x``.

    Backend: MKL PARDISO when ``pypardiso`` is installed (faster, METIS ordering, multi-threaded),
    else SuperLU; ``backend`` forces one.  A PARDISO factorisation with perturbed pivots (unreliable
    inertia) is redone with SuperLU."""

    def __init__(self, K: sp.spmatrix, M: sp.spmatrix, sigma: float, backend: str = "auto"):
        self.sigma = float(sigma)
        A = (K - self.sigma * M).tocsc()
        fac = None
        # PARDISO pays off on large models only; its thread start-up dominates tiny solves.
        use_pardiso = backend == "pardiso" or backend == "auto" and A.shape[0] >= PARDISO_MIN_DOFS
        if use_pardiso and _pardiso_available():
            try:
                fac = _PardisoFactor(A, self.sigma)
            except NumericalCheckError:
                if backend == "pardiso":
                    raise
                fac = None
        if fac is None:
            fac = _SuperLUFactor(A, self.sigma)
        self._fac = fac
        self.backend = fac.backend
        self.nu = fac.nu
        self.nnz = fac.nnz

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._fac.solve(b)

    def operator(self) -> sla.LinearOperator:
        n = self._fac_shape()
        return sla.LinearOperator((n, n), matvec=self.solve, matmat=self.solve, dtype=float)

    def _fac_shape(self) -> int:
        f = self._fac
        return f._U.shape[0] if f.backend == "pardiso" else f.lu.shape[0]

    def free(self) -> None:
        self._fac.free()


def sturm_count(K: sp.spmatrix, M: sp.spmatrix, sigma: float, backend: str = "auto") -> int:
    """Number of eigenvalues of K φ = λ M φ below ``sigma`` (inertia of K − σM, Sylvester)."""
    fac = ShiftFactor(sp.csc_matrix(K), sp.csc_matrix(M), sigma, backend)
    nu = fac.nu
    fac.free()
    return nu
