"""Vertical track irregularities (longitudinal level): PSD, sum-of-sines realisations, track classes.

docs/dynamics.md, Model (irregularities); paper §4.2 and §5.2; EN 13848-6.

* PSD of Claus & Schiehlen (1998) [paper], one-sided in the wavenumber Ω (rad/m):
  S(Ω) = A_v Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²))  [form: assumption].
  The FRA form S(Ω) = k A_v Ω_c² / (Ω² (Ω² + Ω_c²)) (k = 0.25) is an option; A_v drops out after scaling.
* Synthesis: r(x) = Σ_k a_k cos(Ω_k x + φ_k), a_k = √(2 S(Ω_k) ΔΩ), N components over the wavelength
  band [λ_min, λ_max] (default 1–25 m).  Ω_k are the bin midpoints jittered uniformly inside each bin
  (so the profile is not periodic) and φ_k ~ U(0, 2π) [assumption]; both from a ``numpy.random.Generator``
  seeded explicitly.  The two rails get independent draws.
* Scaling to the EN 13848-6 class limit for the speed range [paper] (``IrregularityConfig.scaling``,
  docs/dynamics.md "Irregularity scaling"):
  ``psd`` — the amplitudes are scaled so that the *process* SD √∫S dΩ over the band equals the class
  value (each finite sample then has its own, naturally varying SD);
  ``long`` — one realisation of ``long_length`` is scaled so that its SD equals the class value
  exactly, and the simulated stretch is cut from it at a seed-dependent offset;
  ``sample`` — each simulated sample is scaled to its own SD (the earlier default, kept for comparison).
  The class table is configuration; the defaults are documented in :data:`DEFAULT_CLASS_SD`.
* Measured profiles (:func:`read_profile_file`), deterministic sines and cosine dips are further
  :class:`Irregularity` sources (:func:`irregularity_from_config`).
* Sign: r > 0 is a dip (the contact point moves down; z positive downward).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad

from slabtrack.config.dynamics import IrregularityConfig
from slabtrack.errors import SlabtrackInputError
from slabtrack.types import TRACK_CLASSES

SCALING_MODES = ("psd", "long", "sample")

#: EN 13848-6 standard deviation of the longitudinal level per track class A–E, m, by speed band (km/h).
#: Rows 80–120 and 120–160 (classes A–D) from a secondary source of the paper's values (Krug);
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

    def shifted(self, offset: float) -> RailProfile:
        """The profile seen from ``offset`` further along: r'(x) = r(x + offset)."""
        return RailProfile(self.omega, self.amplitude, self.phase + self.omega * offset)

    @property
    def n_terms(self) -> int:
        """Cost of one evaluation in cosines (decides direct sum or spline in the simulation)."""
        return int(self.omega.size)

    @classmethod
    def from_sines(cls, amplitudes, wavelengths, phases) -> RailProfile:
        """Σ A sin(2πx/λ + φ) written as cosines (for deterministic test profiles, docs/verification.md, The 2D regression case)."""
        a = np.asarray(amplitudes, float)
        return cls(2 * np.pi / np.asarray(wavelengths, float), a, np.asarray(phases, float) - np.pi / 2)


@dataclass(frozen=True)
class GridProfile:
    """r(x) from values on a uniform grid (a measured profile), cubic-spline interpolated; 0 outside
    is refused (the simulation checks the range first)."""

    x0: float
    dx: float
    values: np.ndarray

    @property
    def n_terms(self) -> int:
        return 1

    @property
    def x_end(self) -> float:
        return self.x0 + (self.values.size - 1) * self.dx

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        from scipy.interpolate import CubicSpline

        xs = np.asarray(x, dtype=float)
        grid = self.x0 + np.arange(self.values.size) * self.dx
        out = CubicSpline(grid, self.values, extrapolate=False)(xs)
        return np.nan_to_num(out, nan=0.0) if np.ndim(x) else float(np.nan_to_num(out, nan=0.0))

    def sample_uniform(self, x0: float, dx: float, n: int, block: int | None = None) -> np.ndarray:
        return self(x0 + np.arange(n) * dx)

    def scaled(self, factor: float) -> GridProfile:
        return GridProfile(self.x0, self.dx, self.values * factor)


@dataclass(frozen=True)
class DipProfile:
    """Cosine dips: r = d · ½(1 + cos(2π(x − x_c)/L)) for |x − x_c| < L/2 (d > 0 a dip, < 0 a bump)."""

    position: np.ndarray
    depth: np.ndarray
    length: np.ndarray

    @property
    def n_terms(self) -> int:
        return int(self.position.size)

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        xs = np.asarray(x, dtype=float)
        out = np.zeros(xs.shape)
        for xc, d, L in zip(self.position, self.depth, self.length, strict=True):
            u = xs - xc
            out += np.where(np.abs(u) < L / 2, d * 0.5 * (1 + np.cos(2 * np.pi * u / L)), 0.0)
        return out if np.ndim(x) else float(out)

    def sample_uniform(self, x0: float, dx: float, n: int, block: int | None = None) -> np.ndarray:
        return self(x0 + np.arange(n) * dx)


@dataclass(frozen=True)
class SumProfile:
    """The sum of several rail profiles (random or measured part + sines + dips)."""

    parts: tuple

    @property
    def n_terms(self) -> int:
        return int(sum(p.n_terms for p in self.parts))

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        return sum(p(x) for p in self.parts)

    def sample_uniform(self, x0: float, dx: float, n: int, block: int | None = None) -> np.ndarray:
        return sum(p.sample_uniform(x0, dx, n) for p in self.parts)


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
    """One unscaled realisation of the PSD (synthesis: docs/dynamics.md, Model)."""
    lo, hi = 2 * np.pi / cfg.wavelength_max, 2 * np.pi / cfg.wavelength_min
    n = cfg.n_components
    d_om = (hi - lo) / n
    omega = lo + (np.arange(n) + rng.uniform(0.0, 1.0, n)) * d_om
    phase = rng.uniform(0.0, 2 * np.pi, n)
    amp = np.sqrt(2.0 * psd(omega, cfg) * d_om)
    return RailProfile(omega, amp, phase)


def _sd_over(prof, x0: float, x1: float, dx: float) -> float:
    n = int(np.floor((x1 - x0) / dx + 0.5)) + 1
    return float(np.std(prof.sample_uniform(x0, dx, n)))


def generate(
    cfg: IrregularityConfig,
    *,
    seed: int,
    track_class: str | None = None,
    speed: float,
    n_rails: int = 2,
    scale_range: tuple[float, float] = (0.0, 78.0),
    scale_dx: float = 0.05,
    scaling: str | None = None,
) -> Irregularity:
    """Independent realisations for ``n_rails`` rails scaled to the class limit by ``scaling``
    (default ``cfg.scaling``; see the module docstring).  ``scale_range`` is the simulated stretch
    (m): the ``sample`` mode scales each rail's sample SD over it (sampled every ``scale_dx``), the
    ``long`` mode cuts it from the long realisation; every mode records the realised SD of each rail
    over it in ``meta["realised_sd_m"]`` [assumption: mean not removed since the band excludes
    λ > 25 m].  The random draws (Ω_k, φ_k per rail) are the same in every mode for one seed, so the
    modes can be compared realisation by realisation; ``long`` draws its offset after them."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise SlabtrackInputError("seed", f"must be an integer, got {seed!r}")
    mode = scaling or cfg.scaling
    if mode not in SCALING_MODES:
        raise SlabtrackInputError("irregularity.scaling", f"must be one of {', '.join(SCALING_MODES)}, got {mode!r}")
    cls = track_class or cfg.track_class
    target = class_sd(cls, speed, cfg)
    if cfg.wavelength_min >= cfg.wavelength_max:
        raise SlabtrackInputError("irregularity.wavelength_min", "must be below wavelength_max")
    rng = np.random.default_rng(int(seed))
    x0, x1 = float(scale_range[0]), float(scale_range[1])
    raw = [synthesise_rail(cfg, rng) for _ in range(n_rails)]
    meta: dict = {"psd": cfg.psd, "scaling": mode, "scale_range": [x0, x1], "sign": "r > 0 is a dip (downward)"}
    if mode == "psd":
        # Σ a_k²/2 estimates ∫S dΩ without bias (Ω_k jittered uniformly in its bin), so one factor for
        # the band σ of the PSD makes the process SD the class value.
        factor = target / psd_sigma(cfg, cfg.wavelength_min, cfg.wavelength_max)
        rails = [p.scaled(factor) for p in raw]
        meta["scale_factor"] = [factor] * n_rails
    elif mode == "sample":
        factors = [target / _sd_over(p, x0, x1, scale_dx) for p in raw]
        rails = [p.scaled(f) for p, f in zip(raw, factors, strict=True)]
        meta["scale_factor"] = factors
    else:
        L = cfg.long_length
        if L < (x1 - x0):
            raise SlabtrackInputError("irregularity.long_length",
                                      f"{L:g} m is shorter than the simulated stretch ({x1 - x0:g} m)")
        factors = [target / _sd_over(p, 0.0, L, scale_dx) for p in raw]
        offset = float(rng.uniform(0.0, L - (x1 - x0)))
        # the simulated x0 sees the long realisation at `offset`
        rails = [p.scaled(f).shifted(offset - x0) for p, f in zip(raw, factors, strict=True)]
        meta.update({"scale_factor": factors, "long_length_m": L, "long_offset_m": offset})
    meta["realised_sd_m"] = [_sd_over(p, x0, x1, scale_dx) for p in rails]
    return Irregularity(tuple(rails), int(seed), cls, target, meta)


def excitation_frequencies(speed: float, seat_spacing: float = 0.65, panel_length: float = 5.2,
                           wavelength_min: float = 1.0, wavelength_max: float = 25.0,
                           half_wheelbase: float = 1.28) -> dict[str, float]:
    """Seat passing V/l, panel passing V/L_p and the band V/λ_max – V/λ_min, Hz (docs/verification.md V9)."""
    return {
        "seat_passing": speed / seat_spacing,
        "panel_passing": speed / panel_length,
        "band_low": speed / wavelength_max,
        "band_high": speed / wavelength_min,
        "wheelbase_delay_s": 2 * half_wheelbase / speed,
    }


# ---------------------------------------------------------------------------------------------------
# measured and deterministic profiles

#: A measured longitudinal level above this (m) is taken as a unit error (mm given as m).
MAX_PLAUSIBLE_LEVEL = 0.05
#: Grid on which a measured profile is resampled and filtered, m (≥ 100 points per 1 m wavelength).
MEASURED_DX = 0.01


def _file_error(path, message: str) -> SlabtrackInputError:
    return SlabtrackInputError("irregularity.file", f"{path}: {message}")


def _read_columns(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, left, right) from a CSV with header ``x_m,left_m[,right_m]`` or a netCDF file with the
    variables ``left_m`` (and ``right_m``) on the coordinate ``x_m``."""
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise _file_error(p, "file not found")
    if p.suffix.lower() in (".nc", ".nc4", ".netcdf"):
        import xarray as xr

        try:
            with xr.open_dataset(p) as ds:
                cols = {k: np.asarray(ds[k].values, dtype=float) for k in ("x_m", "left_m", "right_m")
                        if k in ds.variables}
        except (OSError, ValueError) as err:
            raise _file_error(p, f"not a readable netCDF file ({err})") from None
    else:
        lines = [ln.strip() for ln in p.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        if not lines:
            raise _file_error(p, "empty file")
        head = [h.strip() for h in lines[0].split(",")]
        try:
            data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=float)
        except ValueError:
            raise _file_error(p, "non-numeric value (a header x_m,left_m[,right_m] is required)") from None
        if data.ndim != 2 or data.shape[0] == 0 or data.shape[1] != len(head):
            raise _file_error(p, f"every row must have {len(head)} values like the header")
        cols = {h: data[:, i] for i, h in enumerate(head)}
    for need in ("x_m", "left_m"):
        if need not in cols:
            raise _file_error(p, f"missing column {need!r} (expected x_m,left_m[,right_m])")
    right = cols.get("right_m", cols["left_m"])
    return cols["x_m"], cols["left_m"], right


def check_profile_file(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, left, right) of a measured profile file, checked (columns, finite values, at least 4 rows,
    strictly increasing x, plausible units) without a track, so a bad file is reported before any
    expensive work; whether it covers the run is checked by :func:`read_profile_file`."""
    x, left, right = _read_columns(path)
    for name, arr in (("x_m", x), ("left_m", left), ("right_m", right)):
        if not np.all(np.isfinite(arr)):
            raise _file_error(path, f"column {name} contains NaN or infinite values")
    if x.size < 4:
        raise _file_error(path, f"only {x.size} rows (need at least 4)")
    dxs = np.diff(x)
    if np.any(dxs == 0):
        raise _file_error(path, f"duplicate x at {float(x[1:][dxs == 0][0]):g} m")
    if np.any(dxs < 0):
        raise _file_error(path, f"x is not increasing (at {float(x[1:][dxs < 0][0]):g} m)")
    zmax = float(max(np.abs(left).max(), np.abs(right).max()))
    if zmax > MAX_PLAUSIBLE_LEVEL:
        raise _file_error(path, f"|level| up to {zmax:g} m > {MAX_PLAUSIBLE_LEVEL:g} m: wrong units suspected "
                                "(values must be in m)")
    return x, left, right


def bandpass(values: np.ndarray, dx: float, wavelength_min: float, wavelength_max: float) -> np.ndarray:
    """Zero-phase band-pass to wavelengths [λ_min, λ_max]: 4th-order Butterworth applied forward and
    backward (``scipy.signal.sosfiltfilt``; |H|² of an 8th-order filter, −6 dB at the band edges, no
    phase shift), on the uniform grid ``dx``."""
    from scipy.signal import butter, sosfiltfilt

    nyq = 0.5 / dx
    sos = butter(4, [1.0 / wavelength_max / nyq, min(1.0 / wavelength_min / nyq, 0.99)], btype="band", output="sos")
    return sosfiltfilt(sos, values - values.mean())


def read_profile_file(path, cfg: IrregularityConfig, *, x_range: tuple[float, float], n_rails: int,
                      target_sd: float | None = None) -> tuple[tuple[GridProfile, ...], dict]:
    """A measured profile resampled (cubic spline) to a grid of :data:`MEASURED_DX`, optionally
    band-passed (:func:`bandpass`, ``cfg.file_bandpass``) and rescaled to ``target_sd`` over
    ``x_range``.  Bad files raise :class:`SlabtrackInputError` naming the file and the problem."""
    from scipy.interpolate import CubicSpline

    x, left, right = check_profile_file(path)
    lo, hi = x_range
    if x[0] > lo or x[-1] < hi:
        raise _file_error(path, f"covers {x[0]:g}–{x[-1]:g} m, too short for the run ({lo:g}–{hi:g} m)")
    n = int(np.floor((x[-1] - x[0]) / MEASURED_DX)) + 1
    grid = x[0] + np.arange(n) * MEASURED_DX
    rails, raw_sd = [], []
    for col in (left, right)[: max(1, min(n_rails, 2))]:
        v = CubicSpline(x, col)(grid)
        if cfg.file_bandpass:
            v = bandpass(v, MEASURED_DX, cfg.wavelength_min, cfg.wavelength_max)
        rails.append(GridProfile(float(x[0]), MEASURED_DX, v))
    if n_rails > 2:
        raise _file_error(path, "a measured profile gives two rails at most")
    meta = {"file": str(path), "bandpass_m": [cfg.wavelength_min, cfg.wavelength_max] if cfg.file_bandpass else None,
            "resample_dx_m": MEASURED_DX}
    if target_sd is not None:
        raw_sd = [_sd_over(p, lo, hi, 0.05) for p in rails]
        rails = [p.scaled(target_sd / sd) if sd > 0 else p for p, sd in zip(rails, raw_sd, strict=True)]
        meta["scale_factor"] = [target_sd / sd if sd > 0 else 1.0 for sd in raw_sd]
    return tuple(rails), meta


def write_profile_csv(path, x: np.ndarray, left: np.ndarray, right: np.ndarray | None = None):
    """Write a profile in the CSV format :func:`read_profile_file` reads (m)."""
    from slabtrack.io.atomic import write_text_atomic

    cols = ["x_m", "left_m"] + (["right_m"] if right is not None else [])
    arrs = [x, left] + ([right] if right is not None else [])
    body = "\n".join(",".join(f"{a[i]:.12g}" for a in arrs) for i in range(len(x)))
    return write_text_atomic(path, ",".join(cols) + "\n" + body + "\n")


def deterministic_parts(cfg: IrregularityConfig) -> list:
    """Profiles of ``cfg.sines`` and ``cfg.dips`` (the same on every rail)."""
    parts: list = []
    if cfg.sines:
        parts.append(RailProfile.from_sines([s.amplitude for s in cfg.sines], [s.wavelength for s in cfg.sines],
                                            [s.phase for s in cfg.sines]))
    if cfg.dips:
        parts.append(DipProfile(np.array([d.position for d in cfg.dips], float),
                                np.array([d.depth for d in cfg.dips], float),
                                np.array([d.length for d in cfg.dips], float)))
    return parts


def irregularity_from_config(cfg: IrregularityConfig, *, seed: int, track_class: str | None, speed: float,
                             n_rails: int, x_range: tuple[float, float]) -> Irregularity:
    """The irregularity of a run: the random realisation (:func:`generate`) or the measured profile
    (``cfg.file``), or neither (``cfg.random = false``), plus the deterministic sines and dips."""
    cls = track_class or cfg.track_class
    meta: dict
    if cfg.file is not None:
        target = class_sd(cls, speed, cfg) if cfg.file_scale_to_class else None
        base, meta = read_profile_file(cfg.file, cfg, x_range=x_range, n_rails=n_rails, target_sd=target)
        if len(base) < n_rails:
            base = base * n_rails
        meta["scaling"] = "file" + ("+class" if target is not None else "")
        parts_per_rail = [[b] for b in base]
        target_sd = target
    elif cfg.random:
        irr = generate(cfg, seed=seed, track_class=cls, speed=speed, n_rails=n_rails, scale_range=x_range)
        parts_per_rail = [[r] for r in irr.rails]
        meta, target_sd = dict(irr.meta or {}), irr.target_sd
    else:
        parts_per_rail = [[] for _ in range(n_rails)]
        meta, target_sd = {"scaling": "none"}, None
    det = deterministic_parts(cfg)
    if det:
        meta["deterministic"] = {"sines": len(cfg.sines), "dips": len(cfg.dips)}
    rails = []
    for parts in parts_per_rail:
        allp = parts + det
        rails.append(allp[0] if len(allp) == 1 else SumProfile(tuple(allp)) if allp else
                     DipProfile(np.zeros(0), np.zeros(0), np.zeros(0)))
    meta["realised_sd_m"] = [_sd_over(p, x_range[0], x_range[1], 0.05) for p in rails]
    meta.setdefault("sign", "r > 0 is a dip (downward)")
    return Irregularity(tuple(rails), int(seed), cls, target_sd, meta)
