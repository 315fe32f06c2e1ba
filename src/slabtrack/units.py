"""Unit constants: the code computes in SI; a value given in another unit is multiplied by its
constant on the way in (``30 * MPa``) and divided on the way out (``sigma / MPa``).

The rule at the edges (docs/user_guide.md, Units): config files and every result are SI; a command-line
option in another unit says so in its name (``--speed-kmh``, ``--axle-load-t``, ``--moment-kNm``).  A
value refused, or unusual, in its unit but plausible in a neighbouring one is answered with "did you mean
…?" (:func:`plausible_in`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

MPa = 1.0e6  # Pa
GPa = 1.0e9  # Pa
kN = 1.0e3  # N
MN = 1.0e6  # N
kNm = 1.0e3  # N·m
mm = 1.0e-3  # m
cm = 1.0e-2  # m
tonne = 1.0e3  # kg
#: Standard gravity, m/s² (ISO 80000-3; the weight of a tonne is 9.80665 kN).
g_n = 9.80665
#: km/h per m/s.  Conversions divide/multiply by it (not by 1/3.6) so that ``kmh_to_ms(300)`` is the
#: same double as the ``300 / 3.6`` written in configs and tests, and ``ms_to_kmh(250 / 3.6)`` is 250.
KMH_PER_MS = 3.6


def kmh_to_ms(speed_kmh: float) -> float:
    """Speed in km/h → m/s."""
    return speed_kmh / KMH_PER_MS


def ms_to_kmh(speed_m_s: float) -> float:
    """Speed in m/s → km/h."""
    return speed_m_s * KMH_PER_MS


def plausible_in(value: float, neighbours: Mapping[str, float],
                 plausible: Callable[[float], bool]) -> tuple[str, float] | None:
    """The first neighbouring unit in which ``value`` makes sense.

    Parameters
    ----------
    value : float
        The number as the user gave it.
    neighbours : mapping of str to float
        Neighbouring unit name → how many of the expected unit one of it is (``{"km/h": 1 / 3.6}``
        where m/s is expected, ``{"cm": 0.01}`` where metres are).
    plausible : callable
        Whether a value in the expected unit is plausible (typically: inside the usual range).

    Returns
    -------
    tuple of (str, float) or None
        ``(unit, value converted to the expected unit)``, or None if no neighbour makes it plausible.
    """
    for unit, factor in neighbours.items():
        converted = value * factor
        if plausible(converted):
            return unit, converted
    return None
