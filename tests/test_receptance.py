"""Rail receptances (docs/modal.md, Receptances; docs/verification.md F7, F8).

References: F7 — modal superposition with all modes equals the direct solve (K − ω²M + iωC)⁻¹
(10⁻⁸); F8 — point receptance of the §9.3 track at x = 9.28 m, 1.942·10⁻⁸, 1.414·10⁻⁸,
5.548·10⁻⁹, 8.114·10⁻¹⁰ m/N at 50/100/300/1000 Hz (two independent implementations, 10⁻³)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.config.modal import ModalConfig
from slabtrack.fe.track2d import build_regression_track2d
from slabtrack.modal import modal_basis
from slabtrack.modal.receptance import receptance_direct, receptance_modal, write_receptance

pytestmark = pytest.mark.usefixtures("one_blas_thread")

F8_F = np.array([50.0, 100.0, 300.0, 1000.0])
F8_H = np.array([1.942e-8, 1.414e-8, 5.548e-9, 8.114e-10])


@pytest.fixture(scope="module")
def track():
    return build_regression_track2d()


@pytest.fixture(scope="module")
def all_modes(track, tmp_path_factory):
    # Shared on-disk cache with test_modal_complex (same key): solved once per session.
    cache = tmp_path_factory.getbasetemp() / "modal-cache-2d"
    return modal_basis(track, ModalConfig(all_modes=True, cache_dir=str(cache)), cache=True)


def test_f8_direct(track):
    H = receptance_direct(track, 9.28, 9.28, F8_F)
    assert np.abs(H) == pytest.approx(F8_H, rel=1e-3)


@pytest.mark.parametrize("x_force", [9.28, 12.1])
def test_f7_modal_equals_direct(track, all_modes, x_force):
    """F7: point and transfer FRF, all 1272 complex modes vs direct solve, 10⁻⁸ relative."""
    f = np.array([5.0, 50.0, 61.0, 300.0, 943.0, 1000.0, 2500.0])
    Hd = receptance_direct(track, 9.28, x_force, f)
    Hm = receptance_modal(all_modes, 9.28, x_force, f)
    assert np.max(np.abs(Hm - Hd) / np.abs(Hd)) < 1e-8


def test_f8_modal_all_modes(all_modes):
    assert np.abs(receptance_modal(all_modes, 9.28, 9.28, F8_F)) == pytest.approx(F8_H, rel=1e-3)


def test_static_correction_reduces_truncation_error(track):
    """Residual flexibility (docs/modal.md, Complex modes) makes the truncated basis match the direct solve at low frequency."""
    f = np.array([10.0, 50.0, 100.0])
    basis = modal_basis(track, ModalConfig(static_correction=True), cache=False)
    Hd = receptance_direct(track, 9.28, 9.28, f)
    e0 = np.abs(receptance_modal(basis, 9.28, 9.28, f) / Hd - 1)
    e1 = np.abs(receptance_modal(basis, 9.28, 9.28, f, static_correction=True, model=track) / Hd - 1)
    assert np.all(e1 < 0.05 * e0)
    assert e1[0] < 1e-4


def test_write_csv_png(tmp_path, track, all_modes):
    f = np.geomspace(10, 1000, 12)
    csv, png = write_receptance(tmp_path, f, {"modal": receptance_modal(all_modes, 9.28, 9.28, f)})
    data = np.loadtxt(csv, delimiter=",", skiprows=1, comments="#")
    assert data.shape == (12, 5)
    assert png.stat().st_size > 1000


@pytest.mark.slow
def test_2d_and_3d_receptance_trends():
    """Cross-check between models (docs/modal.md, 2D track models): the 2D beam variant (half track, one rail) and the 3D
    shell model (0.22 m mesh, both rails loaded in phase) give rail receptances at a seat in the shell
    zone of the same size (within a factor 1.6) and the same trend: falling from 50 to 300 Hz, with
    the rail-on-pad behaviour dominating above a few hundred Hz.  Direct solves, no modal truncation."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    from slabtrack.config import load_config
    from slabtrack.fe.track2d import build_track2d
    from slabtrack.fe.track3d import build_track3d
    from slabtrack.modal.receptance import rail_point_vector

    cfg = load_config(None, {"track": {"mesh": {"element_size": 0.22}}})
    m2 = build_track2d(cfg)
    m3 = build_track3d(cfg)
    x = (60 + 0.5) * 0.65  # a seat at the track centre (shell zone of the 3D model)
    f = np.array([50.0, 100.0, 300.0])
    H2 = np.abs(receptance_direct(m2, x, x, f))
    n0 = rail_point_vector(m3, x, 0)
    n1 = rail_point_vector(m3, x, 1)
    load = (n0 + n1).toarray().ravel().astype(complex)
    H3 = []
    for fr in f:
        w = 2 * np.pi * fr
        A = sp.csc_matrix(m3.K - w * w * m3.M + 1j * w * m3.C)
        u = sla.splu(A).solve(load)
        H3.append(abs((n0 @ u)[0]))
    H3 = np.array(H3)
    assert np.all(H3 / H2 > 1 / 1.6) and np.all(H3 / H2 < 1.6), (H2, H3)
    assert H2[0] > H2[2] and H3[0] > H3[2]
