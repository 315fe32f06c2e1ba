"""Streamed per-mode outputs: the rows a consumer needs, never the whole Φ (docs/modal.md, "Memory").

Why: at the reference mesh the full real basis Φ is 201 774 × 3 529 × 8 B ≈ 5.7 GB, but a passage
needs only the rail rows and a stress map only the resultants at the output points.  A consumer
declares a :class:`ModeOperator` — a map linear in the mode shape (e.g. the shell-resultant
recovery, :meth:`slabtrack.stress.recovery.ShellRecovery.modal_extras`) — and the modal analysis
applies it to column blocks of Φ as they are expanded (per parity class, inside the class worker),
so Φ is never assembled.

Layout: the outputs of one solve ("part", e.g. a parity class) are written mode-major (one
contiguous record per block of modes, so writing never holds more than a block); the final array
(``*shape``, n_modes) is then assembled row block by row block in the global mode order, by a compiled
tiled transposition (NumPy's transposed fancy-indexed store took 6.9 s for the 3.3 GB of the reference
mesh's resultants).  On disk (``sink`` folder) the final arrays are plain ``.npy`` files opened memory-mapped; a consumer reads
the rows it needs with :func:`take_rows`, which maps the file only for the copy (the file pages
then leave the process, so a long maxima pass does not accumulate the whole file in its RSS).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from slabtrack.jit import HAVE_NUMBA, njit, prange

#: Bytes of one block of outputs written or assembled at a time.
BLOCK_BYTES = 1 << 27


@dataclass(frozen=True)
class ModeOperator:
    """Per-mode outputs linear in the mode shape: ``apply(Φ_block (n, b)) → {name: (*shape, b)}``.

    ``shapes`` names the outputs and their leading shapes, ``dtype`` their storage type, ``block``
    the mode columns per call (memory: one n × block float64 block of Φ at a time)."""

    shapes: dict[str, tuple[int, ...]]
    dtype: np.dtype
    apply: Callable[[np.ndarray], dict[str, np.ndarray]]
    block: int = 64
    #: ``compose(V)`` → the operator of ``q ↦ apply(V q)`` in a cheaper form (e.g. one sparse product with the
    #: basis folded in); None: :meth:`composed` wraps ``apply``.
    compose: Callable[[Any], ModeOperator] | None = None

    def composed(self, V: Any) -> ModeOperator:
        """The operator applied to ``V @ block`` (a parity class's modes are V_χ Φ_χ): Φ_χ columns go in."""
        if self.compose is not None:
            return self.compose(V)
        return ModeOperator(self.shapes, self.dtype, lambda blk: self.apply(V @ blk), self.block)


def _write_npy_header(fh, shape: tuple[int, ...], dtype: np.dtype) -> None:
    np.lib.format.write_array_header_1_0(
        fh, {"descr": np.lib.format.dtype_to_descr(np.dtype(dtype)), "fortran_order": False, "shape": shape})


def stream_part(op: ModeOperator, columns: Callable[[int, int], np.ndarray], m: int,
                sink: Path | None) -> dict[str, np.ndarray | str]:
    """Apply ``op`` to the ``m`` modes of one part, ``columns(a, b)`` giving Φ[:, a:b].

    ``sink`` None: in-memory arrays (*shape, m).  Else each output is written to a mode-major
    ``.npy`` (m, prod(shape)) in ``sink`` and its path is returned."""
    out: dict[str, np.ndarray | str] = {}
    files = {}
    if sink is None:
        for name, shp in op.shapes.items():
            out[name] = np.empty((*shp, m), dtype=op.dtype)
    else:
        for name, shp in op.shapes.items():
            path = Path(sink) / f"part-{uuid.uuid4().hex}-{name}.npy"
            fh = open(path, "wb")  # noqa: SIM115 - closed below
            _write_npy_header(fh, (m, int(np.prod(shp, dtype=np.int64))), op.dtype)
            files[name] = fh
            out[name] = str(path)
    try:
        for a in range(0, m, op.block):
            b = min(m, a + op.block)
            res = op.apply(columns(a, b))
            for name, shp in op.shapes.items():
                blk = np.asarray(res[name], dtype=op.dtype).reshape(*shp, b - a)
                if sink is None:
                    out[name][..., a:b] = blk
                else:
                    np.ascontiguousarray(blk.reshape(-1, b - a).T).tofile(files[name])
    finally:
        for fh in files.values():
            fh.close()
    return out


def assemble(parts: list[tuple[np.ndarray | str, np.ndarray]], shape: tuple[int, ...], m: int,
             dtype: np.dtype, target: Path | None) -> np.ndarray:
    """The final (*shape, m) output from per-part outputs and each part's mode positions.

    ``parts``: (output of :func:`stream_part`, positions of the part's modes among the m).
    ``target`` None: in memory; else written to the ``.npy`` ``target`` row block by row block and
    returned memory-mapped (read-only)."""
    R = int(np.prod(shape, dtype=np.int64))
    if target is None:
        full = np.empty((R, m), dtype=dtype)
        for data, pos in parts:
            full[:, pos] = np.load(data).T if isinstance(data, str) else np.asarray(data).reshape(R, -1)
        return full.reshape(*shape, m)
    step = max(1, BLOCK_BYTES // max(1, m * np.dtype(dtype).itemsize))
    tmp = Path(f"{target}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        _write_npy_header(fh, (*shape, m), dtype)
        blk = np.empty((step, m), dtype=dtype)
        for r0 in range(0, R, step):
            r1 = min(R, r0 + step)
            out = blk[: r1 - r0]
            for data, pos in parts:
                if isinstance(data, str):
                    mm = np.load(data, mmap_mode="r")  # mode-major (m_part, R)
                    _scatter_transposed(out, mm[:, r0:r1], np.asarray(pos, dtype=np.int64))
                    del mm
                else:
                    out[:, pos] = np.asarray(data).reshape(R, -1)[r0:r1]
            out.tofile(fh)
    os.replace(tmp, target)
    return np.load(target, mmap_mode="r")


def _scatter_transposed(dst: np.ndarray, src: np.ndarray, cols: np.ndarray) -> None:
    """``dst[:, cols] = src.T`` (``src`` a mode-major slab of a part)."""
    if HAVE_NUMBA and dst.dtype == src.dtype:
        _scatter_transposed_kernel(dst, src, cols)
    else:
        dst[:, cols] = src.T


@njit(cache=True, parallel=True)
def _scatter_transposed_kernel(dst, src, cols):  # pragma: no cover - compiled
    # tiles of 64 rows: a tile of dst (64 × m) stays in cache while every mode's 64 values are read
    n_rows, n_src = dst.shape[0], src.shape[0]
    for tile in prange((n_rows + 63) // 64):
        i0 = tile * 64
        i1 = min(n_rows, i0 + 64)
        for j in range(n_src):
            c = cols[j]
            for i in range(i0, i1):
                dst[i, c] = src[j, i]


def take_rows(a: np.ndarray, rows: np.ndarray | slice) -> np.ndarray:
    """``a[rows]`` as an in-memory copy.  For a memory-mapped ``a`` the file is mapped only for the
    copy, so its pages do not stay in the process (a pass over all rows would otherwise keep the
    whole file resident and counted in the RSS)."""
    if isinstance(a, np.memmap) and getattr(a, "filename", None) and a.base is not None:
        mm = np.memmap(a.filename, dtype=a.dtype, mode="r", offset=a.offset, shape=a.shape, order="C")
        try:
            return np.array(mm[rows])
        finally:
            del mm
    return np.array(a[rows])


def remove_parts(parts: list[tuple[np.ndarray | str, np.ndarray]]) -> None:
    for data, _ in parts:
        if isinstance(data, str):
            try:
                os.unlink(data)
            except OSError:
                pass
