"""Small helpers shared by the section builders."""

from __future__ import annotations

import importlib
from typing import Any

from slabtrack.report.model import SectionUnavailable


def require(module: str, *attrs: str) -> Any:
    """Import ``module`` and check it has ``attrs``; else :class:`SectionUnavailable` with the reason."""
    try:
        mod = importlib.import_module(module)
    except ImportError as err:
        raise SectionUnavailable(f"module {module} cannot be imported ({err})") from None
    missing = [a for a in attrs if not hasattr(mod, a)]
    if missing:
        raise SectionUnavailable(f"{module} has no {', '.join(missing)}")
    return mod


def kmh(speed_m_s: float) -> float:
    return speed_m_s * 3.6


def ms(speed_kmh: float) -> float:
    return speed_kmh / 3.6
