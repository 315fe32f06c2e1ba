"""Deprecated: moved to :mod:`slabtrack.dynamics.irregularity`.  Importing this module warns and hands out the
names of the new one (kept for one release so that existing scripts keep running)."""

import warnings

from slabtrack.dynamics import irregularity as _moved

warnings.warn("slabtrack.irregularity is deprecated: use slabtrack.dynamics.irregularity", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(_moved, name)


def __dir__() -> list[str]:
    return dir(_moved)
