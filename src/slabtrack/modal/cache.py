"""On-disk cache of modal bases, so the same track is never solved twice (docs/modal.md, Cache).

The key is a BLAKE2b hash of
* ``TrackModel.inputs`` (the JSON-able description the builder recorded),
* a fingerprint of the reduced K, C, M themselves (so a builder change that forgot to bump its
  version still misses the cache),
* the modal options that change the result (fmax, real_mode_factor, static_correction, method,
  all_modes), the kept-DOF set and the caller's extras key,
* :data:`MODAL_CODE_VERSION` and the element-code versions.

Files are ``.npz`` (no pickles), written atomically (``slabtrack.io.atomic``); a file that cannot be
read is treated as a miss and rewritten.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from slabtrack import __version__
from slabtrack.fe.elements.beam import BEAM_ELEMENT_VERSION
from slabtrack.fe.model import TrackModel
from slabtrack.io.atomic import atomic_path
from slabtrack.io.results import to_json
from slabtrack.modal.basis import ModalBasis

#: Bump whenever the modal algorithms or the stored layout change.
MODAL_CODE_VERSION = 1

_ARRAY_FIELDS = (
    "lam", "weight", "rail_x", "rail_shapes", "real_frequencies_hz", "projection",
    "residual_flexibility", "real_dofs", "real_shapes", "residual_dofs",
)


def default_cache_dir() -> Path:
    env = os.environ.get("SLABTRACK_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "slabtrack"


def _matrix_fingerprint(h: Any, A: sp.spmatrix | None) -> None:
    if A is None:
        h.update(b"none")
        return
    A = sp.csr_matrix(A)
    A.sort_indices()
    h.update(np.asarray(A.shape, dtype=np.int64).tobytes())
    for arr in (A.indptr, A.indices, A.data):
        h.update(np.ascontiguousarray(arr).tobytes())


def cache_key(model: TrackModel, options: dict[str, Any], keep_dofs: np.ndarray | None = None) -> str:
    """Hex key of a modal basis of ``model`` with the result-changing ``options``."""
    element_versions = {"beam": BEAM_ELEMENT_VERSION}
    try:  # the shell element of the 3D builder, when present
        from slabtrack.fe.elements import shell8  # type: ignore[attr-defined]

        element_versions["shell8"] = getattr(shell8, "SHELL8_ELEMENT_VERSION", 0)
    except Exception:  # noqa: BLE001 - absent module: nothing to record
        pass
    head = {
        "modal_code_version": MODAL_CODE_VERSION,
        "elements": element_versions,
        "inputs": model.inputs,
        "options": options,
    }
    h = hashlib.blake2b(digest_size=20)
    h.update(to_json(head).encode())
    for A in (model.K, model.C, model.M):
        _matrix_fingerprint(h, A)
    if keep_dofs is not None:
        h.update(np.ascontiguousarray(np.asarray(keep_dofs, dtype=np.int64)).tobytes())
    return h.hexdigest()


def cache_folder(cache_dir: str | Path | None = None) -> Path:
    """The cache folder: ``cache_dir``, or :func:`default_cache_dir` when it is None."""
    return Path(cache_dir) if cache_dir is not None else default_cache_dir()


def cache_path(key: str, cache_dir: str | Path | None = None) -> Path:
    """The cache file of ``key`` in ``cache_dir`` (default: :func:`default_cache_dir`)."""
    return cache_folder(cache_dir) / f"modal-{key}.npz"


def save_basis(basis: ModalBasis, key: str, cache_dir: str | Path | None = None) -> Path:
    """Write ``basis`` atomically to the cache; returns the file."""
    arrays: dict[str, np.ndarray] = {}
    for name in _ARRAY_FIELDS:
        value = getattr(basis, name)
        if value is not None:
            arrays[name] = np.asarray(value)
    files = []
    for name, value in basis.extras.items():
        if _mapped_at(value, _side_file(key, cache_dir, name)):
            files.append(name)  # streamed into the cache already: the .npz names it
        else:
            arrays[f"extra__{name}"] = np.asarray(value)
    if basis.full_shapes is not None:
        if not _mapped_at(basis.full_shapes, _side_file(key, cache_dir, "Phi")):
            np.save(_side_file(key, cache_dir, "Phi"), np.asarray(basis.full_shapes))
        arrays["full_shapes_file"] = np.frombuffer(b"Phi", dtype=np.uint8)
    arrays["extras_files_json"] = np.frombuffer(json.dumps(files).encode(), dtype=np.uint8)
    meta = dict(basis.meta)
    meta.pop("cache_hit", None)
    arrays["meta_json"] = np.frombuffer(to_json(meta).encode(), dtype=np.uint8)
    arrays["key"] = np.frombuffer(key.encode(), dtype=np.uint8)
    arrays["slabtrack_version"] = np.frombuffer(__version__.encode(), dtype=np.uint8)
    target = cache_path(key, cache_dir)
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
    return target


def load_basis(key: str, cache_dir: str | Path | None = None) -> ModalBasis | None:
    """The cached basis for ``key``, or ``None`` (missing, unreadable or a key mismatch)."""
    path = cache_path(key, cache_dir)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if bytes(data["key"]).decode() != key:
                return None
            fields = {name: data[name] for name in _ARRAY_FIELDS if name in data.files}
            extras = {name[7:]: data[name] for name in data.files if name.startswith("extra__")}
            meta = json.loads(bytes(data["meta_json"]).decode())
            side = json.loads(bytes(data["extras_files_json"]).decode()) if "extras_files_json" in data.files else []
            has_full = "full_shapes_file" in data.files
        # streamed extras (and the full Φ) are side files, mapped, never read whole; a missing one
        # is a miss (a consumer never gets a basis lacking its rows)
        for name in side:
            extras[name] = np.load(_side_file(key, cache_dir, name), mmap_mode="r")
        full = np.load(_side_file(key, cache_dir, "Phi"), mmap_mode="r") if has_full else None
    except Exception:  # noqa: BLE001 - a corrupt cache file is a miss, never an error
        return None
    for name in ("projection", "residual_flexibility", "real_dofs", "real_shapes", "residual_dofs"):
        fields.setdefault(name, None)
    return ModalBasis(meta=meta, extras=extras, full_shapes=full, **fields)


def _side_file(key: str, cache_dir: str | Path | None, name: str) -> Path:
    return cache_folder(cache_dir) / f"modal-{key}.{name}.npy"


def _mapped_at(value: Any, path: Path) -> bool:
    fn = getattr(value, "filename", None)
    return isinstance(value, np.memmap) and fn is not None and Path(fn).resolve() == path.resolve()
