"""Stress maps on the shell mesh (paper Figs. 9–11 layout).

References: geometry — the six triangles of a quad8 element (through its mid-side nodes) tile the
element exactly (their areas sum to the rectangle's area, closed form) and no triangle joins two
panels; one PNG per quantity, as the paper's Figs. 9, 10 and 11."""

from __future__ import annotations

import numpy as np

from slabtrack.fe.mesh import structured_quad8
from slabtrack.stress.maps import MapGeometry, save_map_figures


def _two_panels():
    a = structured_quad8(np.linspace(0.0, 2.0, 5), np.linspace(-1.0, 1.0, 3))
    b = structured_quad8(np.linspace(2.0, 4.0, 5), np.linspace(-1.0, 1.0, 3))
    xy = np.concatenate([a.nodes, b.nodes])
    cells = np.concatenate([a.elements, b.elements + a.nodes.shape[0]])
    panel = np.concatenate([np.zeros(a.nodes.shape[0], int), np.ones(b.nodes.shape[0], int)])
    return MapGeometry(xy=xy, cells=cells, point_panel=panel, seat_x=np.array([0.5, 1.5, 2.5, 3.5]),
                       rail_y=np.array([-0.75, 0.75]))


def test_quad8_triangles_tile_the_elements_and_stay_in_their_panel():
    g = _two_panels()
    pts = np.arange(g.xy.shape[0])
    tris = g.triangles(pts)
    assert tris.shape == (6 * g.cells.shape[0], 3)
    p = g.xy[tris]
    d1, d2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    assert abs(area.sum() - 8.0) < 1e-12  # 4 m × 2 m
    assert np.all(area > 0)
    assert np.all(g.point_panel[tris] == g.point_panel[tris[:, :1]])


def test_maps_written_one_per_quantity(tmp_path):
    g = _two_panels()
    x, y = g.xy.T
    fields = {"max_Mxx": 1e3 * (1 + x), "max_Myy": 2e3 * (1 + y ** 2), "max_sigma1": 1e6 * (1 + x * y)}
    paths = save_map_figures(g, fields, tmp_path)
    assert [p.name for p in paths] == ["fig9_max_Mxx.png", "fig10_max_Myy.png", "fig11_max_sigma1.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)
