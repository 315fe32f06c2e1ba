"""The public Python API (docs/api.md): the quick-start lines run as documented, the API's examples
(doctest) hold, every public function has a numpydoc docstring, the deprecated module names warn and
still work, plots draw into a given axes without switching the backend, and the rail section comes from
the model.

References: the quick start's maximum F/P_0 is checked against the physical bound of a class C track at
250 km/h (between 1 and 2, paper Fig. 8); the rail section against the config's rail (EN 13674-1
60E1: EI = 6.4 MN·m², the value docs/fe_model.md gives); the deprecated path against the new one
(identical contact forces).
"""

from __future__ import annotations

import doctest
import inspect
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import slabtrack
from slabtrack import api

DOCS = Path(__file__).resolve().parents[1] / "docs" / "api.md"
QUICK = {"track": {"layout": {"n_seats": 48, "shell_panels": 2}}}


def _quick_start() -> str:
    text = DOCS.read_text(encoding="utf-8")
    section = text.split("## Quick start", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_quick_start_is_at_most_ten_lines_and_runs(tmp_path, monkeypatch, capsys):
    code = _quick_start()
    lines = [ln for ln in code.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    assert len(lines) <= 10, lines
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(code, str(DOCS), "exec"), ns)  # noqa: S102 — the documented lines, as a user runs them
    assert (tmp_path / "contact_force.png").stat().st_size > 1000
    ratio = float(capsys.readouterr().out.strip().splitlines()[-1])
    assert 1.0 < ratio < 2.0
    assert ns["passage"].summary()["max_contact_force_ratio"] == ratio
    ds = ns["passage"].to_dataset()
    assert ds["contact_force"].attrs["units"] == "N"


def test_api_examples_hold():
    """The ``Examples`` sections of :mod:`slabtrack.api` (doctest; the long ones are marked SKIP)."""
    res = doctest.testmod(api, optionflags=doctest.ELLIPSIS)
    assert res.attempted > 10 and res.failed == 0


@pytest.mark.parametrize("name", api.__all__)
def test_public_functions_have_numpydoc_docstrings(name):
    fn = getattr(api, name)
    doc = inspect.getdoc(fn)
    for heading in ("Parameters", "Returns", "Raises", "Examples"):
        assert f"\n{heading}\n{'-' * len(heading)}\n" in doc, (name, heading)
    params = [p for p in inspect.signature(fn).parameters if p not in ("self",)]
    section = doc.split("Parameters\n----------\n", 1)[1].split("\nReturns\n", 1)[0]
    for p in params:
        assert re.search(rf"^{p}\b", section, re.M), (name, p)


def test_top_level_re_exports_the_api():
    for name in api.__all__:
        assert getattr(slabtrack, name) is getattr(api, name)
    assert set(api.__all__) <= set(dir(slabtrack))
    with pytest.raises(AttributeError):
        slabtrack.no_such_name  # noqa: B018


def test_top_level_lists_only_what_exists():
    for name in slabtrack.__all__:
        assert hasattr(slabtrack, name), name


def test_dynamics_re_exports_its_public_names():
    import slabtrack.dynamics as dyn

    assert dyn.__all__
    for name in dyn.__all__:
        obj = getattr(dyn, name)
        assert obj.__module__.startswith("slabtrack.dynamics."), name


@pytest.mark.parametrize("old", ["vehicle", "interaction", "irregularity"])
def test_renamed_modules_warn_and_still_work(old):
    import importlib
    import sys

    sys.modules.pop(f"slabtrack.{old}", None)
    with pytest.warns(DeprecationWarning, match=f"slabtrack.dynamics.{old}"):
        mod = importlib.import_module(f"slabtrack.{old}")
    new = importlib.import_module(f"slabtrack.dynamics.{old}")
    public = [n for n in dir(new) if not n.startswith("_") and callable(getattr(new, n))]
    assert public and all(getattr(mod, n) is getattr(new, n) for n in public)


def test_no_plot_switches_the_backend():
    src = Path(slabtrack.__file__).parent
    hits = [str(p) for p in src.rglob("*.py") if "matplotlib.use(" in p.read_text(encoding="utf-8")]
    assert not hits


@pytest.fixture(scope="module")
def quick_passage():
    cfg = api.load_config(overrides=QUICK)
    track = api.build_track(cfg, model="2d")
    basis = api.modal_basis(track, cfg)
    return cfg, track, basis, api.run_passage(cfg, "C", 250 / 3.6, 1, model="2d", track_basis=(track, basis))


def test_passage_plot_draws_into_a_given_axes(quick_passage, tmp_path):
    import matplotlib

    backend = matplotlib.get_backend()
    from matplotlib.figure import Figure

    *_, p = quick_passage
    fig = Figure()
    ax = fig.subplots()
    assert p.plot(ax=ax) is fig
    assert len(ax.lines) == p.contact_force.shape[1]
    own = p.plot(tmp_path / "f.png")
    assert isinstance(own, Figure) and (tmp_path / "f.png").stat().st_size > 1000
    assert matplotlib.get_backend() == backend


def test_rail_section_comes_from_the_model(quick_passage):
    """One source: the model's ``rail_section`` (config rail), recorded in the basis; the deprecated
    ``rail_EI``/``rail_kappa_GA`` still give the same passage, with a warning."""
    from slabtrack.dynamics import simulate_modal
    from slabtrack.dynamics.irregularity import irregularity_from_config
    from slabtrack.dynamics.passage import passage_geometry, vehicle_for
    from slabtrack.fe.model import RailSection, rail_section

    cfg, track, basis, _ = quick_passage
    rs = rail_section(track, cfg)
    assert rs == RailSection(cfg.track.rail.EI, cfg.track.rail.kappa_GA)
    assert rs.EI == pytest.approx(6.4e6, rel=0.01)
    assert (basis.meta["rail_EI"], basis.meta["rail_kappa_GA"]) == (rs.EI, rs.kappa_GA)
    veh = vehicle_for(cfg, "2d")
    geo = passage_geometry(cfg, track, veh, 250 / 3.6)
    x = track.rails[0].x
    irr = irregularity_from_config(cfg.irregularity, seed=1, track_class="C", speed=250 / 3.6, n_rails=1,
                                   x_range=(float(x[0]), float(x[-1])))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = simulate_modal(basis, veh, irr, geo)
    with pytest.warns(DeprecationWarning, match="rail_section"):
        old = simulate_modal(basis, veh, irr, geo, rail_EI=rs.EI, rail_kappa_GA=rs.kappa_GA)
    np.testing.assert_array_equal(new.contact_force, old.contact_force)


def test_study_plots_accept_ax_and_return_the_figure(quick_passage, tmp_path):
    """Figs 6, 7 and 8 (static map, axle-load study, contact-force study): drawn into given axes, the
    figure returned, written only when a path is given."""
    from matplotlib.figure import Figure

    from slabtrack.dynamics.contact_study import aggregate_contact_study, contact_study_record
    from slabtrack.static.feasibility import axle_load_study, feasibility_map

    cfg, *_, p = quick_passage
    fm = feasibility_map(cfg, 17000.0, n_t1=6, n_t2=6)
    fig = Figure()
    ax = fig.subplots()
    assert fm.plot(ax=ax) is fig and ax.lines
    st = axle_load_study(cfg, (17000.0, 20000.0), classes=("C40/50",))
    fig2 = Figure()
    axes = fig2.subplots(1, 2)
    assert st.plot(ax=axes) is fig2 and axes[1].lines
    rec = contact_study_record(p, {"track_class": "C", "speed": 250 / 3.6, "seed": 1, "panel_state": "uncracked",
                                   "model": "2d", "realisation": 0})
    cs = aggregate_contact_study([rec])
    assert isinstance(cs.plot(tmp_path / "fig8.png"), Figure) and (tmp_path / "fig8.png").stat().st_size > 1000


def test_receptance_plot_draws_the_closed_form_into_given_axes(tmp_path, monkeypatch):
    """The Bode plot of a one-degree-of-freedom receptance H = 1 / (k − mω² + icω) (closed form):
    drawn into two given axes, the lines carry |H| and its phase, nothing written without a path."""
    from matplotlib.figure import Figure

    from slabtrack.modal.receptance import plot_receptance

    monkeypatch.chdir(tmp_path)
    k, m, c = 1e8, 100.0, 2e3
    f = np.geomspace(10.0, 1000.0, 50)
    w = 2 * np.pi * f
    H = 1.0 / (k - m * w ** 2 + 1j * c * w)
    fig = Figure()
    axes = fig.subplots(2, 1, sharex=True)
    assert plot_receptance(f, {"sdof": H}, axes=axes) is fig
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), np.abs(H))
    np.testing.assert_allclose(axes[1].lines[0].get_ydata(), np.degrees(np.angle(H)))
    assert not list(tmp_path.iterdir())
    own = plot_receptance(f, {"sdof": H}, path=tmp_path / "r.png")
    assert isinstance(own, Figure) and (tmp_path / "r.png").stat().st_size > 1000


def test_rc_and_design_plots_draw_into_given_axes():
    """Figs 15–17 (RC panel, paper §5.3) and the design sensitivity: drawn into given axes and their
    figure returned. The Fig. 17 line is the reference reinforcement φ20/140 of the paper (§5.3)."""
    from matplotlib.figure import Figure

    from slabtrack.design.result import ClassDesign, DesignResult
    from slabtrack.rc.parametric import min_steel_study, plot_fig15, plot_fig17, ratio_study

    cfg = api.load_config()
    fig = Figure()
    axes = fig.subplots(1, 2)
    assert plot_fig15(ratio_study(cfg), cfg, axes=axes) is fig and axes[0].lines and axes[1].lines
    with pytest.raises(ValueError, match="axes: 2 axes needed"):
        plot_fig15(ratio_study(cfg), cfg, axes=axes[:1])
    fig17 = Figure()
    axes17 = fig17.subplots(1, 2)
    assert plot_fig17(min_steel_study(cfg), cfg, axes=axes17) is fig17
    assert any("φ20/140" in ln.get_label() for ln in axes17[0].lines)
    rows = [{"kind": "bed_modulus", "bed_modulus_N_per_m3": kf, "t1_m": 0.2, "co2_total_kg_per_m": 300.0}
            for kf in (5e7, 1e8)] + [{"kind": "speed", "speed_kmh": v, "t1_m": 0.19, "co2_total_kg_per_m": 290.0}
                                      for v in (250.0, 300.0)]
    res = DesignResult([ClassDesign("C25/30", None, None, sensitivity=rows)], {})
    figd = Figure()
    axd = figd.subplots(2, 2)
    assert res.plot_sensitivity(axes=axd) is figd
    np.testing.assert_allclose(axd[0][0].lines[0].get_ydata(), [20.0, 20.0])  # t1 in cm
