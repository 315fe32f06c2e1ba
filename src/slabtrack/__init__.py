"""slabtrack: low-carbon design of two-layer concrete slab track for high-speed railways.

The supported Python entry points are in :mod:`slabtrack.api` and re-exported here
(``slabtrack.load_config``, ``slabtrack.run_passage``, …; docs/api.md).  They are loaded on first use,
so ``import slabtrack`` stays light.

Layers (depend downward only; docs/architecture.md): ``codes`` (clause functions), ``config``, ``io``
and ``fe`` (elements, assembly) at the bottom; the analyses ``static``, ``rc``, ``modal``, ``dynamics``
(vehicle, irregularity, interaction, passage) and ``stress`` in the middle; ``study``, ``design``,
``report``, ``api`` and ``cli`` on top.  ``slabtrack.vehicle``, ``slabtrack.interaction`` and
``slabtrack.irregularity`` are deprecated aliases of the ``slabtrack.dynamics`` modules.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("slabtrack")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

#: The public API (:mod:`slabtrack.api`), re-exported lazily (PEP 562).
API_NAMES = (
    "build_track", "build_vehicle", "check_static_design", "load_config", "modal_basis",
    "optimise_static_design", "run_design", "run_passage", "run_study", "stress_field", "study_table",
)

__all__ = ["__version__", *API_NAMES]


def __getattr__(name: str):
    if name in API_NAMES:
        from slabtrack import api

        return getattr(api, name)
    raise AttributeError(f"module 'slabtrack' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *API_NAMES])
