"""Coupled vehicle–track simulation (docs/dynamics.md, Model; docs/verification.md, The 2D regression case): docs/verification.md V10–V12, the
moving-load closed form, modal vs our own direct Newmark, numba vs NumPy, symmetry 2D ↔ 3D bogie."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from slabtrack.config.dynamics import VehicleConfig
from slabtrack.config.modal import ModalConfig
from slabtrack.dynamics.interaction import RunGeometry, simulate_modal, static_equilibrium
from slabtrack.dynamics.irregularity import Irregularity, RailProfile
from slabtrack.dynamics.newmark import simulate_newmark
from slabtrack.dynamics.vehicle import VehicleModel, build_bogie, build_half_bogie_2d
from slabtrack.fe.assembly import assemble
from slabtrack.fe.elements.beam import rayleigh_timoshenko_matrices, shear_parameter, weighted_shape_gram
from slabtrack.fe.model import RailLine, RailSection, TrackModel
from slabtrack.fe.track2d import BeamLayer, Support, build_beam_track, build_regression_track2d
from slabtrack.io.results import read_netcdf
from slabtrack.modal.basis import ModalBasis
from slabtrack.modal.solve import modal_basis

RAIL = {"rail_section": RailSection(6.4e6, 250e6)}
V250 = 250 / 3.6
#: irregularity of the 2D regression case (docs/verification.md) (dip positive), the same for both wheels
REG_IRR = Irregularity((RailProfile.from_sines([1e-3, 0.3e-3, 0.1e-3], [10.0, 3.0, 1.3], [0.3, 1.1, 2.0]),))


def reg_geometry(h: float = 1e-5) -> RunGeometry:
    """2D regression case (docs/verification.md): bogie centre at 8.0 m at t = 0, T = 0.08 s, statistics over t > 5 ms."""
    return RunGeometry(speed=V250, x_start=8.0, duration=0.08, time_step=h, t_eval_min=5e-3)


@pytest.fixture(scope="module")
def reg_track():
    return build_regression_track2d()


@pytest.fixture(scope="module")
def reg_basis_1000(reg_track, tmp_path_factory):
    # with the residual flexibility of the truncated modes (used only by the static-correction test)
    return modal_basis(reg_track, ModalConfig(fmax=1000.0, static_correction=True,
                                              cache_dir=str(tmp_path_factory.mktemp("modal"))))


@pytest.fixture(scope="module")
def vehicle_2d():
    return build_half_bogie_2d(VehicleConfig())


def test_v10_full_fe_newmark_reference(reg_track, vehicle_2d, tmp_path):
    """V10: full FE + Newmark (β ¼, γ ½), h 1e-5, Newton on Hertz: F_max/P_0 1.3789, F_min/P_0 0.7359,
    std/P_0 0.1181 (docs/verification.md, The 2D regression case, two independent implementations; tolerance 1e-3).  Also: the start is the
    static equilibrium F = P_0 = 83.876 kN (V2) and the netCDF output carries seed and version."""
    p = simulate_newmark(reg_track, vehicle_2d, REG_IRR, reg_geometry(1e-5), seed=42, inputs={"case": "9.3"}, **RAIL)
    s = p.summary()
    assert s["max_contact_force_ratio"] == pytest.approx(1.3789, rel=1e-3)
    assert s["min_contact_force_ratio"] == pytest.approx(0.7359, rel=1e-3)
    assert s["std_contact_force_ratio"] == pytest.approx(0.1181, rel=1e-3)
    assert p.contact_force[0] == pytest.approx([83.876e3, 83.876e3], rel=1e-4)
    assert p.n_newton_failures == 0
    path = p.save(tmp_path / "reg.nc")
    ds = read_netcdf(path)
    assert ds.attrs["seed"] == 42 and "slabtrack_version" in ds.attrs
    assert ds["contact_force"].shape == p.contact_force.shape


def test_v12_modes_below_1000hz(reg_basis_1000, vehicle_2d):
    """V12: 168 eigenvalues (84 pairs) below 1000 Hz → F_max/P_0 1.3369, std/P_0 0.1159 (docs/verification.md, The 2D regression case,
    two implementations; 1e-3).  Our basis projects onto real modes ≤ 1.5 f_max (modal engineer)."""
    assert reg_basis_1000.n_modes == 84
    p = simulate_modal(reg_basis_1000, vehicle_2d, REG_IRR, reg_geometry(1e-5), **RAIL)
    s = p.summary()
    assert s["max_contact_force_ratio"] == pytest.approx(1.3369, rel=1e-3)
    assert s["std_contact_force_ratio"] == pytest.approx(0.1159, rel=1e-3)
    assert p.contact_force[0] == pytest.approx([83.876e3, 83.876e3], rel=1e-4)
    assert p.eta.shape == (p.t[:: reg_geometry().eta_stride].size, 84)


def test_v13_static_correction_1000hz(reg_track, reg_basis_1000, vehicle_2d):
    """V13: modes < 1000 Hz + static correction of the truncated modes at the contacts → 1.3615 / 0.1177
    (docs/verification.md, The 2D regression case, one implementation; 2e-3)."""
    p = simulate_modal(reg_basis_1000, vehicle_2d, REG_IRR, reg_geometry(1e-5), static_correction=True,
                       rails_dofs=reg_track.rails, **RAIL)
    s = p.summary()
    assert s["max_contact_force_ratio"] == pytest.approx(1.3615, rel=2e-3)
    assert s["std_contact_force_ratio"] == pytest.approx(0.1177, rel=2e-3)
    assert p.contact_force[0] == pytest.approx([83.876e3, 83.876e3], rel=1e-4)


@pytest.mark.slow
def test_v13_modes_below_2000hz(reg_track, vehicle_2d, tmp_path):
    """V13: modes < 2000 Hz → 1.3436 / 0.1153; with the static correction 1.3804 / 0.1181 (2e-3)."""
    basis = modal_basis(reg_track, ModalConfig(fmax=2000.0, static_correction=True, cache_dir=str(tmp_path)))
    geo = reg_geometry(1e-5)
    s = simulate_modal(basis, vehicle_2d, REG_IRR, geo, **RAIL).summary()
    assert s["max_contact_force_ratio"] == pytest.approx(1.3436, rel=2e-3)
    assert s["std_contact_force_ratio"] == pytest.approx(0.1153, rel=2e-3)
    s = simulate_modal(basis, vehicle_2d, REG_IRR, geo, static_correction=True, rails_dofs=reg_track.rails, **RAIL).summary()
    assert s["max_contact_force_ratio"] == pytest.approx(1.3804, rel=2e-3)
    assert s["std_contact_force_ratio"] == pytest.approx(0.1181, rel=2e-3)


@pytest.mark.slow
def test_v11_all_modes_equals_full_fe(reg_track, vehicle_2d, tmp_path):
    """V11: all 1272 complex eigenvalues → 1.3789 / 0.1181, max deviation from V10 0.13 kN (docs/verification.md, The 2D regression case)."""
    basis = modal_basis(reg_track, ModalConfig(all_modes=True, cache_dir=str(tmp_path)))
    geo = reg_geometry(1e-5)
    pm = simulate_modal(basis, vehicle_2d, REG_IRR, geo, **RAIL)
    pn = simulate_newmark(reg_track, vehicle_2d, REG_IRR, geo, **RAIL)
    assert pm.summary()["max_contact_force_ratio"] == pytest.approx(1.3789, rel=1e-3)
    assert pm.summary()["std_contact_force_ratio"] == pytest.approx(0.1181, rel=1e-3)
    assert np.abs(pm.contact_force - pn.contact_force).max() < 0.5e3


def test_time_step_convergence(reg_basis_1000, vehicle_2d):
    """Convergence study (docs/dynamics.md, Model: h ≤ 2e-5 s): F_max/P_0 changes by < 5e-4 from h = 2e-5 to 5e-6, and
    the differences shrink at second order (ratio of successive differences between 2.5 and 6; the
    integrator is second order: FOH exponential + trapezoidal Newmark)."""
    f = {}
    for h in (4e-5, 2e-5, 1e-5, 5e-6):
        f[h] = simulate_modal(reg_basis_1000, vehicle_2d, REG_IRR, reg_geometry(h), **RAIL).summary()["max_contact_force_ratio"]
    assert abs(f[2e-5] - f[5e-6]) < 5e-4
    d1, d2 = abs(f[4e-5] - f[2e-5]), abs(f[2e-5] - f[1e-5])
    assert 2.5 < d1 / d2 < 6.0


def _small_track() -> TrackModel:
    """A short version of the §9.3 track (12 bays, 2 rail elements per bay, ~90 DOFs)."""
    rail = BeamLayer("rail", EI=6.4e6, kappa_GA=250e6, m=60.0, m_r2=0.24)
    slab = BeamLayer.rectangle("slab", E=31e9, nu=0.15, rho=2400.0, b=1.3, h=0.26)
    return build_beam_track(n_bays=12, seat_spacing=0.65, elements_per_bay=2, rail=rail, pad_k=34e6, pad_c=5.8e3,
                            layers=[slab], interfaces=[], foundation=Support(130e6, 106.6e3), clamped=True)


def test_modal_all_modes_equals_own_newmark_small_model(vehicle_2d, tmp_path):
    """Modal (all complex modes) and our direct Newmark on the same small FE model give the same
    contact forces (two integrators of one model: max deviation < 0.2 % of P_0 at h = 1e-5)."""
    model = _small_track()
    basis = modal_basis(model, ModalConfig(all_modes=True, cache_dir=str(tmp_path)))
    geo = RunGeometry(speed=V250, x_start=2.0, duration=0.03, time_step=1e-5)
    pm = simulate_modal(basis, vehicle_2d, REG_IRR, geo, **RAIL)
    pn = simulate_newmark(model, vehicle_2d, REG_IRR, geo, **RAIL)
    P0 = vehicle_2d.static_wheel_load
    assert np.abs(pm.contact_force - pn.contact_force).max() < 2e-3 * P0
    assert np.ptp(pn.contact_force) > 0.2 * P0  # the run is dynamic, not trivially static


def test_numba_equals_numpy(reg_basis_1000, vehicle_2d):
    """The compiled kernel and the vectorised NumPy fallback give the same result (same algorithm; 1e-9)."""
    geo = RunGeometry(speed=V250, x_start=8.0, duration=4e-3, time_step=2e-5, eta_stride=3)
    a = simulate_modal(reg_basis_1000, vehicle_2d, REG_IRR, geo, backend="numba", **RAIL)
    b = simulate_modal(reg_basis_1000, vehicle_2d, REG_IRR, geo, backend="numpy", **RAIL)
    assert a.contact_force == pytest.approx(b.contact_force, rel=1e-9)
    assert a.eta == pytest.approx(b.eta, rel=1e-9, abs=1e-18)
    assert a.vehicle_x == pytest.approx(b.vehicle_x, rel=1e-9, abs=1e-15)


def test_bogie_3d_on_two_identical_tracks_equals_half_bogie(reg_basis_1000, vehicle_2d):
    """Symmetry: the 11-DOF bogie on two independent copies of the track with the same profile on both
    rails reproduces the one-rail half bogie (M_w/2, M_b/2, J_bp/2, M_0/2 per side) exactly, with no roll."""
    b = reg_basis_1000
    nm = b.n_modes
    shapes = np.zeros((2, b.rail_x.size, 2, 2 * nm), complex)
    shapes[0, :, :, :nm] = b.rail_shapes[0]
    shapes[1, :, :, nm:] = b.rail_shapes[0]
    two = ModalBasis(lam=np.concatenate([b.lam, b.lam]), weight=np.concatenate([b.weight, b.weight]),
                     rail_x=b.rail_x, rail_shapes=shapes, real_frequencies_hz=b.real_frequencies_hz)
    irr2 = Irregularity((REG_IRR.rails[0], REG_IRR.rails[0]))
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.03, time_step=2e-5)
    p3 = simulate_modal(two, build_bogie(VehicleConfig()), irr2, geo, rail_y=[0.75, -0.75], **RAIL)
    p2 = simulate_modal(b, vehicle_2d, REG_IRR, geo, **RAIL)
    F3 = p3.contact_force  # 1L, 1R, 2L, 2R
    assert F3[:, 0] == pytest.approx(F3[:, 1], rel=1e-9)
    assert F3[:, [0, 2]] == pytest.approx(p2.contact_force, rel=1e-8)
    assert np.abs(p3.vehicle_x[:, [1, 3, 5]]).max() < 1e-12


def test_contact_loss_allowed(reg_basis_1000, vehicle_2d):
    """A deep short dip (5 mm, 1 m wavelength) lifts the wheel: F = 0 somewhere, never negative, Newton
    converges at every step (Hertz with the Macaulay bracket, paper Eq. 5)."""
    irr = Irregularity((RailProfile.from_sines([5e-3], [1.0], [0.0]),))
    geo = RunGeometry(speed=V250, x_start=8.0, duration=0.03, time_step=2e-5)
    p = simulate_modal(reg_basis_1000, vehicle_2d, irr, geo, **RAIL)
    assert p.contact_force.min() == 0.0
    assert np.all(np.isfinite(p.contact_force))
    assert p.n_newton_failures == 0


def _winkler_beam(length: float, le: float, EI: float, kGA: float, m: float, k: float, c: float) -> TrackModel:
    n_el = int(round(length / le))
    x = np.arange(n_el + 1) * le
    L = np.full(n_el, le)
    Ke, Me = rayleigh_timoshenko_matrices(L, EI, kGA, m, 0.0)
    G = weighted_shape_gram(L, shear_parameter(L, EI, kGA), 1.0)
    dofs = np.stack([2 * np.arange(n_el), 2 * np.arange(n_el) + 1, 2 * np.arange(n_el) + 2, 2 * np.arange(n_el) + 3], 1)
    n = 2 * (n_el + 1)
    K = assemble(Ke + k * G, dofs, n)
    C = assemble(c * G, dofs, n)
    M = assemble(Me, dofs, n)
    keep = np.setdiff1d(np.arange(n), [0, 1, n - 2, n - 1])
    red = -np.ones(n, dtype=np.int64)
    red[keep] = np.arange(keep.size)
    sub = np.ix_(keep, keep)
    rail = RailLine(y=0.0, x=x, w_dofs=red[0::2], theta_dofs=red[1::2])
    return TrackModel(K=K[sub].tocsr(), C=C[sub].tocsr(), M=M[sub].tocsr(), rails=(rail,))


def test_moving_constant_load_on_winkler_beam():
    """Steady-state deflection under a constant load moving at V on an (Euler–Bernoulli) beam on a
    damped Winkler foundation equals the closed-form transform solution (Fryba 1972, §9):
    w(0) = (P/π) ∫₀^∞ Re[1/(EIξ⁴ − mV²ξ² + k + i c V ξ)] dξ; the undamped value is
    P/(2√k √(2√(EI k) − mV²)), which at V = 0 is Pβ/2k (0.959 mm, F5).  Tolerance 0.5 %."""
    EI, m, k = 6.4e6, 60.0, 34e6 / 0.65
    c = 0.4 * np.sqrt(k * m)  # 20 % of critical: the start transient dies out within the run
    P = 83.876e3
    model = _winkler_beam(24.0, 0.1, EI, 1e13, m, k, c)
    veh = VehicleModel(M=np.array([[10.0]]), C=np.zeros((1, 1)), K=np.zeros((1, 1)), f_ext=np.array([P]),
                       H=np.ones((1, 1)), contact_rail_side=np.zeros(1), contact_offset=np.zeros(1),
                       hertz_constant=93.7e9, dof_names=("z",), contact_names=("1",))
    V = 300.0
    geo = RunGeometry(speed=V, x_start=6.0, duration=0.04, time_step=2e-5)
    p = simulate_newmark(model, veh, Irregularity((RailProfile(np.zeros(1), np.zeros(1), np.zeros(1)),)), geo,
                         rail_section=RailSection(EI, 1e13))
    w_end = p.rail_displacement[-200:, 0].mean()

    def integrand(xi):
        return (1.0 / (EI * xi**4 - m * V**2 * xi**2 + k + 1j * c * V * xi)).real

    w_ref = P / np.pi * quad(integrand, 0, np.inf, limit=400, epsabs=0, epsrel=1e-10)[0]
    w_static = P * (k / (4 * EI)) ** 0.25 / (2 * k)
    assert w_static == pytest.approx(0.959e-3, rel=1e-3)
    assert abs(w_ref / w_static - 1) > 0.03  # the speed effect is resolved by the test
    assert w_end == pytest.approx(w_ref, rel=5e-3)
    # the wheel is in steady state: on average it carries its weight (the small ripple is the
    # element-passing frequency V/l_e = 3 kHz of the FE mesh)
    assert p.contact_force[-200:, 0].mean() == pytest.approx(P, rel=1e-4)


def test_static_equilibrium_two_rails():
    """Static equilibrium of the 11-DOF bogie on two equal flexible rails without irregularity: every
    contact carries P_0 (statically determinate bogie, docs/dynamics.md, Model initial state); the weight is balanced."""
    veh = build_bogie(VehicleConfig())
    flex = 1e-9 * np.eye(4)
    x, F, delta = static_equilibrium(veh, flex, np.zeros(4))
    assert F == pytest.approx(np.full(4, veh.static_wheel_load), rel=1e-9)
    assert F.sum() == pytest.approx(veh.f_ext.sum(), rel=1e-12)
