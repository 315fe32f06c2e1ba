"""Bitwise check of the modal bases of the small test tracks (a refactoring guard for the modal contract).

    python benchmarks/check_modal_contract.py save     # writes /tmp/modal-ref/<case>.npz
    python benchmarks/check_modal_contract.py compare  # recomputes and compares with np.array_equal

The cases are the small tracks of tests/test_modal_*.py: the 2D track (plain, with a whole-Φ extras hook
and kept rows), the 24-seat 3D track with its two reflections solved by exact spectrum slicing and by CMS
(static flexibility from the class jobs and from the CMS partition; one and two forked workers), the
streamed lean path (kept rows + a linear per-mode operator), ``keep_full``, symmetry off, and basis reuse
from a neighbouring design.  Every array of the basis is compared, and the cache key too (it must not
move).  Run with one BLAS thread (set here) so that the two runs do the same floating-point work."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

REF = Path(os.environ.get("MODAL_REF_DIR", "/tmp/modal-ref"))
LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}
FIELDS = ("lam", "weight", "rail_x", "rail_shapes", "real_frequencies_hz", "projection", "residual_flexibility",
          "real_dofs", "real_shapes", "residual_dofs", "full_shapes")


def _arrays(basis) -> dict[str, np.ndarray]:
    out = {f: np.asarray(getattr(basis, f)) for f in FIELDS if getattr(basis, f) is not None}
    out |= {f"extras.{k}": np.asarray(v) for k, v in basis.extras.items()}
    out["cache_key"] = np.array(basis.meta["cache_key"])
    out["n_real"] = np.array(basis.meta["n_real"])
    out["sturm_count"] = np.array(basis.meta["sturm_count"])
    if basis.meta.get("reuse"):  # which classes came from the seed (a reuse that silently fell back is a change)
        out["reused_classes"] = np.array(",".join(basis.meta["reuse"]["reused_classes"]))
    return out


def cases(tmp: Path):
    """(name, basis) of every case, computed now."""
    from slabtrack.config import load_config
    from slabtrack.config.modal import ModalConfig
    from slabtrack.fe.track2d import build_track2d
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.modal.solve import modal_basis
    from slabtrack.modal.stream import ModeOperator

    m2 = build_track2d(load_config(None, {"track": {"layout": {"n_seats": 16}}}))
    yield "2d", modal_basis(m2, ModalConfig(fmax=600.0), cache=False)
    keep2 = np.arange(0, m2.n_dofs, 7)
    hook = lambda real: {"sum": real.Phi.sum(axis=0), "row3": real.Phi[3].copy()}  # noqa: E731
    yield "2d-hook", modal_basis(m2, ModalConfig(fmax=600.0, static_correction=False), cache=False,
                                 keep_dofs=keep2, extras=hook, extras_key="check-hook-v1")

    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}}})
    m3 = build_track3d(cfg)
    mc = cfg.modal
    sparse = mc.model_copy(update={"fmax": 300.0, "method": "sparse", "workers": 1})
    yield "3d-sparse-sym", modal_basis(m3, sparse, cache=False)
    yield "3d-sparse-sym-w2", modal_basis(m3, sparse.model_copy(update={"workers": 2}), cache=False)
    cms = mc.model_copy(update={"fmax": 300.0, "method": "cms", "workers": 2})
    yield "3d-cms-sym", modal_basis(m3, cms, cache=False)
    yield "3d-cms-sym-w1-nostatic", modal_basis(m3, cms.model_copy(update={"workers": 1, "static_correction": False}),
                                                cache=False)
    yield "3d-cms-off", modal_basis(m3, cms.model_copy(update={"symmetry": "off"}), cache=False)
    yield "3d-sparse-off", modal_basis(m3, sparse.model_copy(update={"symmetry": "off", "fmax": 150.0}), cache=False)

    rng = np.random.default_rng(0)
    L = sp.random(30, m3.n_dofs, density=0.01, random_state=1, format="csr")
    op = ModeOperator(shapes={"probe": (30,)}, dtype=np.dtype(np.float64), apply=lambda B: {"probe": L @ B})
    keep = rng.choice(m3.n_dofs, 7, replace=False)
    lean = mc.model_copy(update={"fmax": 150.0, "cache_dir": str(tmp / "lean")})
    yield "3d-lean", modal_basis(m3, lean, keep_dofs=keep, extras=op, extras_key="probe-v1")
    yield "3d-lean-nocache", modal_basis(m3, lean, cache=False, keep_dofs=keep, extras=op, extras_key="probe-v1")
    full = lean.model_copy(update={"cache_dir": str(tmp / "full"), "keep_full": True})
    yield "3d-keep-full", modal_basis(m3, full, keep_dofs=keep, extras=op, extras_key="probe-v1")
    yield "3d-keep-full-hook", modal_basis(m3, full.model_copy(update={"cache_dir": str(tmp / "fullhook")}),
                                           keep_dofs=keep, extras=hook, extras_key="check-hook-v1")

    reuse = mc.model_copy(update={"fmax": 150.0, "method": "cms", "reuse": "auto", "cache_dir": str(tmp / "reuse"),
                                  "workers": 1})
    modal_basis(m3, reuse)  # the seed
    m3b = build_track3d(cfg.updated({"design": {"t1": cfg.design.t1 + 0.01}}))
    yield "3d-reuse", modal_basis(m3b, reuse)


def main(mode: str) -> int:
    from slabtrack.modal.blas import blas_threads

    REF.mkdir(parents=True, exist_ok=True)
    bad = 0
    with blas_threads(1), tempfile.TemporaryDirectory() as tmp:
        for name, basis in cases(Path(tmp)):
            got = _arrays(basis)
            path = REF / f"{name}.npz"
            if mode == "save":
                np.savez(path, **got)
                print(f"saved {name}: {basis.meta['n_real']} real, {basis.lam.size} complex modes")
                continue
            with np.load(path) as ref:
                keys = sorted(set(ref.files) | set(got))
                diff = [k for k in keys if k not in ref.files or k not in got or not np.array_equal(ref[k], got[k])]
            bad += bool(diff)
            print(f"{name}: {'EQUAL' if not diff else 'DIFFERENT ' + ', '.join(diff)} ({len(keys)} arrays)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "compare"))
