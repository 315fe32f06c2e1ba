"""``[modal]``: modal-analysis options (docs/modal.md, Complex modes)."""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from slabtrack.config.base import StrictModel

#: Fields that choose where or how a basis is computed but not its result (the dense and the
#: Arnoldi complex solvers return the same eigenpairs): left out of study run keys, so changing
#: them does not invalidate completed runs.
EXECUTION_ONLY_FIELDS = ("cache_dir", "complex_dense_max_modes", "workers", "keep_full")


class ModalConfig(StrictModel):
    # options added later, at the values that reproduce the earlier bases (keys of cached bases and runs)
    NEUTRAL: ClassVar[dict[str, Any]] = {"reuse": "off", "reuse_residual_tol": 0.005}

    fmax: float = Field(default=1000.0, gt=0, description="keep complex modes with |λ|/2π below this, Hz", le=1e5, json_schema_extra={"typical": [100, 3000]})
    real_mode_factor: float = Field(default=1.5, ge=1.0, description="real modes are computed up to this × fmax", le=10)
    static_correction: bool = Field(
        default=True,
        description="add the residual flexibility of the truncated modes at the rail (contact forces; on by default "
        "since it moves max/min/std of the contact force by 2–6 % at the 1000 Hz cut, docs/dynamics.md, Modal truncation)",
    )
    cache_dir: str | None = Field(default=None, description="modal-basis cache folder; None: ~/.cache/slabtrack")
    method: Literal["auto", "dense", "sparse", "cms"] = Field(
        default="auto",
        description="real modes: dense LAPACK, sparse spectrum slicing of the whole model, Craig–Bampton "
        "component mode synthesis (3D tracks, cut at the panel joints), or auto by size",
    )
    symmetry: Literal["auto", "off"] = Field(
        default="auto",
        description="auto: solve the real modes of a mirror-symmetric 3D track one parity subspace at a time "
        "(y → −y and x → L − x, each used only if K, M and C are checked invariant; ≈ 4× less work, and the "
        "complex step splits exactly by parity); off: the whole model at once",
    )
    workers: int | None = Field(
        default=None, ge=1,
        description="processes for the parity classes of a symmetric solve (None: the usable cores; 1 inside "
        "Dask or multiprocessing workers, which may not fork)",
    )
    cms_min_dofs: int = Field(
        default=20_000, ge=1,
        description="auto: component mode synthesis for 3D tracks from this many DOFs (the 0.26 m study "
        "model of Fig. 12 has 24 666)",
    )
    cms_cuts_per_panel: int | None = Field(
        default=None, ge=1, le=8,
        description="CMS: substructures per shell panel (cut at the joints and at equal spacing between); None: "
        "automatic, panels of the solved (parity-class) model cut into parts of at most ≈ 12 000 DOFs "
        "(slabtrack.modal.cms.SUBSTRUCTURE_DOFS: 2 at the 0.11 m reference mesh, 1 at 0.22 m and coarser). Smaller "
        "substructures are solved faster but the Ritz error grows: reference mesh, class y+x+, 1 → 2 cuts, class solve "
        "57.6 s → 33.0 s, largest frequency error below fmax against the exact class spectrum 0.06 % → 0.14 % "
        "(benchmarks/RESULTS.md)",
    )
    cms_mode_factor: float = Field(
        default=3.0, ge=1.2, le=6.0,
        description="CMS: fixed-interface substructure modes up to this × fmax; frequency error at fmax "
        "≈ 1.4 % (2×), 0.4 % (3×), 0.15 % (4×) on the test track [assumption]",
    )
    all_modes: bool = Field(
        default=False, description="dense path only: keep every mode (no truncation; small models)"
    )
    dense_max_dofs: int = Field(default=2000, ge=1, description="auto: dense eigensolver up to this many DOFs")
    modes_per_slice: int = Field(default=300, ge=10, description="Lanczos modes per spectrum slice")
    complex_dense_max_modes: int = Field(
        default=5000, ge=1,
        description="complex step: dense LAPACK eig while the largest decoupled block has at most this many "
        "real modes, else Arnoldi (dense is exact and, up to here, far faster; it needs ≈ 5·(2m)²·8 B)",
    )
    complex_decouple_tol: float = Field(
        default=1e-5, ge=0, lt=1e-2,
        description="complex step: real modes whose damping coupling |C_ij|/√(C_ii C_jj) is below this are "
        "solved in separate blocks (within each parity class when modal.symmetry applies, which already splits "
        "the symmetric 3D track in four; with symmetry off the track splits in two, 4× faster; 0: one block "
        "per class) [assumption]",
    )
    complex_coverage_damping: float = Field(
        default=0.3, gt=0, le=1.0,
        description="Arnoldi path: strip depth searched, as a fraction of ω_cut (≈ max damping ratio) [assumption]",
    )
    keep_full: bool = Field(
        default=False,
        description="also keep the full real basis Φ (all DOFs; 5.7 GB at the 0.11 m reference mesh) as a "
        "memory-mapped file in the modal cache, e.g. for mode-shape output; off: only the rows the consumers "
        "need (rail DOFs, kept DOFs, per-mode stress resultants) are expanded, and Φ is never assembled",
    )
    reuse: Literal["auto", "off"] = Field(
        default="off",
        description="auto: seed the real modes of a symmetric 3D track from the nearest cached basis of the same "
        "mesh and options (Rayleigh–Ritz on its modes plus shift-invert residual vectors), certified per parity "
        "class by the Sturm count at fmax and residual norms, else solved afresh; the seed is recorded in the "
        "basis meta; off: every basis from scratch (results independent of the cache state)",
    )
    reuse_residual_tol: float = Field(
        default=0.005, gt=0, lt=1, json_schema_extra={"typical": [0.001, 0.01]},
        description="reuse certificate: largest relative energy-norm residual η = √(rᵀK⁻¹r/θ), r = Kφ − θMφ, of "
        "a Ritz pair below fmax; bounds the relative eigenvalue error (frequency error ≤ η/2; docs/modal.md)",
    )
    lanczos_tol: float = Field(default=1e-8, gt=0, lt=1e-3, description="ARPACK relative tolerance")
