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
KMH = 1.0 / 3.6  # m/s per km/h


def kmh_to_ms(speed_kmh: float) -> float:
    """Speed in km/h → m/s."""
    return speed_kmh * KMH


def ms_to_kmh(speed_m_s: float) -> float:
    """Speed in m/s → km/h."""
    return speed_m_s / KMH
