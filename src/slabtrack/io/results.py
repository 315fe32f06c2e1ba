"""Results store conventions: every output records the inputs, the seed (if any) and the package
version that made it.  netCDF files are written atomically."""

from __future__ import annotations

import json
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
    """JSON of pydantic models, dataclasses, numpy scalars and plain containers."""
    return json.dumps(_plain(obj), sort_keys=True)


def _plain(obj: Any) -> Any:
    import dataclasses

    import numpy as np

    if hasattr(obj, "model_dump"):
        return _plain(obj.model_dump())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return _plain(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_netcdf(dataset: xr.Dataset, target: str | Path) -> Path:
    """Write ``dataset`` to ``target`` atomically (temp file + rename)."""
    with atomic_path(target) as tmp:
        dataset.to_netcdf(tmp)
    return Path(target)


def read_netcdf(path: str | Path) -> xr.Dataset:
    """Load a results file fully into memory (the file is closed on return)."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.load()
