"""Timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_time(fn: Callable[[], object], repeat: int = 5) -> float:
    """Best wall time of ``repeat`` calls of ``fn`` (s): the least disturbed run on a noisy machine."""
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def gemm_rate() -> float:
    """float32 4096² matmul rate of this machine, GFLOP/s (best of 3): recorded with every benchmark entry."""
    import numpy as np

    a = np.random.default_rng(0).standard_normal((4096, 4096)).astype(np.float32)
    return 2 * 4096**3 / best_time(lambda: a @ a, repeat=3) / 1e9
