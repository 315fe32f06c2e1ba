"""slabtrack: low-carbon design of two-layer concrete slab track for high-speed railways.

Layers (depend downward only): ``codes`` (clause functions) and ``fe`` (elements, assembly)
at the bottom; analysis modules (``static``, ``rc``, ``modal``, ``vehicle``, ``irregularity``,
``interaction``, ``stress``, ``study``) in the middle; ``io``, ``cli`` and ``report`` on top.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("slabtrack")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
