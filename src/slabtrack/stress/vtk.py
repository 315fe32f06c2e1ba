"""Minimal VTK XML writers for the stress fields: one ``.vtu`` (unstructured grid, quadratic quads
or Gauss-point vertices) per frame and a ``.pvd`` collection for ParaView time series.

[Note] No shared VTK writer existed in ``slabtrack.io`` when this was written; this module is
self-contained (ASCII data, atomic writes) and can move to ``slabtrack.io.vtk`` later.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from slabtrack.io.atomic import write_text_atomic

VTK_VERTEX = 1
VTK_QUAD = 9
VTK_QUADRATIC_QUAD = 23


def _array(name: str, values: np.ndarray) -> str:
    v = np.asarray(values, dtype=float)
    ncomp = 1 if v.ndim == 1 else v.shape[1]
    body = " ".join(f"{x:.7g}" for x in v.ravel())
    return (f'<DataArray type="Float64" Name="{name}" NumberOfComponents="{ncomp}" format="ascii">'
            f"{body}</DataArray>")


def write_vtu(path: str | Path, points: np.ndarray, cells: np.ndarray, point_data: Mapping[str, np.ndarray]) -> Path:
    """Write an unstructured grid: ``cells`` (n, 8) quad8 (VTK_QUADRATIC_QUAD node order = shell8's),
    (n, 4) quads, or None/empty for vertices only."""
    pts = np.asarray(points, dtype=float)
    if cells is None or len(cells) == 0:
        conn = np.arange(pts.shape[0])[:, None]
        ctype = VTK_VERTEX
    else:
        conn = np.asarray(cells, dtype=np.int64)
        ctype = VTK_QUADRATIC_QUAD if conn.shape[1] == 8 else VTK_QUAD
    offsets = np.cumsum(np.full(conn.shape[0], conn.shape[1]))
    pd = "".join(_array(k, v) for k, v in point_data.items())
    text = (
        '<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">'
        f'<UnstructuredGrid><Piece NumberOfPoints="{pts.shape[0]}" NumberOfCells="{conn.shape[0]}">'
        f"<PointData>{pd}</PointData>"
        f"<Points>{_array('Points', pts)}</Points>"
        "<Cells>"
        f'<DataArray type="Int64" Name="connectivity" format="ascii">{" ".join(map(str, conn.ravel()))}</DataArray>'
        f'<DataArray type="Int64" Name="offsets" format="ascii">{" ".join(map(str, offsets))}</DataArray>'
        f'<DataArray type="UInt8" Name="types" format="ascii">{" ".join([str(ctype)] * conn.shape[0])}</DataArray>'
        "</Cells></Piece></UnstructuredGrid></VTKFile>\n"
    )
    return write_text_atomic(Path(path), text)


def write_pvd(path: str | Path, files: Sequence[str], times: Sequence[float]) -> Path:
    """ParaView collection of ``files`` (relative names) at ``times``."""
    rows = "".join(f'<DataSet timestep="{t:.9g}" part="0" file="{f}"/>' for f, t in zip(files, times, strict=True))
    text = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">'
            f"<Collection>{rows}</Collection></VTKFile>\n")
    return write_text_atomic(Path(path), text)
