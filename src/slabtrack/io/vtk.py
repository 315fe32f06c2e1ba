"""VTK (``.vtu``) export of the 3D track mesh, mode shapes and displacement time series for ParaView
(the mesh and chosen mode shapes, for ParaView; docs/fe_model.md).

The model frame has z downward (``fe.track3d``); ParaView expects z up, so the files use
X = x, Y = −y, Z = −z (still right-handed) and displacement vectors (u, −v, −w).  Rails (which
carry only w) are drawn 0.2 m above the panel top (a display offset, not a model dimension).

Cells: ``quad8`` for the shells (the shell8 node order is VTK_QUADRATIC_QUAD's), ``line`` for the
panel/roadbed beams and for the rails.  Cell data ``part``: 0 panel shell, 1 roadbed shell,
2 panel beam, 3 roadbed beam, 4 rail; ``thickness`` for the shells (0 elsewhere); ``k_f`` the bed
modulus under each roadbed element, N/m³, the integration-weighted mean over the element's Gauss
points (3 × 3 on a shell, 6 along × the lateral section rule on a beam: the points the stiffness is
assembled with, docs/fe_model.md "Non-uniform support"), NaN on the other cells; ``void`` 1 where any
of those Gauss points lies in a void of ``track.foundation.voids`` (0 elsewhere).  A uniform bed gives
the constant ``track.foundation.stiffness``.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from slabtrack.fe.elements import shell8
from slabtrack.fe.elements.beam import GAUSS6_W, GAUSS6_XI
from slabtrack.fe.foundation import section_points
from slabtrack.fe.model import TrackModel
from slabtrack.io.atomic import write_atomic, write_text_atomic

RAIL_DISPLAY_HEIGHT = 0.2  # m above the panel top face, display only

PART_CODES = {"panel_shell": 0, "roadbed_shell": 1, "panel_beam": 2, "roadbed_beam": 3, "rail": 4}


def _points_and_maps(model: TrackModel) -> tuple[np.ndarray, list, dict, np.ndarray]:
    """Points (model frame), cell blocks, cell data, and the (n_points, 3) full-DOF map of (u, v, w)
    (−1 where the point has no such DOF)."""
    parts = model.parts3d
    if parts is None:
        raise ValueError("VTK output needs a 3D track model (fe.track3d)")
    pts, dof_map, cells = [], [], []
    part_data, thick_data = [], []
    off = 0
    shell = parts.shell
    if shell is not None:
        n = shell.nodes.shape[0]
        pts.append(shell.nodes)
        dof_map.append(shell.node_dofs[:, 0:3])
        cells.append(("quad8", shell.elements + off))
        part_data.append(np.where(shell.is_panel, PART_CODES["panel_shell"], PART_CODES["roadbed_shell"]))
        thick_data.append(np.asarray(shell.thickness, dtype=float))
        off += n
    beams = parts.beams
    if beams.nodes.shape[0]:
        n = beams.nodes.shape[0]
        pts.append(beams.nodes)
        dof_map.append(beams.node_dofs[:, 0:3])
        cells.append(("line", beams.elements + off))
        part_data.append(np.where(beams.is_panel, PART_CODES["panel_beam"], PART_CODES["roadbed_beam"]))
        thick_data.append(np.zeros(beams.elements.shape[0]))
        off += n
    rails = parts.rails
    t_p = float(model.inputs.get("panel", {}).get("t", 0.2))
    z_rail = -t_p - RAIL_DISPLAY_HEIGHT
    for r, y in enumerate(rails.y):
        x = rails.x
        n = x.size
        pts.append(np.column_stack([x, np.full(n, y), np.full(n, z_rail)]))
        dm = -np.ones((n, 3), dtype=np.int64)
        dm[:, 2] = rails.node_dofs[r, :, 0]
        dof_map.append(dm)
        ids = off + np.arange(n)
        cells.append(("line", np.stack([ids[:-1], ids[1:]], axis=1)))
        part_data.append(np.full(n - 1, PART_CODES["rail"]))
        thick_data.append(np.zeros(n - 1))
        off += n
    cell_data = {"part": [p.astype(np.int32) for p in part_data], "thickness": thick_data,
                 **_bed_cell_data(model, part_data)}
    return np.concatenate(pts), cells, cell_data, np.concatenate(dof_map)


def _bed_at(model: TrackModel, x: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean k_f (N/m³) and void flag per element of Gauss points ``x``, ``y`` (n_el, n_p) m
    with weights ``w`` (n_el, n_p)."""
    support = model.parts3d.foundation
    if support is None:  # uniform bed: the builders' constant modulus, exactly (no averaging round-off)
        k0 = float(model.inputs["track"]["foundation"]["stiffness"])
        return np.full(x.shape[0], k0), np.zeros(x.shape[0], dtype=np.int32)
    k, _ = support.at(x, y)
    void = support.in_void(x, y) >= 0
    return np.sum(k * w, axis=1) / np.sum(w, axis=1), void.any(axis=1).astype(np.int32)


def _bed_cell_data(model: TrackModel, part_data: list[np.ndarray]) -> dict[str, list[np.ndarray]]:
    """Cell data ``k_f`` and ``void`` per block of ``part_data`` (module doc)."""
    parts = model.parts3d
    k_blocks = [np.full(p.size, np.nan) for p in part_data]
    v_blocks = [np.zeros(p.size, dtype=np.int32) for p in part_data]
    b = 0
    if parts.shell is not None:
        sh = parts.shell
        road = np.flatnonzero(~sh.is_panel)
        if road.size:
            pts, _, wdet = shell8.gauss3_points(sh.nodes[sh.elements[road]][..., :2])
            k_blocks[b][road], v_blocks[b][road] = _bed_at(model, pts[..., 0], pts[..., 1], wdet)
        b += 1
    bm = parts.beams
    if bm.nodes.shape[0]:
        road = np.flatnonzero(~bm.is_panel)
        if road.size:
            x0, x1 = bm.nodes[bm.elements[road, 0], 0], bm.nodes[bm.elements[road, 1], 0]
            ys, wy = section_points(float(model.inputs["design"]["w2"]))
            xg = x0[:, None] + (x1 - x0)[:, None] * GAUSS6_XI[None, :]  # (e, 6)
            X = np.repeat(xg, ys.size, axis=1)
            Y = np.tile(ys, (road.size, GAUSS6_XI.size))
            W = np.repeat((x1 - x0)[:, None] * GAUSS6_W[None, :], ys.size, axis=1) * np.tile(wy, GAUSS6_XI.size)
            k_blocks[b][road], v_blocks[b][road] = _bed_at(model, X, Y, W)
    return {"k_f": k_blocks, "void": v_blocks}


def _to_vtk_frame(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out[..., 1:] *= -1.0
    return out


def displacement_field(model: TrackModel, q_reduced: np.ndarray) -> np.ndarray:
    """Point displacements (n_points, 3[, n_vectors]) in the VTK frame from reduced DOF vectors
    (n_dofs,) or (n_dofs, n_vectors); complex input gives its real part."""
    _, _, _, dmap = _points_and_maps(model)
    q = np.real(np.asarray(q_reduced))
    full = model.T @ q if model.T is not None else q
    vals = full[np.maximum(dmap, 0)]
    mask = (dmap < 0).reshape(dmap.shape + (1,) * (vals.ndim - 2))
    vals = np.where(mask, 0.0, vals)
    sign = np.array([1.0, -1.0, -1.0]).reshape((1, 3) + (1,) * (vals.ndim - 2))
    return vals * sign


def track_mesh(model: TrackModel, point_data: dict[str, np.ndarray] | None = None) -> meshio.Mesh:
    """The mesh of a 3D track model as a ``meshio.Mesh`` (VTK frame)."""
    pts, cells, cell_data, _ = _points_and_maps(model)
    return meshio.Mesh(_to_vtk_frame(pts), cells, point_data=point_data or {}, cell_data=cell_data)


def _write_vtu(path: Path, mesh: meshio.Mesh) -> Path:
    return write_atomic(path, lambda p: meshio.write(p, mesh, file_format="vtu"))


def write_mesh(path: str | Path, model: TrackModel) -> Path:
    """Write the bare mesh (with cell data ``part``, ``thickness``, ``k_f`` and ``void``) to ``path`` (.vtu)."""
    return _write_vtu(Path(path), track_mesh(model))


def write_modes(
    path: str | Path, model: TrackModel, modes: np.ndarray, labels: list[str] | None = None, scale: float = 1.0
) -> Path:
    """One ``.vtu`` with a point vector ``mode_<label>`` per column of ``modes`` (n_dofs, k), each
    scaled to max |displacement| = ``scale`` (ParaView: Warp By Vector)."""
    U = displacement_field(model, np.atleast_2d(np.asarray(modes).T).T)
    labels = labels or [str(i + 1) for i in range(U.shape[-1])]
    data = {}
    for j, lab in enumerate(labels):
        u = U[..., j]
        m = np.abs(u).max()
        data[f"mode_{lab}"] = u * (scale / m if m > 0 else 1.0)
    return _write_vtu(Path(path), track_mesh(model, data))


def write_time_series(
    directory: str | Path, model: TrackModel, times: np.ndarray, q_reduced: np.ndarray, stem: str = "track",
    fields: dict[str, np.ndarray] | None = None,
) -> Path:
    """A ParaView time series: ``<stem>_<k>.vtu`` per time step with point vector ``displacement``
    (from ``q_reduced`` (n_dofs, n_t)) and optional extra point fields (n_points[, …], n_t), plus the
    collection ``<stem>.pvd``.  Returns the .pvd path."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    times = np.asarray(times, dtype=float)
    q = np.asarray(q_reduced)
    if q.ndim != 2 or q.shape[1] != times.size:
        raise ValueError(f"q_reduced must be (n_dofs, {times.size}), got {q.shape}")
    U = displacement_field(model, q)
    names = []
    width = max(4, len(str(times.size - 1)))
    for k in range(times.size):  # one file per time step (I/O, not element work)
        data = {"displacement": U[..., k]}
        for name, f in (fields or {}).items():
            data[name] = np.asarray(f)[..., k]
        name = f"{stem}_{k:0{width}d}.vtu"
        _write_vtu(directory / name, track_mesh(model, data))
        names.append(name)
    return write_pvd(directory / f"{stem}.pvd", names, times)


def write_pvd(path: str | Path, files: list[str], times) -> Path:
    """A ParaView collection (``.pvd``) of ``files`` (names relative to ``path``) at ``times``."""
    rows = [f'    <DataSet timestep="{float(t):.9g}" part="0" file={quoteattr(f)}/>'
            for f, t in zip(files, times, strict=True)]
    pvd = "\n".join(
        ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
         "  <Collection>", *rows, "  </Collection>", "</VTKFile>", ""]
    )
    return write_text_atomic(Path(path), pvd)


def write_point_field(
    path: str | Path, points: np.ndarray, cells: np.ndarray | None, point_data: dict[str, np.ndarray]
) -> Path:
    """Write a field on shell points (model frame, z down) as ``.vtu`` in the VTK frame.

    ``cells`` (n, 8) are quad8 in the shell8 node order (= VTK_QUADRATIC_QUAD), (n, 4) quads, or
    ``None`` for a vertex cloud (e.g. Gauss points)."""
    pts = _to_vtk_frame(np.asarray(points, dtype=float))
    if cells is None or len(cells) == 0:
        blocks = [("vertex", np.arange(pts.shape[0])[:, None])]
    else:
        conn = np.asarray(cells, dtype=np.int64)
        blocks = [("quad8" if conn.shape[1] == 8 else "quad", conn)]
    data = {k: np.asarray(v, dtype=float) for k, v in point_data.items()}
    return _write_vtu(Path(path), meshio.Mesh(pts, blocks, point_data=data))
