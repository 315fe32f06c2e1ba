"""Sampling intervals of statistics from a few random realisations (docs/dynamics.md, "Sampling intervals").

The paper's spread values (Tables 6–8) are std/mean of n = 5 maxima and its Fig. 8 and Figs 9–11 values
means or single maxima; such numbers carry a large sampling error.  The maxima of a long stationary
response are, to a first approximation, Gumbel (extreme-value type I) distributed, a location–scale
family X = μ + σZ.  For any location–scale family

* S/σ (S the sample std, ddof = 1) and (X̄ − E X)/S are *pivots*: their distributions depend on n and the
  family only, not on μ, σ;
* so the 90 % interval for the population std is [S/q₉₅, S/q₀₅] with q the quantiles of S/σ, and the
  one for the mean is [X̄ − t₉₅S, X̄ − t₀₅S] with t those of (X̄ − E X)/S — exact for the family.

std/mean is divided by the sample mean as well; its relative error (≈ CV/√n, a per cent or two at the
CVs of the contact force) is neglected in the std/mean interval [assumption, checked: the coverage on the
large-sample runs is in benchmarks/RESULTS.md].  The quantiles come from a fixed-seed Monte Carlo of the
standard family (:func:`pivot_quantiles`, 2·10⁵ samples; quantile error < 0.5 %).

A plain percentile bootstrap of n = 5 values under-covers (it cannot produce a spread larger than the
sample's own); it is here only for the comparison in the benchmark (:func:`bootstrap_std_over_mean_interval`).
``family="normal"`` gives the textbook χ²/Student-t intervals.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from slabtrack.caches import register
from slabtrack.errors import SlabtrackInputError

FAMILIES = ("gumbel", "normal")
#: Monte Carlo size and seed of the pivot quantiles (fixed: the intervals are reproducible).
PIVOT_SAMPLES = 200_000
PIVOT_SEED = 20221


def _values(x) -> np.ndarray:
    a = np.asarray(x, dtype=float).ravel()
    if a.size < 2:
        raise SlabtrackInputError("realisations", f"a spread needs at least 2 values, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise SlabtrackInputError("realisations", "values must be finite")
    return a


def std_over_mean(x) -> float:
    """Sample std (ddof = 1, as Matlab's default) over the mean — the statistic of the paper's Tables 6–8."""
    a = _values(x)
    return float(np.std(a, ddof=1) / np.mean(a))


def _standard(family: str, rng: np.random.Generator, shape) -> np.ndarray:
    if family == "gumbel":
        return rng.gumbel(0.0, 1.0, shape)
    if family == "normal":
        return rng.standard_normal(shape)
    raise SlabtrackInputError("family", f"must be one of {', '.join(FAMILIES)}, got {family!r}")


@lru_cache(maxsize=64)
def _pivots(n: int, family: str) -> tuple[np.ndarray, np.ndarray]:
    """Monte Carlo draws of S/σ and (X̄ − E X)/S for samples of n from the standard family."""
    rng = np.random.default_rng(PIVOT_SEED + n)
    z = _standard(family, rng, (PIVOT_SAMPLES, n))
    mean_pop = np.euler_gamma if family == "gumbel" else 0.0
    sd_pop = np.pi / np.sqrt(6.0) if family == "gumbel" else 1.0
    s = z.std(axis=1, ddof=1)
    return s / sd_pop, (z.mean(axis=1) - mean_pop) / s


register(_pivots.cache_clear)


@lru_cache(maxsize=256)
def pivot_quantiles(n: int, level: float = 0.90, family: str = "gumbel") -> dict[str, tuple[float, float]]:
    """Lower and upper (1 ± level)/2 quantiles of S/σ (``"sd"``) and (X̄ − E X)/S (``"mean"``)."""
    if n < 2:
        raise SlabtrackInputError("realisations", f"need n ≥ 2, got {n}")
    if not 0 < level < 1:
        raise SlabtrackInputError("level", f"must be in (0, 1), got {level}")
    sd, mean = _pivots(int(n), family)
    q = [(1 - level) / 2, (1 + level) / 2]
    return {"sd": tuple(float(v) for v in np.quantile(sd, q)), "mean": tuple(float(v) for v in np.quantile(mean, q))}


register(pivot_quantiles.cache_clear)


def std_over_mean_interval(x, level: float = 0.90, family: str = "gumbel") -> tuple[float, float]:
    """Interval of the population std/mean from the sample ``x`` (module docstring)."""
    a = _values(x)
    cv = std_over_mean(a)
    lo, hi = pivot_quantiles(int(a.size), float(level), family)["sd"]
    return cv / hi, cv / lo


def mean_interval(x, level: float = 0.90, family: str = "gumbel") -> tuple[float, float]:
    """Interval of the population mean from the sample ``x`` (module docstring)."""
    a = _values(x)
    s = float(np.std(a, ddof=1))
    lo, hi = pivot_quantiles(int(a.size), float(level), family)["mean"]
    return float(a.mean() - hi * s), float(a.mean() - lo * s)


@lru_cache(maxsize=64)
def ratio_of_two_estimates_range(n: int, level: float = 0.90, family: str = "gumbel") -> tuple[float, float]:
    """Range of the ratio of two independent n-sample std estimates of the same process (S₁/S₂), the
    spread two honest n-realisation studies of one process show between them."""
    sd, _ = _pivots(int(n), family)
    half = sd.size // 2
    r = sd[:half] / sd[half: 2 * half]
    q = np.quantile(r, [(1 - level) / 2, (1 + level) / 2])
    return float(q[0]), float(q[1])


register(ratio_of_two_estimates_range.cache_clear)


def ratio_range_from_sample(population, n: int = 5, level: float = 0.90, draws: int = 20000,
                            seed: int = 0) -> tuple[float, float]:
    """The same range estimated from a large sample of the process itself: the (1 ± level)/2
    quantiles of std/mean(A)/std/mean(B) for disjoint random subsets A, B of n values.

    The population is sorted first, so the range does not depend on the order the values come in
    (a store lists its runs in any order); with 20 000 draws the Monte Carlo error of a 5 %/95 %
    quantile is ≈ 1 % of the ratio, small against the cells' distances to their edges."""
    a = np.sort(_values(population))
    if a.size < 2 * n:
        raise SlabtrackInputError("realisations", f"need at least {2 * n} values, got {a.size}")
    rng = np.random.default_rng(seed)
    idx = np.argsort(rng.random((draws, a.size)), axis=1)[:, : 2 * n]
    x = a[idx]
    A, B = x[:, :n], x[:, n:]
    r = (A.std(axis=1, ddof=1) / A.mean(axis=1)) / (B.std(axis=1, ddof=1) / B.mean(axis=1))
    q = np.quantile(r, [(1 - level) / 2, (1 + level) / 2])
    return float(q[0]), float(q[1])


def estimate_percentile_from_sample(population, value: float, n: int = 5, draws: int = 20000,
                                    seed: int = 0) -> float:
    """P(std/mean of n values drawn without replacement from ``population`` ≤ ``value``): where a
    published n-realisation estimate falls in the distribution of such estimates of our own process.

    The paper's Tables 6–8 use the same five realisations in every cell (only their magnitude changes
    with the track class, Aggestam et al. 2022 §5.2), so a whole table is one joint draw: this
    percentile of one well-sampled cell says how unusual that draw is under our process."""
    a = np.sort(_values(population))
    if a.size < n + 1:
        raise SlabtrackInputError("realisations", f"need more than {n} values, got {a.size}")
    rng = np.random.default_rng(seed)
    x = a[np.argsort(rng.random((draws, a.size)), axis=1)[:, :n]]
    cv = x.std(axis=1, ddof=1) / x.mean(axis=1)
    return float(np.mean(cv <= value))


def bootstrap_std_over_mean_interval(x, level: float = 0.90, n_boot: int = 2000,
                                     rng: np.random.Generator | None = None) -> tuple[float, float]:
    """Plain percentile bootstrap (for comparison only: it under-covers at n = 5)."""
    a = _values(x)
    rng = rng or np.random.default_rng(0)
    b = a[rng.integers(0, a.size, (n_boot, a.size))]
    cv = b.std(axis=1, ddof=1) / b.mean(axis=1)
    q = np.quantile(cv, [(1 - level) / 2, (1 + level) / 2])
    return float(q[0]), float(q[1])
