"""Process-wide in-memory caches: bounded, and cleared together by :func:`clear_caches`.

Why one home: a design or study worker process runs many analyses; a memo that grows with every design it
sees (track models and modal bases are 10⁸–10⁹ B each at the reference mesh) would hold them all.  Each memo
is a :class:`ProcessCache` with a ``maxsize`` (least recently used entries leave first), and every other
in-memory cache (``functools.lru_cache`` tables, one-entry memos) registers its clear function with
:func:`register`, so a long-lived process, or a test, can drop them all at once.  (The on-disk modal cache,
:mod:`slabtrack.modal.cache`, is not touched.)
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any

_CLEARS: list[Callable[[], None]] = []


def register(clear: Callable[[], None]) -> Callable[[], None]:
    """Add ``clear`` to what :func:`clear_caches` calls.

    Parameters
    ----------
    clear : callable
        A function of no arguments that empties one cache (e.g. an ``lru_cache`` function's
        ``cache_clear``).

    Returns
    -------
    callable
        ``clear`` itself, so the call can be used as a decorator."""
    _CLEARS.append(clear)
    return clear


def clear_caches() -> None:
    """Empty every registered in-memory cache of this process (memoised track models, modal bases, stress
    set-ups and operators, static tables, statistics tables).  Results do not change: the next call
    recomputes (or reloads from the on-disk cache) what it needs."""
    for clear in _CLEARS:
        clear()


class ProcessCache:
    """A memo of at most ``maxsize`` entries (least recently used dropped first), registered with
    :func:`clear_caches`.  Supports ``key in cache``, ``cache[key]``, ``cache[key] = value``, ``len`` and
    :meth:`clear` (alias :meth:`cache_clear`, as ``functools.lru_cache``).

    Parameters
    ----------
    name : str
        What it memoises (for messages and ``repr``).
    maxsize : int
        Largest number of entries held (≥ 1)."""

    def __init__(self, name: str, maxsize: int) -> None:
        if maxsize < 1:
            raise ValueError("maxsize must be ≥ 1")
        self.name, self.maxsize = name, int(maxsize)
        self._data: OrderedDict[Hashable, Any] = OrderedDict()
        register(self.clear)

    def __contains__(self, key: Hashable) -> bool:
        return key in self._data

    def __getitem__(self, key: Hashable) -> Any:
        value = self._data[key]
        self._data.move_to_end(key)
        return value

    def __setitem__(self, key: Hashable, value: Any) -> None:
        self._data[key] = value
        self._data.move_to_end(key)
        while len(self._data) > self.maxsize:
            self._data.popitem(last=False)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"ProcessCache({self.name!r}, {len(self._data)}/{self.maxsize})"

    def clear(self) -> None:
        """Drop every entry."""
        self._data.clear()

    cache_clear = clear
