"""Results store conventions: every output records the inputs, the seed (if any) and the package
version that made it.  netCDF files are written atomically."""

from __future__ import annotations

import hashlib
import json
import math
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from slabtrack import __version__
from slabtrack.io.atomic import atomic_path

if TYPE_CHECKING:  # xarray is heavy to import; the CLI only needs it when it writes results
    import xarray as xr


def provenance(inputs: Any = None, seed: int | None = None, **extra: Any) -> dict[str, str | int]:
    """Attributes to store with any result: package version, time, machine, inputs (JSON), seed."""
    attrs: dict[str, str | int] = {
        "slabtrack_version": __version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    if inputs is not None:
        attrs["inputs_json"] = to_json(inputs)
    if seed is not None:
        attrs["seed"] = int(seed)
    for key, value in extra.items():
        attrs[key] = value if isinstance(value, (str, int, float)) else to_json(value)
    return attrs


def to_json(obj: Any) -> str:
    """JSON of pydantic models, dataclasses, numpy scalars and plain containers.  Always valid JSON: a
    non-finite float becomes ``null`` (see :func:`finite_json_data`)."""
    return json.dumps(finite_json_data(plain_data(obj)), sort_keys=True, allow_nan=False)


def finite_json_data(obj: Any, path: str = "") -> Any:
    """``obj`` (plain data) with every NaN/±inf replaced by ``None``; a dict that held one gains
    ``"<key>_reason": "not finite: nan"`` beside it, so a reader sees why the value is missing.
    (JSON has no NaN/Infinity; Python's ``json`` would write them and break other parsers.)"""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        out: dict[str, Any] = {}
        for k, v in obj.items():
            clean = finite_json_data(v)
            out[k] = clean
            bad = _first_non_finite(v)
            if bad is not None and f"{k}_reason" not in obj:
                out[f"{k}_reason"] = f"not finite: {bad}"
        return out
    if isinstance(obj, list):
        return [finite_json_data(v) for v in obj]
    return obj


def _first_non_finite(obj: Any) -> str | None:
    if isinstance(obj, float):
        return None if math.isfinite(obj) else str(obj)
    if isinstance(obj, list):
        for v in obj:
            if isinstance(v, float) and not math.isfinite(v):
                return str(v)
    return None


def plain_data(obj: Any) -> Any:
    """Plain JSON-able data (dicts, lists, numbers, strings) from pydantic models, dataclasses,
    numpy arrays and scalars, paths."""
    import dataclasses

    import numpy as np

    if hasattr(obj, "model_dump"):
        return plain_data(obj.model_dump())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return plain_data(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): plain_data(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain_data(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_netcdf(dataset: xr.Dataset, target: str | Path, checksum: bool = False) -> Path:
    """Write ``dataset`` to ``target`` atomically (temp file + rename); with ``checksum`` the hash of
    its data is stored in the :data:`CHECKSUM_ATTR` attribute (checked by :func:`verify_netcdf`)."""
    if checksum:
        dataset = dataset.copy()
        dataset.attrs[CHECKSUM_ATTR] = dataset_checksum(dataset)
    with atomic_path(target) as tmp:
        dataset.to_netcdf(tmp)
    return Path(target)


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Load a results file fully into memory (the file is closed on return)."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.load()


#: Attribute of a run file holding the hash of its data (:func:`dataset_checksum`).
CHECKSUM_ATTR = "content_sha256"


def dataset_checksum(dataset: xr.Dataset) -> str:
    """SHA-256 of a dataset's data variables and coordinates (names, dtypes, shapes, values), stable
    through a netCDF round trip: strings are hashed as text, numbers as little-endian bytes."""
    import numpy as np

    h = hashlib.sha256()
    for name in sorted(map(str, dataset.variables)):
        arr = np.asarray(dataset[name].values)
        h.update(name.encode())
        h.update(repr(arr.shape).encode())
        if arr.dtype.kind in "OUS":
            h.update(json.dumps([v.decode() if isinstance(v, bytes) else str(v) for v in arr.ravel().tolist()]).encode())
        else:
            if arr.dtype.kind == "b":
                arr = arr.astype(np.int8)
            h.update(arr.dtype.newbyteorder("<").str.encode())
            h.update(np.ascontiguousarray(arr.astype(arr.dtype.newbyteorder("<"))).tobytes())
    return h.hexdigest()


def file_checksum(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def verify_netcdf(path: str | Path) -> str | None:
    """``None`` if ``path`` is a readable results file whose data match its recorded checksum (files
    written before checksums were recorded are checked for readability only), else the reason."""
    import xarray as xr

    p = Path(path)
    try:
        if p.stat().st_size == 0:
            return "empty file"
        with xr.open_dataset(p) as ds:
            ds.load()
            want = ds.attrs.get(CHECKSUM_ATTR)
            if want is not None and dataset_checksum(ds) != want:
                return "data do not match the recorded checksum"
            for key in ("params_json", "options_json", "inputs_json"):
                if key in ds.attrs:
                    json.loads(ds.attrs[key])
    except Exception as err:  # noqa: BLE001 — any failure to read is a corrupt file
        return f"unreadable ({type(err).__name__}: {' '.join(str(err).split())[:120]})"
    return None
