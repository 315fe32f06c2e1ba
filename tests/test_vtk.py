"""VTK export (docs/fe_model.md).  References: round trip through meshio's own reader (an independent
parser of the written XML), the documented frame change (z down → Z up), and the point/cell counts
of the model's ``parts``."""

from __future__ import annotations

import json

import meshio
import numpy as np
import pytest

from slabtrack.cli import main
from slabtrack.config import load_config
from slabtrack.fe.track3d import build_track3d
from slabtrack.io import vtk

SMALL = {"track": {"layout": {"n_seats": 24, "shell_panels": 1}, "mesh": {"element_size": 0.4}}}
TOML = """
[track.layout]
n_seats = 16
shell_panels = 1
[track.mesh]
element_size = 1.3
rail_elements_per_bay = 2
"""


@pytest.fixture(scope="module")
def model():
    return build_track3d(load_config(None, SMALL))


def test_mesh_round_trip(model, tmp_path):
    """Reference: meshio reads back the points and cells; counts follow ``parts``."""
    path = vtk.write_mesh(tmp_path / "m.vtu", model)
    mesh = meshio.read(path)
    sh, bm, rl = model.parts.shell, model.parts.beams, model.parts.rails
    assert mesh.points.shape[0] == sh.nodes.shape[0] + bm.nodes.shape[0] + 2 * rl.x.size
    types = [c.type for c in mesh.cells]
    assert "quad8" in types and "line" in types
    quad = [c.data for c in mesh.cells if c.type == "quad8"][0]
    assert quad.shape == sh.elements.shape
    parts = np.concatenate(mesh.cell_data["part"])
    assert set(np.unique(parts)) == {0, 1, 2, 3, 4}
    # frame change: Z = −z, so the panel mid-surface (z = −t1/2) is at Z = +t1/2
    n_pe = sh.n_panel_elements
    assert np.allclose(mesh.points[quad[:n_pe].ravel(), 2], 0.19 / 2)


def test_mode_field_and_time_series(model, tmp_path):
    """Reference: a uniform downward translation w = 1 (reduced DOFs, MPC slaves following through T)
    appears as displacement (0, 0, −1) in the Z-up VTK frame at every point with a w DOF."""
    w = np.zeros(model.n_dofs)
    red = -np.ones(model.parts.dofs.n_full_dofs, dtype=np.int64)
    red[model.parts.dofs.retained] = np.arange(model.n_dofs)
    for d in (model.parts.shell.node_dofs[:, 2], model.parts.beams.node_dofs[:, 2],
              model.parts.rails.node_dofs[..., 0].ravel()):
        r = red[d]
        w[r[r >= 0]] = 1.0
    path = vtk.write_modes(tmp_path / "modes.vtu", model, np.stack([w, 2 * w], axis=1), labels=["a", "b"])
    mesh = meshio.read(path)
    u = mesh.point_data["mode_a"]
    n_sh = model.parts.shell.nodes.shape[0]
    assert np.allclose(u[:n_sh], [0.0, 0.0, -1.0])
    assert np.allclose(mesh.point_data["mode_b"], u)  # each mode scaled to max |u| = 1
    pvd = vtk.write_time_series(tmp_path / "ts", model, np.array([0.0, 1e-3]), np.stack([w, -w], axis=1))
    text = pvd.read_text()
    assert text.count("<DataSet") == 2 and (tmp_path / "ts" / "track_0001.vtu").exists()
    last = meshio.read(tmp_path / "ts" / "track_0001.vtu")
    assert np.allclose(last.point_data["displacement"][:n_sh], [0.0, 0.0, 1.0])


def test_cli_export_vtk_with_modes(tmp_path, capsys):
    """Reference: CLI contract — JSON summary, files written; the exported mode frequencies are the
    lowest eigenvalues of (K, M) (checked against scipy's dense solver on the same matrices)."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(TOML)
    code = main(["export-vtk", "--out", str(tmp_path / "out"), "--config", str(cfg), "--modes", "1,3", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["modes"] == [1, 3] and len(out["files"]) == 2
    mesh = meshio.read(tmp_path / "out" / "track_modes.vtu")
    assert {"mode_1", "mode_3"} <= set(mesh.point_data)
    import scipy.linalg as sl

    m = build_track3d(load_config(cfg))
    ev = sl.eigh(m.K.toarray(), m.M.toarray(), eigvals_only=True, subset_by_index=[0, 2])
    f = np.sqrt(ev) / (2 * np.pi)
    assert out["frequencies_hz"] == pytest.approx([f[0], f[2]], rel=1e-8)


def test_cli_bad_modes(capsys):
    assert main(["export-vtk", "--out", "/tmp/never", "--modes", "a,b"]) == 2
    assert capsys.readouterr().err.startswith("error: --modes")
