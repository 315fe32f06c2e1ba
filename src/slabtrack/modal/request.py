"""The modal contract (docs/modal.md, "The modal contract"): what a modal solve is asked for, the solvers of
one model or parity class with their declared capabilities, and the typed results of the class stage.

* :class:`ModalRequest` — built once by :func:`slabtrack.modal.solve.modal_basis` from the config and the
  caller's wishes: the cuts (fmax, the real-mode cut), the parity classes, the outputs (kept rows, static
  flexibility at given DOFs, per-mode resultants and their key, ``keep_full``) and the complex step.
* :class:`ClassSolver` — the real-mode solve of one model (the whole track or a parity class), with the
  capability ``provides_flexibility`` declared on the solver: :class:`ExactSolver` (spectrum slicing or
  LAPACK, :func:`slabtrack.modal.real.real_modes`) and :class:`CmsSolver` (Craig–Bampton,
  :func:`slabtrack.modal.cms.cms_solve`, which gives K⁻¹ at given DOFs from its substructure factorisations).
* :class:`ClassStep` — the step run on each class where it was solved (:class:`ComplexStep`: the complex
  modes from the class's projected damping), :class:`ClassSeeds` — the neighbour's class bases of basis
  reuse (:class:`slabtrack.modal.reuse.BasisSeeding`).
* :class:`ClassResult` (one class, as it leaves its worker) and :class:`ClassStage` (all classes, in the
  global mode order): real modes, the class step's outputs, kept rows, streamed outputs, static flexibility
  and timings as typed fields; :class:`~slabtrack.modal.real.RealModes` keeps only descriptive records in
  its ``meta``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from slabtrack.config.modal import ModalConfig
from slabtrack.fe.symmetry import SignedPermutation
from slabtrack.modal.cms import cms_solve
from slabtrack.modal.complex import ComplexModes, complex_modes
from slabtrack.modal.real import RealModes, SolvedModes, real_modes
from slabtrack.modal.store import SubstructureStore
from slabtrack.modal.stream import ModeOperator

#: Per-mode data computed from the assembled Φ of a small model: ``hook(real) → {name: array}``.
ModeHook = Callable[[RealModes], dict[str, np.ndarray]]


@runtime_checkable
class ClassStep(Protocol):
    """A step run on each parity class where it was solved: ``step(real, projection=Φ_χᵀ C_χ Φ_χ)`` (or on the
    whole model, ``step(real, C)``); its output is returned per class (:attr:`ClassStage.class_outputs`)."""

    def __call__(self, real: RealModes, C: sp.spmatrix | None = None,
                 projection: np.ndarray | None = None) -> Any: ...


@dataclass(frozen=True)
class ComplexStep:
    """The complex-mode step of a modal basis (:func:`slabtrack.modal.complex.complex_modes`, a_r = 1), kept
    up to ``f_keep_hz`` (Hz; infinite: all modes)."""

    f_keep_hz: float
    dense_max_modes: int
    per_shift: int
    coverage_damping: float
    decouple_tol: float

    @classmethod
    def from_config(cls, cfg: ModalConfig) -> ComplexStep:
        """The step ``config.modal`` asks for (all modes with ``all_modes``, else those below ``fmax``)."""
        return cls(float("inf") if cfg.all_modes else cfg.fmax, cfg.complex_dense_max_modes, cfg.modes_per_slice,
                   cfg.complex_coverage_damping, cfg.complex_decouple_tol)

    def __call__(self, real: RealModes, C: sp.spmatrix | None = None,
                 projection: np.ndarray | None = None) -> ComplexModes:
        return complex_modes(real, C, self.f_keep_hz, dense_max_modes=self.dense_max_modes, per_shift=self.per_shift,
                             coverage_damping=self.coverage_damping, decouple_tol=self.decouple_tol,
                             damping_projection=projection)


@dataclass(frozen=True, eq=False)
class ModalRequest:
    """What one modal solve is asked for (built once per basis by :func:`slabtrack.modal.solve.modal_basis`).

    Parameters
    ----------
    fmax : float
        Complex modes are kept below this frequency, Hz (the CMS completeness check is made there).
    f_real : float
        Real modes are computed up to this frequency, Hz (infinite: all of them).
    symmetry : tuple of SignedPermutation
        The verified reflections whose parity classes are solved one by one (empty: the whole model).
    keep : ndarray of int or None
        Reduced DOFs (ascending, unique) where the real basis is kept; given, a symmetric solve returns only
        these rows and the streamed ``resultants`` (the full Φ is never formed) unless ``keep_full``.
    flexibility_dofs : ndarray of int or None
        Reduced DOFs (ascending) where the static flexibility K⁻¹ is wanted (the static correction).
    resultants : ModeOperator or callable or None
        Per-mode outputs: a :class:`~slabtrack.modal.stream.ModeOperator` (linear in the mode shape, streamed
        per class) or a hook of the assembled Φ (small models).
    resultants_key : str or None
        Identifies the resultants (part of the cache key); required with ``resultants``.
    complex_step : ClassStep or None
        The step run on each class's modes with its projected damping (None: none).
    keep_full : bool
        Keep the full real Φ (written memory-mapped next to the cache entry)."""

    fmax: float
    f_real: float = float("inf")
    symmetry: tuple[SignedPermutation, ...] = ()
    keep: np.ndarray | None = None
    flexibility_dofs: np.ndarray | None = None
    resultants: ModeOperator | ModeHook | None = None
    resultants_key: str | None = None
    complex_step: ClassStep | None = None
    keep_full: bool = False

    def __post_init__(self) -> None:
        if self.resultants is not None and not self.resultants_key:
            raise ValueError("extras_key is required with an extras hook")

    @property
    def streamed(self) -> bool:
        """The resultants are a linear operator applied to column blocks of Φ (never the whole Φ)."""
        return isinstance(self.resultants, ModeOperator)

    @property
    def rows_only(self) -> bool:
        """A symmetric solve returns only the kept rows and the streamed outputs (no full Φ is formed)."""
        return self.keep is not None and not self.keep_full and (self.resultants is None or self.streamed)


@runtime_checkable
class ClassSolver(Protocol):
    """The real-mode solve of one model (the whole track or one parity class).

    ``provides_flexibility``: the solve also gives K⁻¹ at ``flexibility_dofs`` (declared by the solver; the
    class stage otherwise computes it in jobs of its own)."""

    @property
    def provides_flexibility(self) -> bool: ...

    def solve(self, K: sp.spmatrix, M: sp.spmatrix, dof_x: np.ndarray | None, *,
              flexibility_dofs: np.ndarray | None = None, progress: Callable[[int], None] | None = None,
              progress_total: Callable[[int], None] | None = None) -> SolvedModes: ...


@dataclass(frozen=True)
class ExactSolver:
    """All modes up to ``f_real_hz`` (Hz) by spectrum slicing or LAPACK (:func:`slabtrack.modal.real.real_modes`,
    ``method`` "auto" | "dense" | "sparse"); gives no static flexibility."""

    f_real_hz: float
    method: str = "auto"
    dense_max_dofs: int = 2000
    modes_per_slice: int = 300
    tol: float = 1e-10

    @property
    def provides_flexibility(self) -> bool:
        return False

    def solve(self, K: sp.spmatrix, M: sp.spmatrix, dof_x: np.ndarray | None, *,
              flexibility_dofs: np.ndarray | None = None, progress: Callable[[int], None] | None = None,
              progress_total: Callable[[int], None] | None = None) -> SolvedModes:
        """The real modes of (K, M); ``dof_x`` and ``flexibility_dofs`` are not used."""
        return SolvedModes(real_modes(K, M, self.f_real_hz, method=self.method, dense_max_dofs=self.dense_max_dofs,
                                      modes_per_slice=self.modes_per_slice, tol=self.tol, progress=progress,
                                      progress_total=progress_total))


@dataclass(frozen=True, eq=False)
class CmsSolver:
    """Craig–Bampton Ritz modes up to ``f_real_hz`` checked complete at ``f_check_hz`` (Hz) with the
    substructures cut at ``cuts`` (m) (:func:`slabtrack.modal.cms.cms_solve`), sharing fixed-interface modes
    through ``store``; K⁻¹ at given DOFs comes from its substructure factorisations."""

    cuts: np.ndarray
    f_real_hz: float
    f_check_hz: float
    sub_f_max_hz: float
    modes_per_slice: int = 300
    tol: float = 1e-10
    store: SubstructureStore | None = None

    @property
    def provides_flexibility(self) -> bool:
        return True

    def solve(self, K: sp.spmatrix, M: sp.spmatrix, dof_x: np.ndarray | None, *,
              flexibility_dofs: np.ndarray | None = None, progress: Callable[[int], None] | None = None,
              progress_total: Callable[[int], None] | None = None) -> SolvedModes:
        """The Ritz modes of (K, M) (``dof_x``: x of each DOF, m) and K⁻¹ at ``flexibility_dofs``."""
        return cms_solve(K, M, dof_x, self.cuts, self.f_real_hz, self.f_check_hz, sub_f_max_hz=self.sub_f_max_hz,
                         modes_per_slice=self.modes_per_slice, tol=self.tol, progress=progress,
                         progress_total=progress_total, store=self.store, flexibility_dofs=flexibility_dofs)


class ClassSeeds(Protocol):
    """Class bases of a neighbouring design for basis reuse (:class:`slabtrack.modal.reuse.BasisSeeding`)."""

    def reuse(self, K: sp.csr_matrix, M: sp.csr_matrix, name: str) -> tuple[RealModes | None, dict | None]:
        """The class basis from the seed with its certificate; (None, certificate) when it fails, (None, None)
        without a seed: the class is then solved afresh."""
        ...

    def save(self, name: str, Phi: np.ndarray) -> None:
        """Store the class basis Φ_χ as a seed for later designs."""
        ...


@dataclass(frozen=True, eq=False)
class ClassResult:
    """One parity class as it leaves its worker: eigenvalues ω² (rad²/s²), Φ_χ (None when only rows are
    returned), the class step's output, Φ at the kept rows, the parts of the streamed outputs, the class's share
    of K⁻¹ at the flexibility DOFs, and a descriptive record (name, DOFs, modes, seconds, the solver's meta)."""

    omega2: np.ndarray
    Phi: np.ndarray | None
    lambda_max: float
    output: Any
    record: dict[str, Any]
    keep_shapes: np.ndarray | None = None
    op_outputs: dict[str, Any] | None = None
    static_flexibility: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class ClassStage:
    """All parity classes in the global (ascending) mode order.

    ``real``: the modes (``Phi`` None with :attr:`ModalRequest.rows_only`), ``parity_class``: the class index of
    each mode, ``class_outputs``: (class step output, positions of the class's modes) per class (None without a
    step), ``keep_shapes``: Φ at :attr:`ModalRequest.keep` (n_keep × m, rows-only), ``outputs``: the streamed
    resultants {name: (*shape, m)}, ``static_flexibility``: K⁻¹ at the flexibility DOFs (m/N), ``time_s``: wall
    seconds of the stage."""

    real: RealModes
    parity_class: np.ndarray
    class_outputs: list[tuple[Any, np.ndarray]] | None
    keep_shapes: np.ndarray | None = None
    outputs: dict[str, np.ndarray] = field(default_factory=dict)
    static_flexibility: np.ndarray | None = None
    time_s: float = 0.0


@dataclass(frozen=True, eq=False)
class BasisParts:
    """The solved parts of a modal basis before its rail shapes are formed (:func:`slabtrack.modal.solve.modal_basis`).

    ``real``: the real modes (``Phi`` None after a rows-only class stage), ``complex``: the complex modes,
    ``real_shapes``: Φ at :attr:`ModalRequest.keep` (n_keep × n_real), ``extras``: the per-mode resultants
    {name: (*shape, n_real)}, ``full_shapes``: the full Φ with ``keep_full`` (else None),
    ``static_flexibility``: K⁻¹ at :attr:`ModalRequest.flexibility_dofs` when the class stage summed it (m/N;
    None: one factorisation forms it later), ``time_real_s`` / ``time_complex_s``: wall seconds of the real-mode
    stage and of the complex step after it."""

    real: RealModes
    complex: ComplexModes
    real_shapes: np.ndarray
    extras: dict[str, np.ndarray]
    full_shapes: np.ndarray | None
    static_flexibility: np.ndarray | None
    time_real_s: float
    time_complex_s: float
