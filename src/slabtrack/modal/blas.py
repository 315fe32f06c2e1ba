"""Limit the OpenBLAS (numpy's and scipy's bundled library) and, once loaded, the MKL (PARDISO)
thread counts at run time.

On a shared, oversubscribed machine threaded BLAS thrashes: dense LAPACK calls of the modal code
(eigh, eig, GEMM in the block Lanczos) ran 5–17× slower with the default threads than with one
(benchmarks/RESULTS.md).  ``OPENBLAS_NUM_THREADS`` only works before numpy is imported; this
sets (and restores) the count of the already loaded libraries."""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator

_SET = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads", "openblas_set_num_threads",
        "MKL_Set_Num_Threads")
_GET = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads", "openblas_get_num_threads",
        "MKL_Get_Max_Threads")


def _libraries() -> list[tuple[ctypes.CDLL, str, str]]:
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            # OpenBLAS (numpy, scipy) and MKL (PARDISO, through pypardiso) when loaded
            paths = sorted({ln.split()[-1] for ln in fh if ("openblas" in ln.lower() or "mkl_rt" in ln.lower())
                            and ln.split()[-1].startswith("/")})
    except OSError:
        return []
    out = []
    for p in paths:
        try:
            lib = ctypes.CDLL(p)
        except OSError:
            continue
        s = next((n for n in _SET if hasattr(lib, n)), None)
        g = next((n for n in _GET if hasattr(lib, n)), None)
        if s and g:
            out.append((lib, s, g))
    return out


@contextlib.contextmanager
def blas_threads(n: int) -> Iterator[None]:
    """Run the block with ``n`` OpenBLAS threads, then restore the previous counts."""
    libs = _libraries()
    old = [int(getattr(lib, g)()) for lib, _, g in libs]
    for lib, s, _ in libs:
        getattr(lib, s)(int(n))
    try:
        yield
    finally:
        for (lib, s, _), k in zip(libs, old, strict=True):
            getattr(lib, s)(k)
