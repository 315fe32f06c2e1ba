"""EN 1990:2002 Annex D (D7.2): statistical determination of a characteristic value from n results.

The characteristic value of a property X estimated from n independent results with sample mean m_X and
sample standard deviation s_X is  X_k = m_X − k_n s_X  (a resistance, lower fractile) or, for an action
effect, X_k = m_X + k_n s_X (upper fractile).  For the 5 % fractile with the variance *unknown*
(Table D1, "V_X unknown") the factor is the Student-t prediction factor

    k_n = t_{n−1}(1 − p) · sqrt(1 + 1/n),

and with the variance *known* it is  k_n = u(1 − p) · sqrt(1 + 1/n)  (u: standard normal quantile).
These closed forms reproduce Table D1 to its two printed decimals (see tests/test_design_en1990.py).
"""

from __future__ import annotations

import math

from slabtrack.errors import SlabtrackInputError


def fractile_factor(n: int, *, fractile: float = 0.05, variance_known: bool = False) -> float:
    """k_n of EN 1990 Annex D, Table D1 for ``n`` results (the p-fractile, default 5 %).

    Variance unknown (the default): needs ``n ≥ 2`` (Table D1 gives no value for n = 1)."""
    from scipy import stats

    if isinstance(n, bool) or int(n) != n:
        raise SlabtrackInputError("n", f"must be an integer, got {n!r}")
    n = int(n)
    if not 0.0 < fractile < 0.5:
        raise SlabtrackInputError("fractile", f"must lie in (0, 0.5), got {fractile!r}")
    if variance_known:
        if n < 1:
            raise SlabtrackInputError("n", f"needs at least 1 result, got {n}")
        return float(stats.norm.ppf(1.0 - fractile) * math.sqrt(1.0 + 1.0 / n))
    if n < 2:
        raise SlabtrackInputError("n", f"with unknown variance EN 1990 Annex D needs at least 2 results, got {n}")
    return float(stats.t.ppf(1.0 - fractile, n - 1) * math.sqrt(1.0 + 1.0 / n))
