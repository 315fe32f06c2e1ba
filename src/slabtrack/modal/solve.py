"""``modal_basis``: the one entry point from a :class:`TrackModel` to a cached :class:`ModalBasis`
(real modes → complex modes → rail shapes; docs/modal.md, Complex modes)."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.config.modal import ModalConfig
from slabtrack.errors import SlabtrackInputError, enter_stage
from slabtrack.fe.model import TrackModel, rail_section
from slabtrack.fe.symmetry import SignedPermutation, parity_classes, track3d_reflections
from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.cache import cache_folder, cache_key, load_basis, save_basis
from slabtrack.modal.cms import cuts_per_panel, track_cuts
from slabtrack.modal.complex import ComplexModes, merge_complex_modes, residual_flexibility
from slabtrack.modal.real import RealModes
from slabtrack.modal.request import (
    BasisParts,
    ClassSolver,
    CmsSolver,
    ComplexStep,
    ExactSolver,
    ModalRequest,
    ModeHook,
)
from slabtrack.modal.reuse import BasisSeeding
from slabtrack.modal.store import SubstructureStore
from slabtrack.modal.stream import ModeOperator, assemble, stream_part
from slabtrack.modal.symmetric import class_workers, symmetric_real_modes, verified_symmetries


def rail_dofs(model: TrackModel) -> np.ndarray:
    """All retained rail DOFs (w and θ of every rail node), ascending and unique."""
    d = np.concatenate([np.concatenate([r.w_dofs, r.theta_dofs]) for r in model.rails])
    return np.unique(d[d >= 0])


def rail_properties(model: TrackModel) -> tuple[float | None, float | None]:
    """(EI, κGA) of the rail (:func:`slabtrack.fe.model.rail_section`), (None, None) if unknown."""
    s = rail_section(model)
    return (s.EI, s.kappa_GA) if s is not None else (None, None)


def _rail_shapes(model: TrackModel, phi_of: Callable[[np.ndarray], np.ndarray], n_modes: int) -> np.ndarray:
    """(n_rails, n_nodes, 2, n_modes) complex φ at (w, θ); eliminated DOFs are zero."""
    n_nodes = model.rails[0].x.size
    out = np.zeros((len(model.rails), n_nodes, 2, n_modes), dtype=complex)
    for i, r in enumerate(model.rails):
        for j, d in enumerate((r.w_dofs, r.theta_dofs)):
            ok = d >= 0
            out[i, ok, j, :] = phi_of(d[ok])
    return out


def real_method(model: TrackModel, cfg: ModalConfig) -> str:
    """The real-mode method ``modal_basis`` uses: ``cfg.method``, with "auto" resolved to "cms" for
    3D tracks (substructure positions known) of at least ``cfg.cms_min_dofs`` DOFs."""
    if cfg.all_modes:
        return "dense"
    has_cuts = model.layout is not None
    if cfg.method == "cms" and not has_cuts:
        raise SlabtrackInputError("modal.method", "'cms' needs a 3D track model (panel joints to cut at)")
    if cfg.method == "auto" and has_cuts and model.n_dofs >= cfg.cms_min_dofs:
        return "cms"
    return cfg.method


def symmetry_candidates(model: TrackModel, cfg: ModalConfig) -> list[SignedPermutation]:
    """The reflections of a 3D track found from its node coordinates, not yet checked against the
    matrices (``slabtrack.fe.symmetry``); none with ``modal.symmetry = "off"`` or for 2D models."""
    if cfg.symmetry == "off" or model.parts3d is None:
        return []
    return track3d_reflections(model.parts3d, model.n_dofs)


def model_symmetries(model: TrackModel, cfg: ModalConfig) -> list[SignedPermutation]:
    """The candidate reflections that leave K, M and C invariant."""
    return verified_symmetries(symmetry_candidates(model, cfg), [model.K, model.M, model.C])


def _options(cfg: ModalConfig, method: str, symmetry: list[SignedPermutation] | None = None, cuts: int = 1) -> dict[str, Any]:
    opts = {
        "fmax": cfg.fmax,
        "real_mode_factor": cfg.real_mode_factor,
        "static_correction": cfg.static_correction,
        "method": cfg.method,
        "all_modes": cfg.all_modes,
        "complex_coverage_damping": cfg.complex_coverage_damping,
    }
    if cfg.complex_decouple_tol != ModalConfig.model_fields["complex_decouple_tol"].default:
        # The default split drops only round-off couplings (≈10⁻¹² in λ), so it keeps the cache key.
        opts["complex_decouple_tol"] = cfg.complex_decouple_tol
    if method == "cms":  # a Ritz basis: a different basis from the exact one
        opts |= {"method": "cms", "cms_mode_factor": cfg.cms_mode_factor}
        if cuts != 1:  # the effective number (automatic or given): one cut per panel keeps the earlier keys
            opts["cms_cuts_per_panel"] = cuts
    if symmetry:  # per-class CMS substructures give a different Ritz basis
        opts["symmetry"] = [g.name for g in symmetry]  # the candidates (see modal_basis)
    if cfg.keep_full:  # the key names what is stored: a basis with the full Φ is another entry
        opts["keep_full"] = True
    if cfg.reuse != "off":  # a reused basis is another (certified) basis: never confused with a fresh one
        opts["reuse"] = {"mode": cfg.reuse, "residual_tol": cfg.reuse_residual_tol}
    return opts


def modal_basis(
    model: TrackModel,
    config: ModalConfig | None = None,
    cache: bool = True,
    *,
    keep_dofs: np.ndarray | None = None,
    extras: ModeOperator | ModeHook | None = None,
    extras_key: str | None = None,
    progress: Callable[[int], None] | None = None,
    progress_total: Callable[[int], None] | None = None,
) -> ModalBasis:
    """Complex modal basis of ``model`` below ``config.fmax`` (cached on disk when ``cache``).

    Steps: real modes up to ``real_mode_factor × fmax`` (spectrum slicing or dense,
    :func:`slabtrack.modal.real.real_modes`, with Sturm and M-orthonormality checks) → projected
    complex modes (:func:`slabtrack.modal.complex.complex_modes`, a_r = 1) → rail shapes.

    Memory: the full real basis Φ (n_dofs × n_real, 201 774 × 3 529 × 8 B ≈ 5.7 GB for the 3D
    reference model) lives only during the call, and nothing else of its size is held next to it
    (the CMS expansion and the damping projection work in blocks; docs/modal.md, "Memory").  The
    basis keeps Φ at the rail DOFs plus ``keep_dofs`` (``real_dofs``/``real_shapes``) and the
    projection ``Z`` (n_real × n_modes), so a complex shape anywhere in ``real_dofs`` is
    ``real_shapes[rows] @ projection``
    (:meth:`ModalBasis.shapes_at`).  Per-mode data that needs the whole Φ (e.g. shell stress
    resultants for stress recovery) is computed by the ``extras`` hook, which receives the
    :class:`RealModes` and returns named arrays stored in ``ModalBasis.extras`` (and in the cache;
    ``extras_key`` must then identify the hook's output, it is part of the cache key).
    ``residual_flexibility`` (static correction, option) is given at the rail DOFs
    (``residual_dofs``).  ``meta`` records n_dofs, n_real, Sturm count, wall time and ``cache_hit``.

    Streamed (docs/modal.md, "Memory"): with ``extras`` a :class:`ModeOperator` (linear in the mode
    shape) and a symmetric solve, Φ is never assembled — each parity class returns only its kept
    rows and the operator's outputs, which are written to the cache folder and come back
    memory-mapped.  A plain callable ``extras(real)`` gets the assembled Φ (small models).
    ``config.keep_full``: the full Φ is kept as ``full_shapes``, written to a memory-mapped file in
    the cache (not held in memory)."""
    cfg = config if config is not None else ModalConfig()
    if extras is not None and not extras_key:
        raise ValueError("extras_key is required with an extras hook")
    enter_stage("modal basis")  # the first expensive stage: every input error comes before it
    keep = rail_dofs(model)
    if keep_dofs is not None:
        keep = np.unique(np.concatenate([keep, np.asarray(keep_dofs, dtype=np.int64).ravel()]))
    method = real_method(model, cfg)
    # The key names the candidates (cheap, from coordinates); the matrix check (≈ 3 s at the
    # reference mesh) runs only on a cache miss.  Its outcome is a function of the same inputs.
    candidates = symmetry_candidates(model, cfg)
    cuts = _cms_cuts(model, cfg, candidates) if method == "cms" else 1
    options = _options(cfg, method, candidates, cuts) | {"extras_key": extras_key}
    key = cache_key(model, options, keep)
    t0 = time.perf_counter()
    if cache:
        hit = load_basis(key, cfg.cache_dir)
        if hit is not None:
            meta = dict(hit.meta) | {"cache_hit": True, "wall_time_s": time.perf_counter() - t0}
            return _replace(hit, meta=meta)

    f_real = float("inf") if cfg.all_modes else cfg.real_mode_factor * cfg.fmax
    symmetry = verified_symmetries(candidates, [model.K, model.M, model.C]) if candidates else []
    request = ModalRequest(
        fmax=cfg.fmax, f_real=f_real, symmetry=tuple(symmetry), keep=keep,
        flexibility_dofs=rail_dofs(model) if cfg.static_correction else None, resultants=extras,
        resultants_key=extras_key, complex_step=ComplexStep.from_config(cfg), keep_full=cfg.keep_full,
    )
    reusing = cfg.reuse == "auto" and cache and bool(symmetry)
    sink = _sink_dir(key, cfg) if cache and (request.streamed or cfg.keep_full or reusing) else None
    seeding = BasisSeeding(model, cfg, key, options, keep, sink, f_real) if reusing else None
    # the parity classes of a CMS solve share the fixed-interface modes of equal substructures
    store = SubstructureStore.temporary() if method == "cms" and len(symmetry) > 1 else None
    solver = class_solver(model, cfg, method, f_real, store, cuts)
    try:
        parts = _solve_parts(model, cfg, request, solver, sink, seeding, (progress, progress_total), t0)
        extra_arrays, full = parts.extras, parts.full_shapes
        if sink is not None:  # move the streamed files into the cache under this key
            extra_arrays = {k: _settle(v, _extra_file(key, cfg, k)) for k, v in extra_arrays.items()}
            if full is not None:
                full = _settle(full, _extra_file(key, cfg, "Phi"))
        if seeding is not None:
            seeding.settle()
    finally:
        if sink is not None:
            shutil.rmtree(sink, ignore_errors=True)
        if store is not None:
            store.remove()

    real, cm, real_shapes = parts.real, parts.complex, parts.real_shapes

    def phi_of(d: np.ndarray) -> np.ndarray:
        return real_shapes[np.searchsorted(keep, d)] @ cm.Z

    shapes = _rail_shapes(model, phi_of, cm.lam.size)
    res = res_dofs = None
    if cfg.static_correction:
        res_dofs = request.flexibility_dofs
        # K⁻¹ at the rail DOFs: summed from the class workers of a symmetric solve, else one factorisation
        classes = parity_classes(symmetry, model.dof_x) if symmetry else None
        res = residual_flexibility(model.K, res_dofs, phi_of(res_dofs), cm.lam, cm.weight, classes,
                                   static=parts.static_flexibility)
    meta = _basis_meta(model, cfg, method, bool(symmetry), real, cm, f_real, (parts.time_real_s, parts.time_complex_s, t0),
                       key, bool(request.streamed and symmetry), seeding)
    basis = ModalBasis(
        lam=cm.lam, weight=cm.weight, rail_x=model.rails[0].x, rail_shapes=shapes,
        real_frequencies_hz=real.frequencies_hz, projection=cm.Z, residual_flexibility=res,
        meta=meta, real_dofs=keep, real_shapes=real_shapes, residual_dofs=res_dofs, extras=extra_arrays,
        full_shapes=full,
    )
    if cache:
        save_basis(basis, key, cfg.cache_dir)
        if seeding is not None:
            seeding.record()
    return _replace(basis, meta=meta | {"cache_hit": False})


def _cms_cuts(model: TrackModel, cfg: ModalConfig, candidates: list[SignedPermutation]) -> int:
    """CMS substructures per panel (:func:`slabtrack.modal.cms.cuts_per_panel`), sized on the models that are
    solved: the parity classes of the candidate reflections (the key names them too), else the whole track."""
    dof_xs = [c.dof_x for c in parity_classes(candidates, model.dof_x)] if candidates else [model.dof_x]
    return cuts_per_panel(model.parts, dof_xs, cfg.cms_cuts_per_panel)


def class_solver(
    model: TrackModel, cfg: ModalConfig, method: str, f_real: float, store: SubstructureStore | None = None,
    cuts: int = 1,
) -> ClassSolver:
    """The real-mode solver of ``modal_basis`` (whole model or one parity class).

    Parameters
    ----------
    model : TrackModel
        The track (its panel joints place the CMS cuts).
    cfg : ModalConfig
        ``config.modal`` (cutoffs, tolerances, slice sizes).
    method : str
        The resolved method (:func:`real_method`): "cms" gives a :class:`~slabtrack.modal.request.CmsSolver`
        (sharing substructure modes through ``store``, ``cuts`` substructures per panel), any other an
        :class:`~slabtrack.modal.request.ExactSolver` with that method.
    f_real : float
        The real-mode cut, Hz.

    Returns
    -------
    ClassSolver
        The solver, with its declared ``provides_flexibility``."""
    if method == "cms":
        return CmsSolver(track_cuts(model.parts, cuts), f_real, cfg.fmax, cfg.cms_mode_factor * cfg.fmax,
                         modes_per_slice=cfg.modes_per_slice, tol=cfg.lanczos_tol, store=store)
    return ExactSolver(f_real, method, dense_max_dofs=cfg.dense_max_dofs, modes_per_slice=cfg.modes_per_slice,
                       tol=cfg.lanczos_tol)


def _basis_meta(
    model: TrackModel, cfg: ModalConfig, method: str, symmetric: bool, real: RealModes, cm: ComplexModes,
    f_real: float, times: tuple[float, float, float], key: str, streamed: bool, seeding: BasisSeeding | None,
) -> dict[str, Any]:
    """The ``meta`` record of a freshly computed basis (``times``: real and complex seconds, start)."""
    t_real, t_complex, t0 = times
    return {
        "n_dofs": model.n_dofs,
        "n_real": real.n_modes,
        "real_fmax_hz": f_real if np.isfinite(f_real) else None,
        "fmax_hz": cfg.fmax,
        "sturm_count": real.sturm_count,
        "n_eigenvalues_below_fmax": cm.n_below,
        "real_method": real.meta.get("method"),
        "cms": _cms_meta(real.meta) if method == "cms" else None,
        "symmetry": _symmetry_meta(real.meta) if symmetric else None,
        "complex_solver": cm.info,
        "slices": real.meta.get("slices", []),
        "orthonormality_error": real.meta.get("orthonormality_error"),
        "time_real_s": t_real,
        "time_complex_s": t_complex,
        "wall_time_s": time.perf_counter() - t0,
        "rail_EI": rail_properties(model)[0],
        "rail_kappa_GA": rail_properties(model)[1],
        "cache_key": key,
        "static_correction": cfg.static_correction,
        "streamed": streamed,
        "reuse": seeding.provenance(real.meta) if seeding is not None else None,
        "keep_full": bool(cfg.keep_full),
    }


def _solve_parts(model: TrackModel, cfg: ModalConfig, request: ModalRequest, solver: ClassSolver,
                 sink: Path | None, seeding: BasisSeeding | None,
                 progress: tuple[Callable[[int], None] | None, Callable[[int], None] | None], t0: float) -> BasisParts:
    """Real and complex modes with the kept rows and the resultants; the full Φ only where needed.
    ``progress``: (per solved modes, once with the total count) callbacks of the caller."""
    keep, extras, step = request.keep, request.resultants, request.complex_step
    full = flex = None
    if request.symmetry:
        # the complex step runs per parity class, where the class was solved (module doc of
        # slabtrack.modal.symmetric): C couples no two classes, so this is the same decomposition
        workers = class_workers(cfg.workers, 2 ** len(request.symmetry))
        stage = symmetric_real_modes(model.K, model.M, model.dof_x, solver, request, C=model.C, workers=workers,
                                     progress=progress[0], seeds=seeding, sink=sink)
        # wall time of the class stage (real modes and, inside it, each class's complex step; the
        # per-class seconds of both are in meta["symmetry"]["classes"])
        real, t_real, flex = stage.real, float(stage.time_s), stage.static_flexibility
        cm = merge_complex_modes(stage.class_outputs, real.n_modes)
        if request.rows_only:
            t_complex = time.perf_counter() - t0 - t_real
            return BasisParts(real, cm, stage.keep_shapes, stage.outputs, None, flex, t_real, t_complex)
        del stage
    else:
        real = solver.solve(model.K, model.M, model.dof_x, progress=progress[0], progress_total=progress[1]).modes
        t_real = time.perf_counter() - t0
        cm = step(real, model.C)
    t_complex = time.perf_counter() - t0 - t_real
    real_shapes = np.ascontiguousarray(real.Phi[keep])
    if request.streamed:
        m = real.n_modes
        parts = {name: [(v, np.arange(m))] for name, v in
                 stream_part(extras, lambda a, b: real.Phi[:, a:b], m, None).items()}
        extra_arrays = {name: assemble(p, extras.shapes[name], m, extras.dtype,
                                       None if sink is None else sink / f"{name}.npy") for name, p in parts.items()}
    else:
        extra_arrays = extras(real) if extras is not None else {}
    if cfg.keep_full and sink is not None and not isinstance(real.Phi, np.memmap):
        path = sink / "Phi.npy"
        np.save(path, real.Phi)
        full = np.load(path, mmap_mode="r")
    elif cfg.keep_full:
        full = real.Phi
    return BasisParts(real, cm, real_shapes, extra_arrays, full, flex, t_real, t_complex)


def _sink_dir(key: str, cfg: ModalConfig) -> Path:
    """A private folder inside the cache folder (same file system: the files are moved, not copied)."""
    base = cache_folder(cfg.cache_dir)
    base.mkdir(parents=True, exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f"tmp-{key[:12]}-", dir=base))


def _extra_file(key: str, cfg: ModalConfig, name: str) -> Path:
    return cache_folder(cfg.cache_dir) / f"modal-{key}.{name}.npy"


def _settle(arr: np.ndarray, target: Path) -> np.ndarray:
    """Move a memory-mapped array's file to ``target`` and map it from there."""
    if isinstance(arr, np.memmap) and getattr(arr, "filename", None):
        src = arr.filename
        del arr
        os.replace(src, target)
        return np.load(target, mmap_mode="r")
    return arr


def _cms_meta(meta: dict[str, Any]) -> dict[str, Any]:
    """CMS figures of the whole model; for a symmetric solve the sums (counts, times) over the parity
    classes, the per-class records being in ``meta["symmetry"]``."""
    strip = ("reduced_slices", "parity_class", "classes", "slices")
    if "classes" not in meta:
        return {k: v for k, v in meta.items() if k not in strip}
    per = [rec["meta"] for rec in meta["classes"]]
    summed = ("n_substructures", "n_computed_substructures", "n_stored_substructures", "n_interface_dofs",
              "n_reduced_dofs",
              "sturm_count_check", "ritz_count_below_check", "ritz_count_max", "time_substructures_s",
              "time_reduced_s", "time_expansion_s", "time_sturm_s")
    out: dict[str, Any] = {k: sum(p[k] for p in per) for k in summed if all(k in p for p in per)}
    out["residual_max_below_check"] = max((p.get("residual_max_below_check", 0.0) for p in per), default=0.0)
    out["orthonormality_error"] = meta.get("orthonormality_error")
    out["method"] = "cms"
    return out


def _symmetry_meta(meta: dict[str, Any]) -> dict[str, Any]:
    return {
        "reflections": meta["symmetry"],
        "classes": [{k: v for k, v in rec.items() if k != "meta"}
                    | {"reduced_solver": rec["meta"].get("reduced_solver")} for rec in meta["classes"]],
        "time_s": meta.get("time_symmetric_s"),
        "workers": meta.get("workers"),
    }


def _replace(basis: ModalBasis, **changes: Any) -> ModalBasis:
    import dataclasses

    return dataclasses.replace(basis, **changes)
