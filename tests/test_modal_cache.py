"""Modal-basis cache (docs/modal.md, Cache): hit on identical inputs, miss on any changed input or option, atomic
files, corrupt files treated as a miss.  Reference: the property itself (identical arrays on a hit;
a changed input gives a different, freshly solved basis)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config import load_config
from slabtrack.config.modal import ModalConfig
from slabtrack.fe.track2d import build_track2d
from slabtrack.modal import modal_basis

pytestmark = pytest.mark.usefixtures("one_blas_thread")


def _cfg(**track):
    return load_config(None, {"track": {"layout": {"n_seats": 16}, **track}})


def test_hit_and_miss(tmp_path):
    opts = ModalConfig(cache_dir=str(tmp_path), fmax=600.0)
    m = build_track2d(_cfg())
    b1 = modal_basis(m, opts)
    assert b1.meta["cache_hit"] is False
    b2 = modal_basis(build_track2d(_cfg()), opts)
    assert b2.meta["cache_hit"] is True
    assert np.array_equal(b1.lam, b2.lam) and np.array_equal(b1.rail_shapes, b2.rail_shapes)
    assert np.array_equal(b1.projection, b2.projection) and np.array_equal(b1.real_dofs, b2.real_dofs)
    # A changed model input (pad stiffness) misses and gives a different basis.
    b3 = modal_basis(build_track2d(_cfg(pad={"stiffness": 40e6})), opts)
    assert b3.meta["cache_hit"] is False
    assert not np.allclose(b3.lam[:5], b1.lam[:5])
    # A changed option that alters the result misses.
    b4 = modal_basis(m, ModalConfig(cache_dir=str(tmp_path), fmax=500.0))
    assert b4.meta["cache_hit"] is False
    # A changed design misses.
    b5 = modal_basis(build_track2d(load_config(None, {"design": {"t1": 0.2}, "track": {"layout": {"n_seats": 16}}})), opts)
    assert b5.meta["cache_hit"] is False
    files = sorted(tmp_path.glob("modal-*.npz"))
    assert len(files) == 4
    assert not list(tmp_path.glob("*.tmp"))


def test_changed_matrix_without_input_change_misses(tmp_path):
    """The key fingerprints K, C, M too: a modified matrix with the same ``inputs`` misses."""
    import dataclasses

    opts = ModalConfig(cache_dir=str(tmp_path), fmax=400.0)
    m = build_track2d(_cfg())
    modal_basis(m, opts)
    m2 = dataclasses.replace(m, C=m.C * 1.1)
    assert modal_basis(m2, opts).meta["cache_hit"] is False


def test_corrupt_file_is_a_miss(tmp_path):
    opts = ModalConfig(cache_dir=str(tmp_path), fmax=400.0)
    m = build_track2d(_cfg())
    modal_basis(m, opts)
    (f,) = tmp_path.glob("modal-*.npz")
    f.write_bytes(b"not a zip file")
    b = modal_basis(m, opts)
    assert b.meta["cache_hit"] is False
    assert modal_basis(m, opts).meta["cache_hit"] is True


def test_keep_dofs_extras_hook_and_cache(tmp_path):
    """``keep_dofs`` rows of Φ and the ``extras`` hook output are kept and cached; ``shapes_at`` gives
    Φ[dofs] Z, which for rail DOFs equals ``rail_shapes`` (consistency of the two stored forms)."""
    opts = ModalConfig(cache_dir=str(tmp_path), fmax=400.0)
    m = build_track2d(_cfg())
    panel_w = m.parts.beams["panel"].w_dofs[5:9]
    calls = []

    def hook(real):
        calls.append(1)
        return {"omega2_copy": real.omega2.copy()}

    b1 = modal_basis(m, opts, keep_dofs=panel_w, extras=hook, extras_key="test-hook-v1")
    rail = m.rails[0]
    assert np.allclose(b1.shapes_at(rail.w_dofs[3:6]), b1.rail_shapes[0, 3:6, 0, :])
    assert b1.shapes_at(panel_w).shape == (4, b1.n_modes)
    assert np.allclose(np.sqrt(b1.extras["omega2_copy"]) / (2 * np.pi), b1.real_frequencies_hz)
    b2 = modal_basis(m, opts, keep_dofs=panel_w, extras=hook, extras_key="test-hook-v1")
    assert b2.meta["cache_hit"] is True and len(calls) == 1
    assert np.array_equal(b2.extras["omega2_copy"], b1.extras["omega2_copy"])
    # Another hook key is another basis.
    b3 = modal_basis(m, opts, keep_dofs=panel_w, extras=hook, extras_key="test-hook-v2")
    assert b3.meta["cache_hit"] is False
