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
from slabtrack.modal.cms import SubstructureStore, cms_modes, cuts_per_panel, track_cuts
from slabtrack.modal.complex import ComplexModes, complex_modes, merge_complex_modes, residual_flexibility
from slabtrack.modal.real import RealModes, real_modes
from slabtrack.modal.stream import ModeOperator, assemble, stream_part
from slabtrack.modal.symmetric import LeanRequest, class_workers, symmetric_real_modes, verified_symmetries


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
    extras: ModeOperator | Callable[[RealModes], dict[str, np.ndarray]] | None = None,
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
    complex_step = _complex_solver(cfg)
    dof_x = model.dof_x
    streamed = isinstance(extras, ModeOperator)
    reusing = cfg.reuse == "auto" and cache and bool(symmetry)
    sink = _sink_dir(key, cfg) if cache and (streamed or cfg.keep_full or reusing) else None
    seeding = _Seeding(model, cfg, key, options, keep, sink, f_real) if reusing else None
    # the parity classes of a CMS solve share the fixed-interface modes of equal substructures
    store = SubstructureStore.temporary() if method == "cms" and len(symmetry) > 1 else None
    solve = _real_solver(model, cfg, method, f_real, store, cuts)
    try:
        out = _solve_real_complex(model, cfg, symmetry, dof_x, solve, complex_step, keep, extras, sink,
                                  progress, progress_total, t0, seeding)
        real, cm, real_shapes, extra_arrays, full, t_real, t_complex = out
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

    def phi_of(d: np.ndarray) -> np.ndarray:
        return real_shapes[np.searchsorted(keep, d)] @ cm.Z

    shapes = _rail_shapes(model, phi_of, cm.lam.size)
    res = res_dofs = None
    if cfg.static_correction:
        res_dofs = rail_dofs(model)
        # K⁻¹ at the rail DOFs: summed from the class workers of a symmetric solve, else one factorisation
        classes = parity_classes(symmetry, dof_x) if symmetry else None
        res = residual_flexibility(model.K, res_dofs, phi_of(res_dofs), cm.lam, cm.weight, classes,
                                   static=real.meta.pop("static_flexibility", None))
    meta = _basis_meta(model, cfg, method, bool(symmetry), real, cm, f_real, (t_real, t_complex, t0), key,
                       bool(streamed and symmetry), seeding)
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


def _real_solver(
    model: TrackModel, cfg: ModalConfig, method: str, f_real: float, store: SubstructureStore | None = None,
    cuts: int = 1,
) -> Callable[..., RealModes]:
    """The real-mode solve of ``modal_basis`` (whole model or one parity class): CMS Ritz modes
    (:func:`slabtrack.modal.cms.cms_modes`, sharing substructure modes through ``store``) or exact ones
    (:func:`slabtrack.modal.real.real_modes`) up to ``f_real``."""

    def solve(K: Any, M: Any, dof_x: np.ndarray | None, progress: Any = None, progress_total: Any = None,
              flexibility_dofs: np.ndarray | None = None) -> RealModes:
        if method == "cms":
            return cms_modes(
                K, M, dof_x, track_cuts(model.parts, cuts), f_real, cfg.fmax,
                sub_f_max_hz=cfg.cms_mode_factor * cfg.fmax, modes_per_slice=cfg.modes_per_slice,
                tol=cfg.lanczos_tol, progress=progress, progress_total=progress_total, store=store,
                flexibility_dofs=flexibility_dofs,
            )
        return real_modes(
            K, M, f_real, method=method, dense_max_dofs=cfg.dense_max_dofs,
            modes_per_slice=cfg.modes_per_slice, tol=cfg.lanczos_tol, progress=progress,
            progress_total=progress_total,
        )

    solve.provides_flexibility = method == "cms"  # type: ignore[attr-defined]  (K⁻¹ at flexibility_dofs)
    return solve


def _complex_solver(cfg: ModalConfig) -> Callable[..., ComplexModes]:
    """The complex-mode step of ``modal_basis`` (:func:`slabtrack.modal.complex.complex_modes`), kept
    up to ``fmax`` (all modes with ``all_modes``)."""
    f_keep = float("inf") if cfg.all_modes else cfg.fmax

    def complex_step(real: RealModes, C: Any = None, projection: np.ndarray | None = None) -> ComplexModes:
        return complex_modes(
            real, C, f_keep, dense_max_modes=cfg.complex_dense_max_modes, per_shift=cfg.modes_per_slice,
            coverage_damping=cfg.complex_coverage_damping, decouple_tol=cfg.complex_decouple_tol,
            damping_projection=projection,
        )

    return complex_step


def _basis_meta(
    model: TrackModel, cfg: ModalConfig, method: str, symmetric: bool, real: RealModes, cm: ComplexModes,
    f_real: float, times: tuple[float, float, float], key: str, streamed: bool, seeding: _Seeding | None,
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


class _Seeding:
    """Basis reuse for one ``modal_basis`` call (:mod:`slabtrack.modal.reuse`): the nearest cached
    seed, the per-class reuse solver, and the storing of this basis's own class bases as seeds."""

    def __init__(self, model, cfg, key, options, keep, sink, f_real):
        from slabtrack.modal import reuse as ru

        self.ru, self.cfg, self.key, self.sink, self.f_real = ru, cfg, key, sink, f_real
        self.dir = cache_folder(cfg.cache_dir)
        import hashlib

        kept = hashlib.blake2b(np.ascontiguousarray(keep, dtype=np.int64).tobytes(), digest_size=16).hexdigest()
        extra = {k: v for k, v in options.items() if k != "reuse"} | {"keep": kept}
        dof_x = model.dof_x
        self.signature = ru.layout_signature(model.n_dofs, dof_x, extra)
        self.diag = ru.diagonals(model.K, model.M)
        self.seed = ru.nearest_seed(self.dir, self.signature, self.diag, exclude=key)
        self.classes: list[str] = []

    def reuse(self, Kc, Mc, name):
        if self.seed is None:
            return None, None
        seed = np.load(self.ru.seed_file(self.dir, self.seed["key"], name))
        return self.ru.reuse_modes(Kc, Mc, seed, self.f_real, self.cfg.fmax,
                                   residual_tol=self.cfg.reuse_residual_tol)

    def seed_out(self, name, Phi):
        self.ru.save_seed(self.sink / f"seed-{name}.npy", Phi)

    def settle(self):
        for f in self.sink.glob("seed-*.npy"):
            name = f.name[len("seed-") : -len(".npy")]
            os.replace(f, self.ru.seed_file(self.dir, self.key, name))
            self.classes.append(name)

    def record(self):
        if self.classes:
            self.ru.record_seed(self.dir, self.key, self.signature, self.diag, sorted(self.classes))

    def provenance(self, real_meta):
        per = {rec["name"]: rec.get("reuse") for rec in real_meta.get("classes", [])}
        return {"seed_key": None if self.seed is None else self.seed["key"],
                "seed_distance": None if self.seed is None else self.seed["distance"],
                "classes": per,
                "reused_classes": [k for k, v in per.items() if v and v.get("passed")],
                "fallback_classes": [k for k, v in per.items() if v and not v.get("passed")]}


def _solve_real_complex(model, cfg, symmetry, dof_x, solve, complex_step, keep, extras, sink, progress,
                        progress_total, t0, seeding=None):
    """Real and complex modes with the kept rows and the extras; the full Φ only where needed."""
    streamed = isinstance(extras, ModeOperator)
    full = None
    if symmetry:
        # the complex step runs per parity class, where the class was solved (module doc of
        # slabtrack.modal.symmetric): C couples no two classes, so this is the same decomposition
        workers = class_workers(cfg.workers, 2 ** len(symmetry))
        lean = None
        if not cfg.keep_full and (extras is None or streamed):
            lean = LeanRequest(keep=keep, operator=extras if streamed else None, sink=sink)
        real, per_class = symmetric_real_modes(
            model.K, model.M, symmetry, dof_x, solve, project=model.C,
            after=lambda r, Cr: complex_step(r, projection=Cr), workers=workers, progress=progress, lean=lean,
            phi_out=_full_on_disk(sink / "Phi.npy") if cfg.keep_full and sink is not None else None,
            reuse=None if seeding is None else seeding.reuse, seed_out=None if seeding is None else seeding.seed_out,
            flexibility_dofs=rail_dofs(model) if cfg.static_correction else None,
        )
        # wall time of the class stage (real modes and, inside it, each class's complex step; the
        # per-class seconds of both are in meta["symmetry"]["classes"])
        t_real = float(real.meta["time_symmetric_s"])
        cm = merge_complex_modes(per_class, real.n_modes)
        del per_class
        if lean is not None:
            got = real.meta.pop("lean")
            t_complex = time.perf_counter() - t0 - t_real
            return real, cm, got["keep_shapes"], got["outputs"], None, t_real, t_complex
    else:
        real = solve(model.K, model.M, dof_x, progress, progress_total)
        t_real = time.perf_counter() - t0
        cm = complex_step(real, model.C)
    t_complex = time.perf_counter() - t0 - t_real
    real_shapes = np.ascontiguousarray(real.Phi[keep])
    if streamed:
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
    elif cfg.keep_full and sink is not None:
        full = real.Phi
    elif cfg.keep_full:
        full = real.Phi
    return real, cm, real_shapes, extra_arrays, full, t_real, t_complex


def _full_on_disk(path: Path) -> Callable[[int, int], np.ndarray]:
    def make(n: int, m: int) -> np.ndarray:
        return np.lib.format.open_memmap(path, mode="w+", dtype=np.float64, shape=(n, m))

    return make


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
