"""Curling as an FE load case superposed on the dynamic stresses (slabtrack.stress.static_cases
curling_cases_for / merge_maxima, ``stress.curling``, ``dynamic_design.temperature_model``; docs/design.md,
Temperature: Bradbury bound or FE load case).

References:
* Westergaard (1926), "Analysis of stresses in concrete pavements due to variations of temperature": a
  linear temperature difference ΔT through a plate of depth t on a Winkler bed.  Far from every edge the
  plate is held flat: σ = E α ΔT / (2 (1 − ν)) at the faces (both directions).  At a long free edge the
  plate bends cylindrically across it (κ along the edge = 0, M across = 0): σ along the edge = E α ΔT / 2.
* Bradbury (1938): the finite-slab coefficient C(λ), λ = L/(√8 ℓ), ℓ = (D/k)^¼ the radius of relative
  stiffness (``codes.en16432.bradbury_coefficient``), σ_interior = E α ΔT/(2(1 − ν²)) (C_x + ν C_y),
  σ_edge = C E α ΔT / 2; for L/ℓ ≫ 1 it tends to Westergaard's values (C → 1).
* brute force: the full modal history of a passage plus each static curling field at every step, the
  maxima taken by hand, against the constant-column superposition.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from slabtrack.codes.en16432 import bradbury_coefficient, bradbury_lambda
from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.design import constraints as cons
from slabtrack.design.evaluate import FunctionEvaluator, PassageRequest, request_config
from slabtrack.design.point import Problem, evaluate_point
from slabtrack.design.search import drive
from slabtrack.errors import SlabtrackInputError
from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements import interface, shell8
from slabtrack.fe.mesh import structured_quad8
from slabtrack.fe.thermal import curling_curvature
from slabtrack.fe.track3d import build_track3d
from slabtrack.stress.recovery import principal_max, shell_recovery, surface_stresses
from slabtrack.stress.static_cases import curling_case, curling_cases_for, curling_differences

E, NU, T, ALPHA = 31e9, 0.15, 0.19, 1e-5
D = E * T**3 / (12 * (1 - NU**2))


def _graded(L: float, fine: float, band: float, coarse: float) -> np.ndarray:
    """Node lines from 0 to L: ``fine`` spacing within ``band`` of both ends (the edge boundary layer of
    width ~ℓ), ``coarse`` in between."""
    a = np.linspace(0.0, band, int(round(band / fine)) + 1)
    mid = np.linspace(band, L - band, int(round((L - 2 * band) / coarse)) + 1)
    return np.unique(np.concatenate([a, mid, L - a[::-1]]))


def test_large_panel_on_winkler_against_westergaard_and_bradbury():
    """A 12 m × 12 m weightless panel, k = 100 MN/m³ (ℓ = 0.65 m, L/ℓ = 18.4, λ = 6.5: C = 0.996), warm
    top ΔT = 15 K: bottom-face stress at the centre and along the mid-edge within 1 % of Westergaard's
    closed forms and of Bradbury's coefficients (module doc)."""
    k, L, dT = 100e6, 12.0, 15.0
    xs = _graded(L, 0.1, 1.5, 0.5)
    m = structured_quad8(xs, xs)
    conn = m.elements
    Ke, _ = shell8.shell8_matrices(m.nodes[conn], T, E, NU, 2400.0).full()
    dofs = (conn[:, :, None] * 5 + np.arange(5)).reshape(len(conn), 40)
    n = m.nodes.shape[0] * 5
    loc, Kw = interface.winkler_block(m.nodes[conn], k)
    K = assemble(Ke, dofs, n) + assemble(Kw, dofs[:, loc], n)
    kappa = curling_curvature(dT, ALPHA, T)
    f = np.zeros(n)
    np.add.at(f, dofs[:, shell8.PLATE_DOFS], shell8.initial_curvature_load(m.nodes[conn], T, E, NU, (kappa, kappa, 0.0)))
    free = np.setdiff1d(np.arange(n), np.concatenate([np.arange(0, n, 5), np.arange(1, n, 5)]))  # no membrane
    q = np.zeros(n)
    q[free] = sla.spsolve(K[free][:, free].tocsc(), f[free])
    op = shell8.resultant_operator(m.nodes[conn], T, E, NU, at="nodes")
    R = shell8.average_to_nodes(shell8.recover_resultants(op, q[dofs]), conn, m.nodes.shape[0])
    R[:, 3:6] -= shell8.initial_curvature_moments(T, E, NU, (kappa, kappa, 0.0))[0]
    bottom = surface_stresses(R, T)[:, 1]  # (σx, σy, τxy) on the bottom face
    x, y = m.nodes[:, 0], m.nodes[:, 1]
    centre = int(np.argmin((x - L / 2) ** 2 + (y - L / 2) ** 2))
    edge = int(np.argmin((x - L / 2) ** 2 + y**2))
    ell = (D / k) ** 0.25
    C = float(bradbury_coefficient(bradbury_lambda(L, ell)))
    westergaard_interior = E * ALPHA * dT / (2 * (1 - NU))
    westergaard_edge = E * ALPHA * dT / 2
    bradbury_interior = E * ALPHA * dT / (2 * (1 - NU**2)) * (C + NU * C)
    bradbury_edge = C * E * ALPHA * dT / 2
    for s in bottom[centre, :2]:
        assert s == pytest.approx(westergaard_interior, rel=1e-2)
        assert s == pytest.approx(bradbury_interior, rel=1e-2)
    assert bottom[edge, 0] == pytest.approx(westergaard_edge, rel=1e-2)
    assert bottom[edge, 0] == pytest.approx(bradbury_edge, rel=1e-2)
    assert abs(bottom[edge, 1]) < 1e-2 * westergaard_edge  # the free edge carries no normal stress


def test_track_panel_curls_against_its_slab_mat_like_bradbury():
    """The 3D track's panel (C25/30, t1 0.19 m, 5.2 m × 2.6 m) on the 3 mm slab mat (k 1 GN/m³, paper
    Table 1) over the unheated roadbed, warm top 15 K: the mat holds the panel against the roadbed, so its
    radius of relative stiffness is that of the panel on the mat, ℓ = (D/k_mat)^¼ = 0.37 m (L/ℓ = 14).
    Reference: Bradbury's interior stress with C(5.2 m/ℓ), C(2.6 m/ℓ) in the longitudinal direction, within
    1 % at the panel centre.  (Laterally the FE stress is ≈ 13 % below Bradbury's: the roadbed, 3.2 m wide
    on the soil, bends with the panel across the track, so it is no rigid base there — not asserted.)"""
    cfg = load_config(None, {"track": {"layout": {"n_seats": 24, "shell_panels": 1}, "mesh": {"element_size": 0.26}}})
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    case = curling_case(model, 15.0, ALPHA, rec)
    panel = np.flatnonzero(rec.point_panel >= 0)
    x0 = model.layout.shell_x[0]
    c = panel[np.argmin((rec.xyz[panel, 0] - x0 - model.layout.panel_length / 2) ** 2 + rec.xyz[panel, 1] ** 2)]
    sx = surface_stresses(case.resultants[c : c + 1], rec.thickness[c : c + 1])[0, 1, 0]  # bottom face
    pan = model.inputs["panel"]
    Dp = pan["E"] * pan["t"] ** 3 / (12 * (1 - pan["nu"] ** 2))
    ell = (Dp / cfg.track.slab_mat.stiffness) ** 0.25
    Cx = float(bradbury_coefficient(bradbury_lambda(model.layout.panel_length, ell)))
    Cy = float(bradbury_coefficient(bradbury_lambda(cfg.design.w1, ell)))
    bradbury = pan["E"] * ALPHA * 15.0 / (2 * (1 - pan["nu"] ** 2)) * (Cx + pan["nu"] * Cy)
    assert sx == pytest.approx(bradbury, rel=1e-2)


def test_temperature_differences_are_those_of_the_bradbury_check():
    """Reference: [static.temperature] (EN 1991-1-5 Table 6.1 ΔT_M,heat = 15 K, ΔT_M,cool = 8 K by default;
    a gradient g·t1 with load = 'gradient'); the FE case heats the panel only."""
    cfg = load_config()
    assert curling_differences(cfg, 0.19) == (15.0, -8.0)
    grad = cfg.updated({"static": {"temperature": {"load": "gradient"}}})
    assert curling_differences(grad, 0.2) == pytest.approx((90.0 * 0.2, -45.0 * 0.2))
    assert curling_differences(cfg.updated({"static": {"temperature": {"acts_on": "none"}}}), 0.19) == ()
    with pytest.raises(SlabtrackInputError, match="heats the panel only") as err:
        curling_differences(cfg.updated({"static": {"temperature": {"acts_on": "composite"}}}), 0.19)
    assert err.value.field == "static.temperature.acts_on"


def test_bad_temperature_model_is_refused():
    with pytest.raises(SlabtrackInputError) as err:
        load_config(None, {"dynamic_design": {"temperature_model": "westergaard"}})
    assert err.value.field == "dynamic_design.temperature_model"
    with pytest.raises(SlabtrackInputError) as err:
        load_config(None, {"stress": {"curling": "yes"}})
    assert err.value.field == "stress.curling"


def test_composite_curling_refused_before_any_work():
    from slabtrack.stress.analysis import stress_analysis

    cfg = load_config(None, {"stress": {"curling": True}, "static": {"temperature": {"acts_on": "composite"}}})
    with pytest.raises(SlabtrackInputError, match="heats the panel only"):
        stress_analysis(cfg)  # raises before the modal basis


def test_new_fields_are_key_neutral():
    """Reference: tests/test_stable_keys.py (the dumped default config hashes the run keys): at their
    defaults the two fields are left out of the dump; set, they are written."""
    d = SlabtrackConfig().model_dump(mode="json")
    assert "curling" not in d["stress"] and "temperature_model" not in d["dynamic_design"]
    set_ = load_config(None, {"stress": {"curling": True}, "dynamic_design": {"temperature_model": "fe"}})
    d = set_.model_dump(mode="json")
    assert d["stress"]["curling"] is True and d["dynamic_design"]["temperature_model"] == "fe"


TINY = {"track": {"layout": {"n_seats": 12, "seats_per_panel": 4, "shell_panels": 1},
                  "mesh": {"element_size": 1.3, "rail_elements_per_bay": 1}},
        "modal": {"method": "dense", "all_modes": True, "dense_max_dofs": 5000},
        "stress": {"maxima_method": "brute", "time_window_margin": None, "precision": "float64"}}


def test_curling_superposition_equals_brute_force():
    """Reference: the brute-force maxima of (full modal history + static curling field) at every step,
    for the warm-top and the cool-top case, enveloped by hand point by point (module doc); with the dead
    weight on too, both static fields are added."""
    from slabtrack.dynamics.interaction import RunGeometry, simulate_modal
    from slabtrack.dynamics.irregularity import generate
    from slabtrack.dynamics.vehicle import build_bogie
    from slabtrack.modal import modal_basis
    from slabtrack.stress import superposition as sup
    from slabtrack.stress.analysis import field_from_passage
    from slabtrack.stress.static_cases import dead_weight_case

    cfg = load_config(None, TINY)
    model = build_track3d(cfg)
    rec = shell_recovery(model)
    basis = modal_basis(model, cfg.modal, cache=False, extras=rec.modal_extras(np.float64), extras_key=rec.extras_key)
    geo = RunGeometry(speed=250 / 3.6, x_start=1.5, duration=0.02, time_step=2e-5, eta_stride=5)
    irr = generate(cfg.irregularity, seed=1, track_class="C", speed=geo.speed, n_rails=2, scale_range=(0.0, 7.8))
    passage = simulate_modal(basis, build_bogie(cfg.vehicle), irr, geo, rail_y=[r.y for r in model.rails],
                             backend="numpy")
    H = sup.superpose_history(basis, passage)  # (n_t, n_pts, 6)
    alpha = cfg.static.temperature.alpha_T
    panel = rec.point_panel >= 0
    for dead_on in (False, True):
        c = cfg.updated({"stress": {"curling": True, "dead_weight": dead_on}})
        static = dead_weight_case(model, c.vehicle.gravity, rec).resultants if dead_on else 0.0
        cases = [curling_case(model, dT, alpha, rec).resultants for dT in (15.0, -8.0)]
        s1, mxx, myy_min = [], [], []
        for Rc in cases:
            Hc = H + static + Rc[None]
            s = surface_stresses(np.moveaxis(Hc, 0, -1), rec.thickness)  # (n_pts, 2 faces, 3, n_t)
            s1.append(principal_max(s[:, :, 0], s[:, :, 1], s[:, :, 2]).max(axis=(1, 2)))
            mxx.append(Hc[:, :, 3].max(axis=0))
            myy_min.append(Hc[:, :, 4].min(axis=0))
        ref_s1 = np.max(s1, axis=0)
        f = field_from_passage(c, model, rec, basis, passage, frames=0)
        scale = np.abs(ref_s1).max()
        np.testing.assert_allclose(f.maxima.max_sigma1, ref_s1, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(f.maxima.max_Mxx, np.max(mxx, axis=0), rtol=1e-9, atol=1e-9 * np.abs(H).max())
        np.testing.assert_allclose(f.maxima.min_Myy, np.min(myy_min, axis=0), rtol=1e-9, atol=1e-9 * np.abs(H).max())
        assert f.meta["curling_cases"] == ["curling_+15K", "curling_-8K"]
        # the curling share of σ_I,max: the governing case's σ_I alone on the face of the maximum
        i = np.flatnonzero(panel)[np.argmax(f.maxima.max_sigma1[panel])]
        k = int(np.argmax([v[i] for v in s1]))
        sc = surface_stresses(cases[k][i : i + 1], rec.thickness[i : i + 1])[0, int(f.maxima.face_sigma1[i])]
        share = f.summary()["curling_share"]["principal_stress"]
        assert share == pytest.approx(float(principal_max(*sc)) / f.maxima.max_sigma1[i], rel=1e-9)
        assert 0.0 < share < 1.0
    off = field_from_passage(cfg, model, rec, basis, passage, frames=0)
    assert off.summary()["curling_share"] == dict.fromkeys(("moment_longitudinal", "moment_lateral",
                                                            "principal_stress"), 0.0)
    assert off.meta["curling_cases"] == []
    # the cases scale with ΔT (linear model): what curling_cases_for builds from one unit solve
    built = curling_cases_for(cfg.updated({"stress": {"curling": True}}), model, rec)
    np.testing.assert_allclose(built[1].resultants, cases[1], rtol=1e-9, atol=1e-9 * np.abs(cases[1]).max())


def _flat(r: PassageRequest) -> dict[str, float]:
    """A passage surrogate: σ_I = 2 MPa, moments 5 kNm/m, roadbed 0.5 MPa at every design."""
    return {"max_principal_stress_Pa": 2e6, "max_moment_longitudinal_Nm_per_m": 5e3,
            "max_moment_lateral_Nm_per_m": 5e3, "roadbed_max_principal_stress_Pa": 0.5e6}


@pytest.mark.parametrize("model", ["bradbury", "fe"])
def test_design_combination_of_the_temperature(model):
    """"bradbury" (the default, unchanged): the dynamic σ_I check adds the static method's curling stress
    (EN 16432-2-style chain, Bradbury factor) to the characteristic dynamic σ_I; "fe": adds nothing, and
    the design's passages are run with the FE curling cases (stress.curling) instead."""
    cfg = load_config(None, {"dynamic_design": {"constraints": ["dynamic_uncracked"], "realisations": 1,
                                                "fractile_factor": 0.0, "concrete_classes": ["C25/30"],
                                                "speeds_kmh": [250.0], "temperature_model": model}})
    prob = Problem.from_config(cfg)
    p = drive(evaluate_point(prob, "C25/30", 0.19, 0.26), FunctionEvaluator(_flat))
    sig_t = p.info["curling_stress_Pa"]
    assert sig_t > 0
    expected = 2e6 + (sig_t if model == "bradbury" else 0.0)
    assert p.info["dynamic_stress_Pa"] == pytest.approx(expected)
    assert p.margins["dynamic_uncracked"] == pytest.approx(1 - expected / p.info["f_ctm_fl_Pa"])
    req = PassageRequest("C25/30", 0.19, 0.26, 2.6, 3.2, 100e6, "C", 250.0, 1)
    assert request_config(cfg, req, quick=True).stress.curling is (model == "fe")
    assert cons.added_curling_stress(False, model, sig_t) == 0.0
    no_t = cfg.updated({"dynamic_design": {"temperature": False}})
    assert request_config(no_t, req, quick=True).stress.curling is False


CLI_TOML = """
[track.layout]
n_seats = 12
seats_per_panel = 4
shell_panels = 1
[track.mesh]
element_size = 2.6
rail_elements_per_bay = 1
[modal]
method = "dense"
all_modes = true
dense_max_dofs = 5000
cache_dir = "{cache}"
[simulation]
backend = "numpy"
time_step = 1e-4
[stress]
vtk_frames = 0
curling = {curling}
"""


def test_stress_json_gives_the_curling_share(tmp_path, capsys):
    """``slabtrack stress --json``: ``curling_share`` beside ``dead_weight_share`` (0 when off); with the
    curling on, the share is > 0 and σ_I,max is above the same passage's without curling (reference: that
    run; here the dynamic maximum is on the bottom face, where a warm top adds tension)."""
    import json

    from slabtrack.cli import main

    out = {}
    for curling in ("false", "true"):
        p = tmp_path / f"c_{curling}.toml"
        p.write_text(CLI_TOML.format(cache=(tmp_path / "cache").as_posix(), curling=curling))
        code = main(["stress", "--config", str(p), "--speed", "250", "--seed", "1", "--track-class", "C", "--json",
                     "--out", str(tmp_path / curling)])
        assert code == 0
        out[curling] = json.loads(capsys.readouterr().out)
    assert out["false"]["curling_share"] == dict.fromkeys(("moment_longitudinal", "moment_lateral",
                                                           "principal_stress"), 0.0)
    assert out["true"]["curling_share"]["principal_stress"] > 0
    assert out["true"]["max_principal_stress_Pa"] > out["false"]["max_principal_stress_Pa"]
