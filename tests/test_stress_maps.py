"""Stress maps on the shell mesh (paper Figs. 9–11 layout).

References: geometry — the six triangles of a quad8 element (through its mid-side nodes) tile the
element exactly (their areas sum to the rectangle's area, closed form) and no triangle joins two
panels; one PNG per quantity, as the paper's Figs. 9, 10 and 11. The figure API (docs/api.md): a
``StressField`` draws its three maps into given axes and returns their figure, writes only when given a
path, and never switches the matplotlib backend; the map's marked maximum is the field's maximum
(the closed-form field's largest value at a node)."""

from __future__ import annotations

import numpy as np
import pytest

from slabtrack.fe.mesh import structured_quad8
from slabtrack.stress.field import StressField
from slabtrack.stress.maps import MapGeometry, save_map_figures
from slabtrack.stress.superposition import Maxima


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


def _field() -> StressField:
    """A StressField on the two-panel mesh with closed-form maxima (SI: N·m/m, Pa)."""
    g = _two_panels()
    x, y = g.xy.T
    n = x.size
    zero = np.zeros(n)
    m = Maxima(max_Mxx=1e3 * (1 + x), min_Mxx=-zero, max_Myy=2e3 * (1 + y ** 2), min_Myy=zero,
               max_sigma1=1e6 * (1 + x * y), face_sigma1=np.zeros(n, int), t_max_Mxx=zero, t_max_Myy=zero,
               t_max_sigma1=zero, n_steps=1, flops=0.0)
    xyz = np.column_stack([x, y, zero])
    return StressField(points_kind="nodes", xyz=xyz, point_panel=g.point_panel, thickness=np.full(n, 0.2),
                       cells=g.cells, maxima=m, seat_x=g.seat_x, rail_y=g.rail_y)


def test_stress_field_maps_draw_into_given_axes_without_writing(tmp_path, monkeypatch):
    import matplotlib
    from matplotlib.figure import Figure

    backend = matplotlib.get_backend()
    monkeypatch.chdir(tmp_path)
    f = _field()
    fig = Figure()
    axes = fig.subplots(3, 1)
    assert f.plot_maps(axes=axes) is fig
    assert all(ax.collections for ax in axes)  # a filled contour in each
    # the starred maximum of Fig. 9 is the field's maximum: M_xx = 1 kN·m/m × (1 + 4) at x = 4 m
    assert "maximum 5 kNm/m" in axes[0].get_title()
    assert not list(tmp_path.iterdir())  # nothing written without a path
    with pytest.raises(ValueError, match="axes: 3 axes needed"):
        f.plot_maps(axes=axes[:2])
    assert matplotlib.get_backend() == backend


def test_stress_field_maps_write_only_when_given_a_path(tmp_path):
    from matplotlib.figure import Figure

    f = _field()
    fig = f.plot_maps(tmp_path / "maps.png")
    assert isinstance(fig, Figure) and (tmp_path / "maps.png").read_bytes()[:4] == b"\x89PNG"
    paths = f.save_maps(tmp_path / "figs")
    assert [p.name for p in paths] == ["fig9_max_Mxx.png", "fig10_max_Myy.png", "fig11_max_sigma1.png"]
    with pytest.warns(DeprecationWarning, match="save_maps"):
        assert isinstance(f.plot_maps(tmp_path / "old"), Figure)  # the earlier plot_maps(folder)
    assert sorted(p.name for p in (tmp_path / "old").iterdir()) == sorted(p.name for p in paths)
