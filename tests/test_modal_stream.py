"""Streamed, memory-lean modal bases (slabtrack.modal.stream, the lean parity-class path of
slabtrack.modal.solve.modal_basis).

References:
* the assembled full basis of our own code (``modal.keep_full = true``: Φ is formed and kept): the
  streamed outputs of a linear per-mode operator must equal the operator applied to that Φ, and the
  kept rows its rows (same solve, so to round-off);
* plain NumPy indexing for the block writer, the assembler and the mapped row reader.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from slabtrack.config import load_config
from slabtrack.fe.track3d import build_track3d
from slabtrack.modal.solve import modal_basis
from slabtrack.modal.stream import ModeOperator, assemble, stream_part, take_rows

LAYOUT = {"n_seats": 24, "seats_per_panel": 3, "shell_panels": 4}

pytestmark = pytest.mark.usefixtures("one_blas_thread")


@pytest.mark.parametrize("on_disk", [False, True])
def test_stream_and_assemble_equal_the_direct_product(tmp_path, on_disk):
    """Column blocks of Φ through a linear operator, written mode-major per part and assembled in
    the global mode order (in memory and on disk) = the operator applied to the whole Φ."""
    rng = np.random.default_rng(3)
    n, m1, m2 = 50, 23, 17
    Phi1, Phi2 = rng.standard_normal((n, m1)), rng.standard_normal((n, m2))
    L = rng.standard_normal((4, 3, n))
    op = ModeOperator(shapes={"y": (4, 3)}, dtype=np.dtype(np.float64),
                      apply=lambda B: {"y": np.einsum("abn,nk->abk", L, B)}, block=5)
    pos = rng.permutation(m1 + m2)
    sink = tmp_path if on_disk else None
    p1 = stream_part(op, lambda a, b: Phi1[:, a:b], m1, sink)["y"]
    p2 = stream_part(op, lambda a, b: Phi2[:, a:b], m2, sink)["y"]
    out = assemble([(p1, pos[:m1]), (p2, pos[m1:])], (4, 3), m1 + m2, np.dtype(np.float64),
                   tmp_path / "y.npy" if on_disk else None)
    Phi = np.empty((n, m1 + m2))
    Phi[:, pos[:m1]], Phi[:, pos[m1:]] = Phi1, Phi2
    assert isinstance(out, np.memmap) == on_disk
    assert np.allclose(out, np.einsum("abn,nk->abk", L, Phi), rtol=0, atol=1e-12)
    rows = np.array([3, 0, 2])
    assert np.array_equal(take_rows(out, rows), np.asarray(out)[rows])


@pytest.fixture(scope="module")
def track():
    cfg = load_config(None, {"track": {"layout": LAYOUT, "mesh": {"element_size": 0.5}},
                             "modal": {"fmax": 150.0}})
    return cfg, build_track3d(cfg)


def test_lean_symmetric_basis_equals_the_full_basis(track, tmp_path):
    """Parity-class solve, streamed (Φ never formed; outputs on disk, mapped) vs the same solve with
    ``keep_full`` (Φ assembled and kept): identical eigenvalues, rail shapes, kept rows and operator
    outputs; the side files round-trip the cache and a missing one is a miss."""
    cfg, m = track
    rng = np.random.default_rng(0)
    L = sp.random(30, m.n_dofs, density=0.01, random_state=1, format="csr")
    op = ModeOperator(shapes={"probe": (30,)}, dtype=np.dtype(np.float64), apply=lambda B: {"probe": L @ B})
    keep = rng.choice(m.n_dofs, 7, replace=False)
    lean_cfg = cfg.modal.model_copy(update={"cache_dir": str(tmp_path / "lean")})
    full_cfg = cfg.modal.model_copy(update={"cache_dir": str(tmp_path / "full"), "keep_full": True})
    lean = modal_basis(m, lean_cfg, keep_dofs=keep, extras=op, extras_key="probe-v1")
    full = modal_basis(m, full_cfg, keep_dofs=keep, extras=op, extras_key="probe-v1")
    assert lean.meta["streamed"] and lean.full_shapes is None and lean.meta["symmetry"] is not None
    assert isinstance(lean.extras["probe"], np.memmap) and isinstance(full.full_shapes, np.memmap)
    assert lean.meta["cache_key"] != full.meta["cache_key"]  # the key names what is stored
    assert np.allclose(lean.lam, full.lam, rtol=1e-12, atol=0)
    assert np.allclose(lean.rail_shapes, full.rail_shapes, rtol=0, atol=1e-12 * np.abs(full.rail_shapes).max())
    assert np.allclose(lean.real_shapes, np.asarray(full.full_shapes)[lean.real_dofs], rtol=0, atol=1e-14)
    assert np.allclose(lean.extras["probe"], L @ np.asarray(full.full_shapes), rtol=0, atol=1e-12)
    # cache hit: mapped again, same values
    hit = modal_basis(m, lean_cfg, keep_dofs=keep, extras=op, extras_key="probe-v1")
    assert hit.meta["cache_hit"] and isinstance(hit.extras["probe"], np.memmap)
    assert np.array_equal(np.asarray(hit.extras["probe"]), np.asarray(lean.extras["probe"]))
    # a consumer never silently gets a basis lacking its rows: a lost side file is a miss
    (side,) = (tmp_path / "lean").glob("modal-*.probe.npy")
    side.unlink()
    again = modal_basis(m, lean_cfg, keep_dofs=keep, extras=op, extras_key="probe-v1")
    assert again.meta["cache_hit"] is False and np.allclose(again.extras["probe"], lean.extras["probe"])
    assert not list((tmp_path / "lean").glob("tmp-*"))  # the worker files are cleaned up


def test_keep_full_stays_out_of_run_keys():
    """``keep_full`` changes what is stored, not the result: execution-only for study run keys."""
    from slabtrack.config.modal import EXECUTION_ONLY_FIELDS

    assert "keep_full" in EXECUTION_ONLY_FIELDS
