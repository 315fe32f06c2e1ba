"""Process-wide in-memory caches are bounded and cleared together (slabtrack.caches).  References: the
least-recently-used rule itself, ``functools.lru_cache``'s own ``cache_info``, and the source read with
``ast`` (no module-level dict used as a memo)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from slabtrack import caches, statistics
from slabtrack.caches import ProcessCache, clear_caches

SRC = Path(__file__).resolve().parents[1] / "src" / "slabtrack"


def test_a_process_cache_keeps_the_most_recently_used_entries():
    c = ProcessCache("test", maxsize=2)
    c["a"], c["b"] = 1, 2
    assert c["a"] == 1  # a is now the most recent
    c["c"] = 3
    assert "a" in c and "c" in c and "b" not in c and len(c) == 2
    c.cache_clear()
    assert len(c) == 0
    with pytest.raises(ValueError):
        ProcessCache("none", maxsize=0)


def test_clear_caches_empties_the_memos_and_the_lru_tables():
    c = ProcessCache("test", maxsize=3)
    c["k"] = object()
    statistics.pivot_quantiles(5)
    assert statistics.pivot_quantiles.cache_info().currsize >= 1
    clear_caches()
    assert len(c) == 0 and statistics.pivot_quantiles.cache_info().currsize == 0


def test_the_analysis_memos_are_bounded():
    from slabtrack.dynamics import passage
    from slabtrack.stress import analysis, lowrank

    for memo in (passage._TRACK_CACHE, analysis._SETUP, lowrank._MEMO):
        assert isinstance(memo, ProcessCache) and memo.clear in caches._CLEARS
    assert analysis._SETUP.maxsize == lowrank._MEMO.maxsize == 1


def test_no_module_level_dict_is_a_memo():
    """A memo at module level is a :class:`ProcessCache` (or an ``lru_cache`` with a ``maxsize``), never a
    bare dict that grows with every design a process sees."""
    bad = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            target = node.targets[0] if isinstance(node, ast.Assign) else getattr(node, "target", None)
            value = getattr(node, "value", None)
            if not isinstance(target, ast.Name) or value is None:
                continue
            name = target.id.upper()
            if any(w in name for w in ("CACHE", "MEMO", "SETUP")) and ast.unparse(value) in ("{}", "dict()"):
                bad.append(f"{path.relative_to(SRC)}: {target.id}")
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef):
                for d in node.decorator_list:
                    if ast.unparse(d) in ("cache", "functools.cache", "lru_cache(maxsize=None)", "lru_cache"):
                        bad.append(f"{path.relative_to(SRC)}: {node.name} (unbounded {ast.unparse(d)})")
    assert not bad, "\n".join(bad)
