"""Track irregularities (spec dynamic_model.md §7): verification.md V7–V9."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from slabtrack.config.dynamics import IrregularityConfig
from slabtrack.dynamics.irregularity import (
    DEFAULT_CLASS_SD,
    RailProfile,
    class_sd,
    excitation_frequencies,
    generate,
    psd,
    psd_sigma,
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
    """V8: after scaling, the SD of each rail equals the class limit (property; 1e-3), evaluated on a
    grid different from the one used for scaling."""
    irr = generate(IrregularityConfig(), seed=7, track_class=cls, speed=V250, scale_range=(0.0, 78.0))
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
    """Spec §7: two uncorrelated rails; explicit seeds reproduce the realisation exactly."""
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
    """Class limits rise from A to E in every speed row; the known rows (Krug, spec §7) are used as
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
    """The deterministic regression profile of spec §9.3 written as cosines equals the sine formula."""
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
