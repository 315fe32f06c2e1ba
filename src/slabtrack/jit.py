"""``njit`` and ``HAVE_NUMBA`` for the compiled kernels: numba is a hard dependency, but the package
stays importable without it (``njit`` is then the identity and callers take their NumPy paths)."""

from __future__ import annotations

try:
    from numba import njit, prange

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        def deco(f):
            return f

        return deco if not args or not callable(args[0]) else args[0]

    prange = range

__all__ = ["HAVE_NUMBA", "njit", "prange"]
