"""Deprecated: moved to :mod:`slabtrack.dynamics.interaction`.  Importing this module warns and hands out the
names of the new one (kept for one release so that existing scripts keep running)."""

import warnings

from slabtrack.dynamics import interaction as _moved

warnings.warn("slabtrack.interaction is deprecated: use slabtrack.dynamics.interaction", DeprecationWarning, stacklevel=2)


def __getattr__(name: str):
    return getattr(_moved, name)


def __dir__() -> list[str]:
    return dir(_moved)
