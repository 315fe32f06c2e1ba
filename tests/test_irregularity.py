"""Track irregularities (docs/dynamics.md, Model): docs/verification.md V7–V9."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from slabtrack.config.dynamics import IrregularityConfig
from slabtrack.dynamics.irregularity import (
    DEFAULT_CLASS_SD,
    RailProfile,
    bandpass,
    class_sd,
    excitation_frequencies,
    generate,
    irregularity_from_config,
    psd,
    psd_sigma,
    read_profile_file,
    write_profile_csv,
)
from slabtrack.errors import SlabtrackInputError

V250 = 250 / 3.6


def test_v7_psd_variance():
    """V7: A_v 4.032e-7 m·rad, Ω_r 0.0206, Ω_c 0.8246 rad/m → σ(1–25 m) 0.989 mm, σ(3–25 m) 0.984 mm
    (closed form integral, 1e-3)."""
    cfg = IrregularityConfig()
    assert psd_sigma(cfg, 1.0, 25.0) == pytest.approx(0.989e-3, rel=1e-3)
    assert psd_sigma(cfg, 3.0, 25.0) == pytest.approx(0.984e-3, rel=1e-3)


def test_psd_closed_form_antiderivative():
    """The quadrature equals the partial-fraction antiderivative of A_v Ω_c²/((Ω²+Ω_r²)(Ω²+Ω_c²))
    = A_v Ω_c²/(Ω_c²−Ω_r²) [atan(Ω/Ω_r)/Ω_r − atan(Ω/Ω_c)/Ω_c] (closed form, 1e-10)."""
    c = IrregularityConfig()

    def prim(o):
        return c.A_v * c.Omega_c**2 / (c.Omega_c**2 - c.Omega_r**2) * (
            np.arctan(o / c.Omega_r) / c.Omega_r - np.arctan(o / c.Omega_c) / c.Omega_c)

    var = prim(2 * np.pi) - prim(2 * np.pi / 25)
    assert psd_sigma(c, 1.0, 25.0) ** 2 == pytest.approx(var, rel=1e-10)


@pytest.mark.parametrize("cls", ["A", "C", "E"])
def test_v8_sd_equals_class_target(cls):
    """V8 (``sample`` scaling): after scaling, the SD of each rail equals the class limit (property;
    1e-3), evaluated on a grid different from the one used for scaling."""
    irr = generate(IrregularityConfig(), seed=7, track_class=cls, speed=V250, scale_range=(0.0, 78.0),
                   scaling="sample")
    x = np.linspace(0.0, 78.0, 6007)
    for rail in range(2):
        assert np.std(irr(rail, x)) == pytest.approx(class_sd(cls, V250), rel=1e-3)
    assert irr.seed == 7 and irr.track_class == cls


def test_sample_uniform_equals_direct_sum():
    """The blocked complex-exponential evaluation equals the direct cosine sum (identity, 1e-12)."""
    prof = generate(IrregularityConfig(), seed=2, speed=V250, n_rails=1).rails[0]
    x0, dx, n = 3.3, 0.013, 1234
    direct = prof(x0 + np.arange(n) * dx)
    assert prof.sample_uniform(x0, dx, n) == pytest.approx(direct, abs=1e-12 * np.abs(direct).max())


def test_v8_welch_psd_per_octave():
    """V8: a 12 km realisation has a Welch PSD within ±20 % of the (scaled) target in every octave band
    inside 1–25 m (property of the sum-of-sines synthesis)."""
    cfg = IrregularityConfig(n_components=1000)
    L, dx = 12_000.0, 0.1
    irr = generate(cfg, seed=3, track_class="C", speed=V250, n_rails=1, scale_range=(0.0, L), scale_dx=dx)
    r = irr.rails[0].sample_uniform(0.0, dx, int(L / dx))
    om, P = welch(r, fs=2 * np.pi / dx, nperseg=8192)  # one-sided density per rad/m
    scale = (irr.target_sd / psd_sigma(cfg, 1.0, 25.0)) ** 2
    lo = 2 * np.pi / 25
    edges = lo * 2.0 ** np.arange(0, 5)
    edges = edges[edges <= 2 * np.pi]
    d_om = om[1] - om[0]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = (om >= a) & (om < b)
        measured = P[sel].sum() * d_om
        fine = np.linspace(a, b, 2001)
        target = np.trapezoid(psd(fine, cfg), fine) * scale
        assert measured == pytest.approx(target, rel=0.20), (a, b)


def test_rails_independent_and_seeded():
    """Two uncorrelated rails; explicit seeds reproduce the realisation exactly."""
    cfg = IrregularityConfig()
    a = generate(cfg, seed=11, speed=V250, scale_range=(0.0, 500.0))
    b = generate(cfg, seed=11, speed=V250, scale_range=(0.0, 500.0))
    c = generate(cfg, seed=12, speed=V250, scale_range=(0.0, 500.0))
    def s(irr, rail):
        return irr.rails[rail].sample_uniform(0.0, 0.1, 5001)

    assert np.array_equal(s(a, 0), s(b, 0))
    assert not np.allclose(s(a, 0), s(c, 0))
    rho = np.corrcoef(s(a, 0), s(a, 1))[0, 1]
    assert abs(rho) < 0.3


def test_class_table_and_overrides():
    """Class limits rise from A to E in every speed row; the known rows (Krug, docs/dynamics.md, Model) are used as
    given; ``class_sd`` in the config overrides the table; bad classes / seeds are input errors."""
    for row in DEFAULT_CLASS_SD.values():
        vals = [row[k] for k in "ABCDE"]
        assert vals == sorted(vals)
    assert class_sd("C", 100 / 3.6) == pytest.approx(1.8e-3)
    assert class_sd("D", 150 / 3.6) == pytest.approx(1.85e-3)
    cfg = IrregularityConfig(class_sd={"A": 1e-4, "B": 2e-4, "C": 3e-4, "D": 4e-4, "E": 5e-4})
    assert class_sd("C", V250, cfg) == 3e-4
    with pytest.raises(SlabtrackInputError, match="track_class"):
        class_sd("F", V250)
    with pytest.raises(SlabtrackInputError, match="seed"):
        generate(IrregularityConfig(), seed=1.5, speed=V250)  # type: ignore[arg-type]


def test_from_sines_matches_formula():
    """The deterministic regression profile of the 2D regression case (docs/verification.md) written as cosines equals the sine formula."""
    prof = RailProfile.from_sines([1e-3, 0.3e-3, 0.1e-3], [10.0, 3.0, 1.3], [0.3, 1.1, 2.0])
    x = np.linspace(0, 30, 301)
    ref = (1e-3 * np.sin(2 * np.pi * x / 10 + 0.3) + 0.3e-3 * np.sin(2 * np.pi * x / 3 + 1.1)
           + 0.1e-3 * np.sin(2 * np.pi * x / 1.3 + 2.0))
    assert prof(x) == pytest.approx(ref, abs=1e-15)


def test_v9_excitation_frequencies():
    """V9: seat passing 106.8/128.2 Hz, panel 13.35/16.0 Hz, band 2.78–69.4 / 3.33–83.3 Hz (closed form)."""
    f = excitation_frequencies(V250)
    assert f["seat_passing"] == pytest.approx(106.8, rel=1e-3)
    assert f["panel_passing"] == pytest.approx(13.35, rel=1e-3)
    assert (f["band_low"], f["band_high"]) == pytest.approx((2.78, 69.4), rel=1e-3)
    assert f["wheelbase_delay_s"] == pytest.approx(36.9e-3, rel=1e-3)
    g = excitation_frequencies(300 / 3.6)
    assert g["seat_passing"] == pytest.approx(128.2, rel=1e-3)
    assert g["panel_passing"] == pytest.approx(16.0, abs=0.05)  # published to 3 digits
    # rounding of the published values (3 significant digits)
    assert g["band_low"] == pytest.approx(3.33, abs=0.005)
    assert g["band_high"] == pytest.approx(83.3, abs=0.05)


def test_psd_scaling_process_sd_equals_class_sd():
    """``psd`` scaling: the RMS of the realised SD over 200 seeds on 1 km windows equals the class SD
    within 2 % (the process variance is ∫S dΩ scaled to the class value: definition of the mode)."""
    cfg = IrregularityConfig(scaling="psd", n_components=1000)  # unbiased for any N (jittered bins)
    sds = [generate(cfg, seed=s, track_class="C", speed=V250, n_rails=1, scale_range=(0.0, 1000.0),
                    scale_dx=0.2).meta["realised_sd_m"][0] for s in range(200)]
    assert np.sqrt(np.mean(np.square(sds))) == pytest.approx(class_sd("C", V250), rel=0.02)


def test_psd_scaling_short_samples_scatter():
    """``psd`` scaling: each 78 m sample keeps its own SD (coefficient of variation of the order of
    0.1–0.3 across seeds: few 10–25 m waves in 78 m), unlike ``sample`` scaling where it is exact."""
    cfg = IrregularityConfig()
    sds = np.array([generate(cfg, seed=s, speed=V250, n_rails=1).meta["realised_sd_m"][0] for s in range(60)])
    assert 0.05 < np.std(sds) / np.mean(sds) < 0.4
    same = generate(cfg, seed=3, speed=V250, n_rails=1, scaling="sample")
    other = generate(cfg, seed=3, speed=V250, n_rails=1, scaling="psd")
    # the same random draws in both modes: the profiles differ by one factor only
    x = np.linspace(0, 78, 501)
    ratio = same(0, x) / other(0, x)
    assert np.allclose(ratio[np.abs(other(0, x)) > 1e-5], same.meta["scale_factor"][0] / other.meta["scale_factor"][0])


def test_long_scaling_exact_class_sd_and_seeded_offset():
    """``long`` scaling: the long realisation (1 km) has exactly the class SD (1e-9); the simulated
    stretch is that realisation at the recorded offset (identity r_sim(x) = r_long(x − x0 + offset))."""
    cfg = IrregularityConfig(scaling="long", long_length=1000.0)
    irr = generate(cfg, seed=5, track_class="D", speed=V250, n_rails=2, scale_range=(10.0, 88.0))
    off = irr.meta["long_offset_m"]
    assert 0 <= off <= 1000.0 - 78.0
    for rail in range(2):
        long_prof = irr.rails[rail].shifted(10.0 - off)  # back to the long realisation's own x
        assert np.std(long_prof.sample_uniform(0.0, 0.05, 20001)) == pytest.approx(class_sd("D", V250), rel=1e-9)
        assert irr(rail, 10.0) == pytest.approx(float(long_prof(off)), abs=1e-15)
    other = generate(cfg, seed=6, track_class="D", speed=V250, n_rails=2, scale_range=(10.0, 88.0))
    assert other.meta["long_offset_m"] != off
    with pytest.raises(SlabtrackInputError, match="long_length"):
        generate(IrregularityConfig(scaling="long", long_length=50.0), seed=1, speed=V250)


def test_measured_profile_csv_round_trip(tmp_path):
    """A profile written as CSV, read and resampled (no band-pass) reproduces the profile at other
    points (cubic-spline resampling of a smooth profile sampled every 0.05 m: 1e-3 of its amplitude)."""
    prof = RailProfile.from_sines([1e-3, 0.4e-3], [12.0, 2.5], [0.2, 1.0])
    prof2 = RailProfile.from_sines([0.7e-3], [7.0], [0.5])
    x = np.arange(0.0, 100.0 + 1e-9, 0.05)
    path = write_profile_csv(tmp_path / "meas.csv", x, prof(x), prof2(x))
    cfg = IrregularityConfig(file=str(path), file_bandpass=False)
    irr = irregularity_from_config(cfg, seed=0, track_class="C", speed=V250, n_rails=2, x_range=(5.0, 83.0))
    xs = np.linspace(5.0, 83.0, 777)
    assert irr(0, xs) == pytest.approx(prof(xs), abs=1e-6 * 1.4)
    assert irr(1, xs) == pytest.approx(prof2(xs), abs=1e-6)
    assert irr.meta["scaling"] == "file"
    # right_m optional: the same profile on both rails
    write_profile_csv(tmp_path / "one.csv", x, prof(x))
    one = irregularity_from_config(cfg.model_copy(update={"file": str(tmp_path / "one.csv")}), seed=0,
                                   track_class="C", speed=V250, n_rails=2, x_range=(5.0, 83.0))
    assert one(1, xs) == pytest.approx(one(0, xs), abs=1e-15)
    # rescaled to the class SD over the run
    sc = irregularity_from_config(cfg.model_copy(update={"file_scale_to_class": True}), seed=0, track_class="C",
                                  speed=V250, n_rails=2, x_range=(5.0, 83.0))
    assert sc.meta["realised_sd_m"][0] == pytest.approx(class_sd("C", V250), rel=1e-3)


def test_bandpass_keeps_band_removes_outside():
    """The zero-phase Butterworth band-pass passes a 5 m wave (gain 1 within 1 %, no shift) and removes
    a 200 m wave and a 0.3 m wave (gain < 2 %) — the filter's design response."""
    dx = 0.01
    x = np.arange(0, 600, dx)
    inside = 1e-3 * np.sin(2 * np.pi * x / 5.0)
    out = bandpass(inside + 3e-3 * np.sin(2 * np.pi * x / 200.0) + 1e-3 * np.sin(2 * np.pi * x / 0.3), dx, 1.0, 25.0)
    mid = slice(len(x) // 4, 3 * len(x) // 4)
    assert np.max(np.abs(out[mid] - inside[mid])) < 0.03e-3 + 0.01e-3


@pytest.mark.parametrize("text, problem", [
    ("x_m,right_m\n0,0\n1,0\n2,0\n3,0\n", "missing column 'left_m'"),
    ("x_m,left_m\n0,0\n2,0\n1,0\n3,0\n", "not increasing"),
    ("x_m,left_m\n0,0\n1,0\n1,0\n3,0\n", "duplicate x"),
    ("x_m,left_m\n0,0\n1,nan\n2,0\n3,0\n", "NaN"),
    ("x_m,left_m\n0,0\n1,0\n2,0\n3,0\n", "too short"),
    ("x_m,left_m\n0,0\n50,2.0\n100,0\n150,0\n", "wrong units"),
])
def test_bad_measured_files(tmp_path, text, problem):
    """Bad files are one-line input errors naming the file and the problem."""
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(SlabtrackInputError, match=problem) as err:
        read_profile_file(p, IrregularityConfig(), x_range=(0.0, 78.0), n_rails=2)
    assert err.value.field == "irregularity.file" and "bad.csv" in str(err.value)


def test_deterministic_sines_and_dips():
    """``sines`` and ``dips`` without the random part: the sine formula and the cosine dip
    d·½(1 + cos(2π(x − x_c)/L)) (closed forms, 1e-15)."""
    cfg = IrregularityConfig(random=False, sines=[{"amplitude": 1e-3, "wavelength": 10.0, "phase": 0.3}],
                             dips=[{"position": 40.0, "depth": 2e-3, "length": 2.0}])
    irr = irregularity_from_config(cfg, seed=1, track_class="C", speed=V250, n_rails=2, x_range=(0.0, 78.0))
    x = np.linspace(0, 78, 1001)
    dip = np.where(np.abs(x - 40) < 1, 2e-3 * 0.5 * (1 + np.cos(np.pi * (x - 40))), 0.0)
    ref = 1e-3 * np.sin(2 * np.pi * x / 10 + 0.3) + dip
    assert irr(0, x) == pytest.approx(ref, abs=1e-15)
    assert irr(1, x) == pytest.approx(ref, abs=1e-15)
    assert irr(0, 40.0) == pytest.approx(2e-3 + 1e-3 * np.sin(8 * np.pi + 0.3), abs=1e-15)


def test_new_fields_leave_the_dump_unchanged_at_their_neutral_values():
    """Options added later do not appear in the dumped config (so run and modal-cache keys, hashes of
    the dump, stay valid) while they hold the earlier behaviour; ``scaling`` (deliberately) does."""
    from slabtrack.config import load_config

    d = load_config().model_dump(mode="json")
    for key in ("long_length", "random", "file", "sines", "dips", "file_bandpass", "file_scale_to_class"):
        assert key not in d["irregularity"]
    assert d["irregularity"]["scaling"] == "psd"
    assert "evaluation" not in d["simulation"] and "type" not in d["vehicle"] and "base" not in d["track"]
    d2 = load_config(overrides={"simulation": {"evaluation": "whole"}}).model_dump(mode="json")
    assert d2["simulation"]["evaluation"] == "whole"


def test_measured_profile_netcdf(tmp_path):
    """The netCDF form (variables x_m, left_m, right_m) reads like the CSV (same values, 1e-12)."""
    import xarray as xr

    x = np.arange(0.0, 90.0, 0.05)
    left, right = 1e-3 * np.sin(2 * np.pi * x / 8.0), 0.5e-3 * np.cos(2 * np.pi * x / 5.0)
    xr.Dataset({"x_m": ("i", x), "left_m": ("i", left), "right_m": ("i", right)}).to_netcdf(tmp_path / "p.nc")
    write_profile_csv(tmp_path / "p.csv", x, left, right)
    cfg = IrregularityConfig(file_bandpass=False)
    a, _ = read_profile_file(tmp_path / "p.nc", cfg, x_range=(0.0, 78.0), n_rails=2)
    b, _ = read_profile_file(tmp_path / "p.csv", cfg, x_range=(0.0, 78.0), n_rails=2)
    xs = np.linspace(1.0, 77.0, 301)
    for ra, rb in zip(a, b, strict=True):
        assert ra(xs) == pytest.approx(rb(xs), abs=1e-12)
