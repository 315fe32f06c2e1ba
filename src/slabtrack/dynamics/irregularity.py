"""Vertical track irregularities (longitudinal level): PSD, sum-of-sines realisations, track classes.

Spec dynamic_model.md §7, paper §5.2.

* PSD of Claus & Schiehlen (1998) [paper], one-sided in the wavenumber Ω (rad/m):
  S(Ω) = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))  [form: assumption of the spec].
  The FRA form S(Ω) = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)) (k = 0.25) is an option; A_v drops out after scaling.
* Synthesis: r(x) = Σ_k a_k cos(Ω_k x + φ_k), a_k = √(2 S(Ω_k) ΔΩ), N components over the wavelength
  band [λ_min, λ_max] (default 1–25 m).  Ω_k are the bin midpoints jittered uniformly inside each bin
  (so the profile is not periodic) and φ_k ~ U(0, 2π) [assumption]; both from a ``numpy.random.Generator``
  seeded explicitly.  The two rails get independent draws.
* Each rail profile is scaled so that its sample standard deviation over the scaling stretch equals
  the EN 13848-6 class limit for the speed range [paper].  The class table is configuration; the
  defaults are documented in :data:`DEFAULT_CLASS_SD`.
* Sign: r > 0 is a dip (the contact point moves down; z positive downward).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from slabtrack.config.dynamics import IrregularityConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.types import TRACK_CLASSES

#: EN 13848-6 standard deviation of the longitudinal level per track class A–E, m, by speed band (km/h).
#: Rows 80–120 and 120–160 (classes A–D) from the secondary source cited in the spec (Krug);
#: everything else is an [assumption]:
#: * 160–230 and 230–300 km/h: geometric extrapolation of the two known rows (the ratio between them,
#:   ≈0.8, applied once and twice), rounded to 0.05 mm;
#: * class E (open-ended): 4/3 of class D.
#: * V ≤ 80 km/h uses the 80–120 row, V > 300 km/h the 230–300 row.
DEFAULT_CLASS_SD: dict[tuple[float, float], dict[str, float]] = {
    (0.0, 120.0): {"A": 0.75e-3, "B": 1.10e-3, "C": 1.80e-3, "D": 2.50e-3, "E": 3.35e-3},
    (120.0, 160.0): {"A": 0.65e-3, "B": 0.85e-3, "C": 1.40e-3, "D": 1.85e-3, "E": 2.45e-3},
    (160.0, 230.0): {"A": 0.55e-3, "B": 0.70e-3, "C": 1.10e-3, "D": 1.45e-3, "E": 1.95e-3},
    (230.0, np.inf): {"A": 0.45e-3, "B": 0.60e-3, "C": 0.90e-3, "D": 1.20e-3, "E": 1.60e-3},
}

#: FRA classes 1–6: A_v (m·rad) and Ω_c (rad/m) (Hamid & Yang 1981 as quoted in the literature); optional.
FRA_CLASSES = {1: 1.2107e-8, 2: 1.0181e-8, 3: 0.6816e-8, 4: 0.5376e-8, 5: 0.2095e-8, 6: 0.0339e-8}
FRA_OMEGA_C = 0.8245


def psd(omega: np.ndarray | float, cfg: IrregularityConfig) -> np.ndarray:
    """One-sided vertical-profile PSD S(Ω), m²/(rad/m), of the configured form."""
    om = np.asarray(omega, dtype=float)
    if cfg.psd == "claus_schiehlen":
        return cfg.A_v * cfg.Omega_c**2 / ((om**2 + cfg.Omega_r**2) * (om**2 + cfg.Omega_c**2))
    return 0.25 * cfg.A_v * cfg.Omega_c**2 / (om**2 * (om**2 + cfg.Omega_c**2))


def psd_sigma(cfg: IrregularityConfig, wavelength_min: float, wavelength_max: float) -> float:
    """σ = √∫ S dΩ over the wavelength band (V7: 0.989 mm for 1–25 m, 0.984 mm for 3–25 m)."""
    lo, hi = 2 * np.pi / wavelength_max, 2 * np.pi / wavelength_min
    var, _ = quad(lambda o: float(psd(o, cfg)), lo, hi, epsabs=0, epsrel=1e-12, limit=200)
    return float(np.sqrt(var))


def class_sd(track_class: str, speed: float, cfg: IrregularityConfig | None = None) -> float:
    """SD limit (m) of ``track_class`` at ``speed`` (m/s): ``cfg.class_sd`` if set, else the default table."""
    if track_class not in TRACK_CLASSES:
        raise SlabtrackInputError("track_class", f"unknown track class {track_class!r} (expected one of A–E)")
    if cfg is not None and cfg.class_sd is not None:
        if track_class not in cfg.class_sd:
            raise SlabtrackInputError("irregularity.class_sd", f"no value for class {track_class}")
        return float(cfg.class_sd[track_class])
    v_kmh = speed * 3.6
    for (lo, hi), row in DEFAULT_CLASS_SD.items():
        if lo < v_kmh <= hi:
            return row[track_class]
    raise SlabtrackInputError("speed", f"no track-class row for {v_kmh} km/h")


@dataclass(frozen=True)
class RailProfile:
    """r(x) = Σ a_k cos(Ω_k x + φ_k) for one rail (m; r > 0 is a dip)."""

    omega: np.ndarray  # (N,) rad/m
    amplitude: np.ndarray  # (N,) m
    phase: np.ndarray  # (N,) rad

    def __call__(self, x: np.ndarray | float, chunk: int = 4096) -> np.ndarray:
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        out = np.empty(xs.shape)
        flat, res = xs.ravel(), out.ravel()
        for i in range(0, flat.size, chunk):  # bounded memory for long samples
            arg = np.multiply.outer(flat[i : i + chunk], self.omega) + self.phase
            res[i : i + chunk] = np.cos(arg) @ self.amplitude
        return out if np.ndim(x) else out[0]

    def sample_uniform(self, x0: float, dx: float, n: int, block: int | None = None) -> np.ndarray:
        """r at x0 + i·dx, i < n, without n × N cosines: with x = x_b + m dx,
        r = Re[(a e^{i(Ω x_b + φ)}) · e^{iΩ m dx}], a complex matrix product per block (BLAS)."""
        B = block or max(1, int(np.sqrt(n)))
        nb = -(-n // B)
        xb = x0 + np.arange(nb) * B * dx
        left = self.amplitude * np.exp(1j * (np.multiply.outer(xb, self.omega) + self.phase))  # (nb, N)
        right = np.exp(1j * np.multiply.outer(self.omega, np.arange(B) * dx))  # (N, B)
        return (left @ right).real.ravel()[:n]

    def scaled(self, factor: float) -> RailProfile:
        return RailProfile(self.omega, self.amplitude * factor, self.phase)

    @classmethod
    def from_sines(cls, amplitudes, wavelengths, phases) -> RailProfile:
        """Σ A sin(2πx/λ + φ) written as cosines (for deterministic test profiles, spec §9.3)."""
        a = np.asarray(amplitudes, float)
        return cls(2 * np.pi / np.asarray(wavelengths, float), a, np.asarray(phases, float) - np.pi / 2)


@dataclass(frozen=True)
class Irregularity:
    """Profiles for each rail (index as in ``TrackModel.rails``) plus what made them."""

    rails: tuple[RailProfile, ...]
    seed: int | None = None
    track_class: str | None = None
    target_sd: float | None = None
    meta: dict | None = None

    def __call__(self, rail: int, x: np.ndarray | float) -> np.ndarray:
        return self.rails[rail](x)


def synthesise_rail(cfg: IrregularityConfig, rng: np.random.Generator) -> RailProfile:
    """One unscaled realisation of the PSD (spec §7 synthesis)."""
    lo, hi = 2 * np.pi / cfg.wavelength_max, 2 * np.pi / cfg.wavelength_min
    n = cfg.n_components
    d_om = (hi - lo) / n
    omega = lo + (np.arange(n) + rng.uniform(0.0, 1.0, n)) * d_om
    phase = rng.uniform(0.0, 2 * np.pi, n)
    amp = np.sqrt(2.0 * psd(omega, cfg) * d_om)
    return RailProfile(omega, amp, phase)


def generate(
    cfg: IrregularityConfig,
    *,
    seed: int,
    track_class: str | None = None,
    speed: float,
    n_rails: int = 2,
    scale_range: tuple[float, float] = (0.0, 78.0),
    scale_dx: float = 0.05,
) -> Irregularity:
    """Independent realisations for ``n_rails`` rails, each scaled so that its sample SD over
    ``scale_range`` (m, sampled every ``scale_dx``) equals the class limit (spec §7) [assumption: the
    scaling stretch is the track model; mean not removed since the band excludes λ > 25 m]."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise SlabtrackInputError("seed", f"must be an integer, got {seed!r}")
    cls = track_class or cfg.track_class
    target = class_sd(cls, speed, cfg)
    if cfg.wavelength_min >= cfg.wavelength_max:
        raise SlabtrackInputError("irregularity.wavelength_min", "must be below wavelength_max")
    rng = np.random.default_rng(int(seed))
    n = int(np.floor((scale_range[1] - scale_range[0]) / scale_dx + 0.5)) + 1
    rails = []
    for _ in range(n_rails):
        prof = synthesise_rail(cfg, rng)
        sd = float(np.std(prof.sample_uniform(scale_range[0], scale_dx, n)))
        rails.append(prof.scaled(target / sd))
    meta = {"psd": cfg.psd, "scale_range": list(scale_range), "sign": "r > 0 is a dip (downward)"}
    return Irregularity(tuple(rails), int(seed), cls, target, meta)


def excitation_frequencies(speed: float, seat_spacing: float = 0.65, panel_length: float = 5.2,
                           wavelength_min: float = 1.0, wavelength_max: float = 25.0,
                           half_wheelbase: float = 1.28) -> dict[str, float]:
    """Seat passing V/l, panel passing V/L_p and the band V/λ_max – V/λ_min, Hz (spec §9.2, V9)."""
    return {
        "seat_passing": speed / seat_spacing,
        "panel_passing": speed / panel_length,
        "band_low": speed / wavelength_max,
        "band_high": speed / wavelength_min,
        "wheelbase_delay_s": 2 * half_wheelbase / speed,
    }
