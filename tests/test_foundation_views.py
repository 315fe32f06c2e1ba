"""The non-uniform bed where engineers look: the VTK cell data ``k_f``/``void`` and the void/zone outlines
on the stress maps (docs/fe_model.md, Non-uniform support).

References: the VTK file is read back with meshio's own reader (an independent parser of the written
XML) and compared with the moduli written in the config (the zone's and void's values, the uniform
``track.foundation.stiffness``), cell by cell from each cell's own corner coordinates; the maps are
checked on the matplotlib artists drawn (patches with their dash style and extent)."""

from __future__ import annotations

import meshio
import numpy as np
import pytest
from matplotlib.figure import Figure

from slabtrack.config import load_config
from slabtrack.fe.track3d import build_track3d
from slabtrack.io import vtk
from slabtrack.stress.maps import MapGeometry, bed_outlines, draw_map

K0 = 1.0e8  # N/m³, the uniform bed of paper Table 1 (the config default)
K_ZONE = 3.0e8  # N/m³
#: small 3D track: one shell panel (x 0…5.2 m, 0.2 m elements) and a beam-zone panel (x 5.2…10.4 m,
#: beam nodes every 0.325 m); the roadbed is 3.2 m wide
BASE = {"layout": {"n_seats": 16, "shell_panels": 1}, "mesh": {"element_size": 0.4, "rail_elements_per_bay": 2}}
#: a void on shell element edges (x 1.6…2.4 m, y ±1.3 m; corner lines at 0, ±0.433, ±0.867, ±1.3, ±1.6 m), a zone on beam nodes (x 6.5…8.45 m) and
#: one on shell element edges (x 3.6…4.4 m, the full width)
VOID = {"x_min": 1.6, "x_max": 2.4, "y_min": -1.3, "y_max": 1.3}
ZONE_BEAM = {"x_min": 6.5, "x_max": 8.45, "y_min": -1.6, "y_max": 1.6, "stiffness": K_ZONE}
ZONE_SHELL = {"x_min": 3.6, "x_max": 4.4, "y_min": -1.6, "y_max": 1.6, "stiffness": K_ZONE}


def _config(foundation: dict | None = None):
    track = dict(BASE)
    if foundation:
        track["foundation"] = foundation
    return load_config(None, {"track": track})


@pytest.fixture(scope="module")
def non_uniform():
    return build_track3d(_config({"zones": [ZONE_BEAM, ZONE_SHELL], "voids": [VOID]}))


@pytest.fixture(scope="module")
def uniform():
    return build_track3d(_config())


def _inside(lo_hi: dict, x0, x1, y0, y1) -> np.ndarray:
    tol = 1e-9
    return ((x0 >= lo_hi["x_min"] - tol) & (x1 <= lo_hi["x_max"] + tol)
            & (y0 >= lo_hi["y_min"] - tol) & (y1 <= lo_hi["y_max"] + tol))


def _read(model, tmp_path):
    mesh = meshio.read(vtk.write_mesh(tmp_path / "m.vtu", model))
    out = {}
    for i, block in enumerate(mesh.cells):
        pts = mesh.points[block.data]  # VTK frame: Y = −y
        out[block.type] = (pts[..., 0], -pts[..., 1], mesh.cell_data["part"][i],
                           mesh.cell_data["k_f"][i], mesh.cell_data["void"][i])
    return out


def test_vtk_bed_modulus_equals_the_configured_zones_and_voids(non_uniform, tmp_path):
    """Reference: the config's values — 0 in the void, 3e8 N/m³ in the zones, 1e8 N/m³ elsewhere —
    per roadbed element (its extent from the read-back corner points); NaN on non-roadbed cells."""
    blocks = _read(non_uniform, tmp_path)
    x, y, part, k, void = blocks["quad8"]
    road = part == vtk.PART_CODES["roadbed_shell"]
    x0, x1, y0, y1 = x.min(1), x.max(1), y.min(1), y.max(1)
    in_void = _inside(VOID, x0, x1, y0, y1)
    in_zone = _inside(ZONE_SHELL, x0, x1, y0, y1)
    assert in_void[road].sum() == 2 * 6 and in_zone[road].sum() == 2 * 8  # the rectangles are on element edges
    want = np.where(in_void, 0.0, np.where(in_zone, K_ZONE, K0))
    np.testing.assert_allclose(k[road], want[road], rtol=1e-12)
    np.testing.assert_array_equal(void[road], in_void[road].astype(int))
    assert np.isnan(k[~road]).all() and not void[~road].any()

    x, y, part, k, void = blocks["line"]
    road = part == vtk.PART_CODES["roadbed_beam"]
    in_zone = _inside(ZONE_BEAM, x.min(1), x.max(1), -1.6, 1.6)
    assert in_zone[road].sum() == 6
    np.testing.assert_allclose(k[road], np.where(in_zone, K_ZONE, K0)[road], rtol=1e-12)
    assert not void.any() and np.isnan(k[~road]).all()


def test_vtk_uniform_bed_is_constant(uniform, tmp_path):
    """Reference: ``track.foundation.stiffness`` (default 1e8 N/m³) on every roadbed cell, no void;
    the uniform model keeps no support object (its builder inputs, so its keys, are today's)."""
    assert uniform.parts3d.foundation is None
    for _x, _y, part, k, void in _read(uniform, tmp_path).values():
        road = np.isin(part, [vtk.PART_CODES["roadbed_shell"], vtk.PART_CODES["roadbed_beam"]])
        if road.any():
            np.testing.assert_array_equal(k[road], np.full(road.sum(), K0))
        assert not void.any()


def _geometry(voids=(), zones=()) -> MapGeometry:
    """One 4 m × 2 m panel of 2 × 2 quad8 elements (structured 5 × 5 nodes, y from −1 to 1 m)."""
    gx, gy = np.meshgrid(np.linspace(0.0, 4.0, 5), np.linspace(-1.0, 1.0, 5), indexing="ij")
    xy = np.column_stack([gx.ravel(), gy.ravel()])
    nid = np.arange(25).reshape(5, 5)
    cells = [[nid[i, j], nid[i + 2, j], nid[i + 2, j + 2], nid[i, j + 2],
              nid[i + 1, j], nid[i + 2, j + 1], nid[i + 1, j + 2], nid[i, j + 1]]
             for i in (0, 2) for j in (0, 2)]
    return MapGeometry(xy=xy, cells=np.array(cells), point_panel=np.zeros(25, dtype=int),
                       voids=tuple(voids), zones=tuple(zones))


def _bed_patches(geom: MapGeometry) -> list:
    fig = Figure()
    ax = fig.subplots()
    draw_map(ax, fig, geom, geom.xy[:, 0] + 1.0, np.arange(geom.xy.shape[0]), "test", "kNm/m")
    return [p for p in ax.patches if p.get_gid() in ("bed_void", "bed_zone")]


def test_map_outlines_a_void_and_a_zone_dashed(non_uniform):
    """Reference: the configured rectangles (void, zones) — a dashed outline each, clipped to the map
    (x 0…4 m, y ±1 m); the beam-zone panel's zone lies off this map and is not drawn."""
    voids, zones = bed_outlines(non_uniform.parts3d.foundation)
    assert voids == ((1.6, 2.4, -1.3, 1.3),)
    g = _geometry(voids, zones)
    patches = _bed_patches(g)
    assert sorted(p.get_gid() for p in patches) == ["bed_void", "bed_zone"]  # ZONE_BEAM (x ≥ 6.5 m) off the map
    void = next(p for p in patches if p.get_gid() == "bed_void")
    assert void.get_linestyle() == "--" and not void.get_fill()
    assert (void.get_x(), void.get_y(), void.get_width(), void.get_height()) == pytest.approx((1.6, -1.0, 0.8, 2.0))
    zone = next(p for p in patches if p.get_gid() == "bed_zone")  # clipped to the map: x 3.6…4 m, y ±1 m
    assert (zone.get_x(), zone.get_y(), zone.get_width(), zone.get_height()) == pytest.approx((3.6, -1.0, 0.4, 2.0))


def test_map_of_a_uniform_bed_has_no_outline(uniform):
    """Reference: a uniform bed has no voids or zones, so no bed patch and no dashed patch at all."""
    assert bed_outlines(uniform.parts3d.foundation) == ((), ())
    g = _geometry()
    assert _bed_patches(g) == []
    fig = Figure()
    ax = fig.subplots()
    draw_map(ax, fig, g, g.xy[:, 0], np.arange(25), "test", "kNm/m")
    assert all(p.get_linestyle() != "--" for p in ax.patches)


def test_stress_result_over_a_void_draws_its_outline():
    """Reference: the configured void (x 3.5…4.5 m, y −1.6…0 m) — a stress result over it carries the
    rectangle into its maps (``StressField.map_geometry``) and its Fig. 9 map draws it dashed."""
    from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
    from slabtrack.dynamics.irregularity import generate
    from slabtrack.dynamics.vehicle import build_bogie
    from slabtrack.modal import modal_basis
    from slabtrack.stress.analysis import field_from_passage
    from slabtrack.stress.recovery import shell_recovery

    void = {"x_min": 3.5, "x_max": 4.5, "y_min": -1.6, "y_max": 0.0}
    cfg = load_config(None, {
        "track": {"layout": {"n_seats": 12, "seats_per_panel": 4, "shell_panels": 1},
                  "mesh": {"element_size": 1.3, "rail_elements_per_bay": 1}, "foundation": {"voids": [void]}},
        "modal": {"method": "dense", "all_modes": True, "dense_max_dofs": 5000},
        "stress": {"maxima_method": "brute", "time_window_margin": None}})
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    basis = modal_basis(model, cfg.modal, cache=False, extras=rec.modal_extras(np.float64), extras_key=rec.extras_key)
    geo = RunGeometry(speed=250 / 3.6, x_start=1.5, duration=0.01, time_step=2e-5, eta_stride=5)
    irr = generate(cfg.irregularity, seed=1, track_class="C", speed=geo.speed, n_rails=2, scale_range=(0.0, 7.8))
    passage = simulate_modal(basis, build_bogie(cfg.vehicle), irr, geo, rail_y=[r.y for r in model.rails],
                             backend="numpy")
    f = field_from_passage(cfg, model, rec, basis, passage, frames=0)
    g = f.map_geometry()
    assert g.voids == ((3.5, 4.5, -1.6, 0.0),) and g.zones == ()
    fig = Figure()
    axes = fig.subplots(3, 1)
    f.plot_maps(axes=axes)
    drawn = [p for p in axes[0].patches if p.get_gid() == "bed_void"]
    assert len(drawn) == 1 and drawn[0].get_linestyle() == "--"
