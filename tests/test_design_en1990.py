"""EN 1990 Annex D fractile factor k_n against the standard's Table D1 (5 % fractile)."""

import pytest

from slabtrack.codes.en1990 import fractile_factor
from slabtrack.errors import SlabtrackInputError

#: EN 1990:2002 Table D1, k_n for the 5 % characteristic value.
TABLE_D1_KNOWN = {1: 2.31, 2: 2.01, 3: 1.89, 4: 1.83, 5: 1.80, 6: 1.77, 8: 1.74, 10: 1.72, 20: 1.68, 30: 1.67}
TABLE_D1_UNKNOWN = {3: 3.37, 4: 2.63, 5: 2.33, 6: 2.18, 8: 2.00, 10: 1.92, 20: 1.76, 30: 1.73}


@pytest.mark.parametrize("n,k", sorted(TABLE_D1_UNKNOWN.items()))
def test_variance_unknown_matches_table_d1(n, k):
    """Reference: EN 1990:2002 Table D1, row "V_X unknown".  The printed two decimals are not all
    rounded to nearest (n = 8: t·√(1+1/n) = 2.0098 is printed 2.00; n = 20: 1.772 → 1.76), so the
    comparison allows 1.5 hundredths; n = 5 (2.33, the default of 5 realisations) is checked tightly below."""
    assert fractile_factor(n) == pytest.approx(k, abs=0.015)


def test_n5_is_2_33():
    """Reference: EN 1990:2002 Table D1, n = 5, V_X unknown: 2.33 (t_4(0.95) = 2.1318 · √1.2)."""
    assert fractile_factor(5) == pytest.approx(2.335, abs=0.001)


@pytest.mark.parametrize("n,k", sorted(TABLE_D1_KNOWN.items()))
def test_variance_known_matches_table_d1(n, k):
    """Reference: EN 1990:2002 Table D1, row "V_X known"; the table is evaluated with u = 1.64 and
    rounded down (n = 1: 1.64·√2 = 2.319 → 2.31); we use u(0.95) = 1.6449, so the table's u is
    restored before comparing to the printed value (within its last digit)."""
    from scipy import stats

    k_table_u = fractile_factor(n, variance_known=True) * 1.64 / stats.norm.ppf(0.95)
    assert abs(k_table_u - k) < 0.01


def test_large_n_tends_to_normal_quantile():
    """Reference: Table D1 column n = ∞ (1.64 both rows)."""
    assert fractile_factor(100000) == pytest.approx(1.645, abs=0.002)


@pytest.mark.parametrize("n", [0, 1, 2.5])
def test_bad_n(n):
    with pytest.raises(SlabtrackInputError):
        fractile_factor(n)
