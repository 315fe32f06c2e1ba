"""Fixed-interface substructure modes shared between the CMS solves of one basis
(:mod:`slabtrack.modal.cms`, :mod:`slabtrack.modal.symmetric`)."""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import scipy.sparse as sp


class SubstructureStore:
    """Fixed-interface modes (μ_s, Φ_s) shared between the CMS solves of one basis, in files of a folder.

    Why: the parity classes of a mirror-symmetric track (:mod:`slabtrack.modal.symmetric`) that differ only
    in the parity of the reflection across x = 0 have the same K_ss, M_ss for every substructure that does
    not touch that plane (all but the centre one): their fixed-interface modes — most of a class solve —
    are computed once.  Files, not memory: the classes run in forked processes (and the Φ_s are large).
    An entry is named by a digest of the exact bytes of K_ss, M_ss and the solver options, so a hit is the
    result the solve would give."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    @classmethod
    def temporary(cls) -> SubstructureStore:
        return cls(tempfile.mkdtemp(prefix="slabtrack-cms-"))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    @staticmethod
    def key(Kss: sp.spmatrix, Mss: sp.spmatrix, options: tuple) -> str:
        h = hashlib.sha256(repr(options).encode())
        for A in (Kss, Mss):
            A = sp.csc_matrix(A, copy=True)
            A.sum_duplicates()
            A.sort_indices()
            h.update(repr((A.shape, A.dtype.str, A.indptr.dtype.str)).encode())
            for arr in (A.indptr, A.indices, A.data):
                h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()

    def get(self, key: str) -> tuple[np.ndarray, np.ndarray] | None:
        path = self.folder / f"{key}.npz"
        try:
            with np.load(path) as data:
                return data["mu"], data["Phi"]
        except (OSError, KeyError, ValueError, zipfile.BadZipFile):  # absent or unreadable: solve
            return None

    def put(self, key: str, mu: np.ndarray, Phi: np.ndarray) -> None:
        tmp = self.folder / f".{key}.{os.getpid()}.npz"  # a scratch folder: no fsync, renamed whole
        try:
            np.savez(tmp, mu=mu, Phi=Phi)
            os.replace(tmp, self.folder / f"{key}.npz")
        except OSError:  # e.g. a full temporary disk: the store only saves time, the other classes solve
            tmp.unlink(missing_ok=True)
