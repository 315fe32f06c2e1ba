"""Unit constants: the code computes in SI; a value given in another unit is multiplied by its
constant on the way in (``30 * MPa``) and divided on the way out (``sigma / MPa``)."""

from __future__ import annotations

MPa = 1.0e6  # Pa
GPa = 1.0e9  # Pa
kN = 1.0e3  # N
MN = 1.0e6  # N
kNm = 1.0e3  # N·m
mm = 1.0e-3  # m
cm = 1.0e-2  # m
tonne = 1.0e3  # kg
#: km/h per m/s.  Conversions divide/multiply by it (not by 1/3.6) so that ``kmh_to_ms(300)`` is the
#: same double as the ``300 / 3.6`` written in configs and tests, and ``ms_to_kmh(250 / 3.6)`` is 250.
KMH_PER_MS = 3.6


def kmh_to_ms(speed_kmh: float) -> float:
    """Speed in km/h → m/s."""
    return speed_kmh / KMH_PER_MS


def ms_to_kmh(speed_m_s: float) -> float:
    """Speed in m/s → km/h."""
    return speed_m_s * KMH_PER_MS
