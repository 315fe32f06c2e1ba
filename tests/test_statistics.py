"""Sampling intervals of few-realisation statistics (slabtrack.statistics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from slabtrack import statistics as st
from slabtrack.errors import SlabtrackInputError


def test_normal_family_equals_textbook_intervals():
    """family = "normal": the pivot quantiles equal the χ² and Student-t closed forms (scipy.stats, an
    independent library): S/σ quantiles √(χ²_q(n−1)/(n−1)), mean pivot t_q(n−1)/√n (Monte Carlo, 1 %)."""
    n = 5
    q = st.pivot_quantiles(n, 0.90, "normal")
    chi = np.sqrt(sps.chi2.ppf([0.05, 0.95], n - 1) / (n - 1))
    assert q["sd"] == pytest.approx(tuple(chi), rel=0.01)
    t = sps.t.ppf([0.05, 0.95], n - 1) / np.sqrt(n)
    assert q["mean"] == pytest.approx(tuple(t), rel=0.01, abs=0.005)


def test_gumbel_intervals_cover_at_nominal_rate():
    """For Gumbel samples of 5 (location 1.3, scale 0.03, another random stream than the pivots') the
    90 % intervals of the std/mean and of the mean hold the population values in 90 ± 2.5 % of 2000
    samples (exact pivots; std/mean neglects the error of the sample mean, ≈ CV/√5)."""
    rng = np.random.default_rng(7)
    mu, beta = 1.3, 0.03
    mean_pop = mu + np.euler_gamma * beta
    cv_pop = beta * np.pi / np.sqrt(6) / mean_pop
    hits_cv = hits_mean = 0
    for _ in range(2000):
        x = rng.gumbel(mu, beta, 5)
        lo, hi = st.std_over_mean_interval(x)
        hits_cv += lo <= cv_pop <= hi
        lo, hi = st.mean_interval(x)
        hits_mean += lo <= mean_pop <= hi
    assert hits_cv / 2000 == pytest.approx(0.90, abs=0.025)
    assert hits_mean / 2000 == pytest.approx(0.90, abs=0.025)


def test_ratio_range_two_estimates():
    """The ratio of two independent 5-sample std estimates: the pivot range is symmetric in the log
    (S₁/S₂ and S₂/S₁ have one distribution: lo·hi = 1 within 2 %) and the range estimated by resampling
    a large Gumbel sample agrees with it within 15 %."""
    lo, hi = st.ratio_of_two_estimates_range(5)
    assert lo * hi == pytest.approx(1.0, rel=0.02)
    assert 0.25 < lo < 0.45 and 2.2 < hi < 4.0
    big = np.random.default_rng(3).gumbel(1.3, 0.03, 400)
    lo2, hi2 = st.ratio_range_from_sample(big, n=5)
    assert lo2 == pytest.approx(lo, rel=0.15) and hi2 == pytest.approx(hi, rel=0.15)


def test_std_over_mean_definition_and_errors():
    """std (ddof = 1) over the mean, as the paper's Tables 6–8 (hand computation); bad input is an error."""
    assert st.std_over_mean([1.2, 1.3, 1.4]) == pytest.approx(0.1 / 1.3)
    with pytest.raises(SlabtrackInputError):
        st.std_over_mean([1.0])
    with pytest.raises(SlabtrackInputError):
        st.std_over_mean([1.0, float("nan")])
    x = [1.30, 1.25, 1.35, 1.28, 1.40]
    lo, hi = st.std_over_mean_interval(x)
    assert lo < st.std_over_mean(x) < hi


def test_estimate_percentile_from_sample():
    """Reference: an independent Monte Carlo of the same quantity — 4 000 five-value draws (with
    replacement, a different generator) from the same 2 000-value Gumbel sample: their 10 / 50 / 90 %
    quantiles of std/mean lie at the 10th / 50th / 90th percentile within 2 points; values beyond every
    estimate give 0 and 1."""
    big = np.random.default_rng(7).gumbel(1.3, 0.03, 2000)
    cv = big.std(ddof=1) / big.mean()
    assert st.estimate_percentile_from_sample(big, 10 * cv) == 1.0
    assert st.estimate_percentile_from_sample(big, 0.0) == 0.0
    draws = np.random.default_rng(1).choice(big, (4000, 5))
    est = draws.std(axis=1, ddof=1) / draws.mean(axis=1)
    for q in (0.1, 0.5, 0.9):
        assert st.estimate_percentile_from_sample(big, float(np.quantile(est, q))) == pytest.approx(q, abs=0.02)
