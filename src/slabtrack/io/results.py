"""Results store conventions: every output records the inputs, the seed (if any) and the package
version that made it.  netCDF files are written atomically and are self-describing after the CF
conventions (:func:`describe`): ``units`` and ``long_name`` on every variable and coordinate (string
and flag variables carry no units), ``flag_values``/``flag_meanings`` on flags, scalar results as
0-d variables with their attributes beside the JSON ``summary`` attribute."""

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


# ------------------------------------------------------------------------------- CF attributes
#: The CF conventions version the files follow (global attribute ``Conventions``).
CF_CONVENTIONS = "CF-1.10"

#: units (None: a string variable) and long_name of the variables and coordinates of the results files,
#: by name: passages, stress fields, receivers, study runs and the report's tasks.  Names not listed
#: here are described from their unit suffix (:data:`UNIT_SUFFIXES`).
VARIABLES: dict[str, tuple[str | None, str]] = {
    # passage (slabtrack.dynamics.interaction.Passage)
    "time": ("s", "time since the start of the passage"),
    "time_eta": ("s", "time of the saved modal coordinates and receiver samples"),
    "contact": (None, "wheel-rail contact"),
    "vehicle_dof": (None, "vehicle degree of freedom"),
    "contact_force": ("N", "wheel-rail contact force (compression positive)"),
    "contact_x": ("m", "position of the wheel-rail contact along the track"),
    "rail_displacement": ("m", "rail deflection at the contact (downward positive)"),
    "irregularity": ("m", "rail irregularity at the contact (a dip positive)"),
    "vehicle_x": ("m", "vehicle displacements (translations in m, rotations in rad)"),
    "contact_rail": ("1", "index of the rail under the contact"),
    "eta_real": ("kg^0.5 m", "real part of the complex modal coordinate (mass-normalised modes)"),
    "eta_imag": ("kg^0.5 m", "imaginary part of the complex modal coordinate (mass-normalised modes)"),
    "lam_real": ("s-1", "real part of the complex eigenvalue (minus the decay rate)"),
    "lam_imag": ("rad s-1", "imaginary part of the complex eigenvalue (damped angular frequency)"),
    "mode_weight": ("1", "weight of the mode in q = sum weight Re(phi eta) (2: a conjugate pair)"),
    "mode": ("1", "mode number, by increasing |eigenvalue|"),
    "mode_frequency": ("Hz", "damped natural frequency of the mode, Im(eigenvalue) / 2 pi"),
    "receiver": (None, "receiver name"),
    "receiver_x": ("m", "receiver position along the track"),
    "receiver_y": ("m", "receiver lateral position"),
    "receiver_rail": ("1", "index of the rail the receiver reads"),
    # stress field (slabtrack.stress.field.StressField)
    "x": ("m", "position along the track"),
    "y": ("m", "lateral position"),
    "z": ("m", "vertical position (downward positive)"),
    "point": ("1", "evaluation point"),
    "panel_id": ("1", "panel number of the point (-1: roadbed)"),
    "thickness": ("m", "layer thickness at the point"),
    "max_Mxx": ("N m m-1", "maximum over time of the longitudinal bending moment per unit width (sagging positive)"),
    "min_Mxx": ("N m m-1", "minimum over time of the longitudinal bending moment per unit width"),
    "max_Myy": ("N m m-1", "maximum over time of the lateral bending moment per unit width (sagging positive)"),
    "min_Myy": ("N m m-1", "minimum over time of the lateral bending moment per unit width"),
    "max_sigma1": ("Pa", "maximum over time and both faces of the largest principal stress"),
    "t_max_Mxx": ("s", "time of the maximum longitudinal moment"),
    "t_max_Myy": ("s", "time of the maximum lateral moment"),
    "t_max_sigma1": ("s", "time of the maximum principal stress"),
    "cells": ("1", "point numbers of each element"),
    "seat_x": ("m", "rail seat position along the track"),
    "rail_y": ("m", "lateral rail position"),
    "frame": ("s", "time of the saved frame"),
    "force_component": (None, "membrane force component"),
    "moment_component": (None, "moment component"),
    # static design (report tasks, study tasks)
    "panel_class": (None, "concrete class of the panel"),
    "limiting": (None, "limiting check of the optimum"),
    "axle_load_t": ("t", "axle load"),
    "t1": ("m", "panel thickness t1"),
    "t2": ("m", "roadbed thickness t2"),
    "min_sf": ("1", "smallest safety factor of the static checks"),
    # run parameters stored beside the results
    "seed": ("1", "seed of the random irregularity"),
    "realisation": ("1", "realisation number of the irregularity"),
    "speed": ("m s-1", "vehicle speed"),
    "track_class": (None, "track irregularity class"),
    "panel_state": (None, "panel state (uncracked or cracked equivalent panel)"),
    "model": (None, "track model (2d beams or 3d shells)"),
}

#: Name endings that carry the unit (the project's naming rule), longest first: ending → (units, what
#: the ending says, kept out of the long_name).
UNIT_SUFFIXES: tuple[tuple[str, str], ...] = (
    ("_Nm_per_m", "N m m-1"), ("_N_per_m3", "N m-3"), ("_kg_per_m", "kg m-1"), ("_m_s", "m s-1"),
    ("_kmh", "km h-1"), ("_MPa", "MPa"), ("_Pa", "Pa"), ("_hz", "Hz"), ("_Hz", "Hz"), ("_mm", "mm"),
    ("_kg", "kg"), ("_N", "N"), ("_m", "m"), ("_s", "s"), ("_t", "t"), ("_ratio", "1"),
)

#: Flag variables: name → (values, meanings); CF flags carry no units.
FLAGS: dict[str, tuple[tuple[int, ...], str]] = {
    "eval_mask": ((0, 1), "outside_evaluation_zone inside_evaluation_zone"),
    "face_sigma1": ((0, 1), "top_face bottom_face"),
    "feasible": ((0, 1), "infeasible feasible"),
    "passed": ((0, 1), "failed passed"),
}


def _long_name(name: str) -> tuple[str | None, str]:
    """(units, long_name) of a variable not in :data:`VARIABLES`, from its unit suffix and prefixes."""
    units = None
    base = name
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            units, base = unit, name[: -len(suffix)]
            break
    if units is None and (name.startswith(("n_", "sf_")) or "_ratio" in name or name.endswith(("_factor", "_index"))):
        units = "1"
    words = base.replace("sf_", "safety factor ").replace("_", " ").strip()
    return units, words


def describe(dataset: xr.Dataset) -> xr.Dataset:
    """``dataset`` with CF attributes filled in where missing (a copy; existing attributes win).

    Every variable and coordinate gets a ``long_name``; numeric ones get ``units`` (from
    :data:`VARIABLES`, else from the unit suffix of the name, else none: :func:`undescribed` lists
    them); flags get ``flag_values``/``flag_meanings`` instead; a ``limiting_index`` variable takes its
    meanings from the ``check_names`` attribute.  (A result's summary is stored as variables by its
    builder, :func:`summary_variables`, beside the JSON ``summary`` attribute.)"""
    import numpy as np

    ds = dataset.copy()
    for name in list(ds.variables):
        var = ds[name]
        attrs = dict(var.attrs)
        is_text = var.dtype.kind in "OUS"
        if name in FLAGS or name == "limiting_index":
            values, meanings = FLAGS.get(name, (None, None))
            if name == "limiting_index":
                checks = str(ds.attrs.get("check_names", "")).split(",")
                values, meanings = tuple(range(len(checks))), " ".join(checks)
            attrs.setdefault("flag_values", np.asarray(values, dtype=var.dtype if var.dtype.kind in "iu" else np.int32))
            attrs.setdefault("flag_meanings", meanings)
            attrs.setdefault("long_name", name.replace("_", " "))
            attrs.pop("units", None)
        else:
            units, long = VARIABLES.get(str(name), _long_name(str(name)))
            attrs.setdefault("long_name", long)
            if not is_text and units is not None:
                attrs.setdefault("units", units)
            if is_text:
                attrs.pop("units", None)
        for key in ("note", "sign"):  # the project's free-text attributes: CF's is ``comment``
            if key in attrs:
                text = attrs.pop(key)
                if text:
                    attrs["comment"] = "; ".join(filter(None, (attrs.get("comment"), str(text))))
        var.attrs = attrs
    ds.attrs.setdefault("Conventions", CF_CONVENTIONS)
    return ds


def undescribed(dataset: xr.Dataset) -> list[str]:
    """Variables and coordinates of ``dataset`` that lack a CF description: no ``long_name``, or a
    numeric non-flag variable without ``units``."""
    bad = []
    for name in dataset.variables:
        var = dataset[name]
        if not var.attrs.get("long_name"):
            bad.append(f"{name}: no long_name")
        if var.dtype.kind not in "OUS" and "flag_values" not in var.attrs and "units" not in var.attrs:
            bad.append(f"{name}: no units")
    return bad


def summary_variables(summary: dict[str, Any], list_dims: dict[str, str] | None = None) -> dict[str, Any]:
    """Data variables for the numbers and strings of a result's ``summary``, with units and long_name:
    0-d for a scalar, 1-d for a list of numbers (along ``list_dims[key]``, else ``<key>_dim0``); nested
    dicts and booleans are left to the JSON attribute."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        units, long = VARIABLES.get(key, _long_name(key))
        attrs = {"long_name": long, **({"units": units} if units and not isinstance(value, str) else {})}
        if isinstance(value, bool):
            continue
        if isinstance(value, (int, float, str)):
            out[key] = ((), value, attrs)
        elif isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value):
            out[key] = (((list_dims or {}).get(key, f"{key}_dim0"),), value, attrs)
    return out


def write_netcdf(dataset: xr.Dataset, target: str | Path, checksum: bool = False) -> Path:
    """Write ``dataset`` to ``target`` atomically (temp file + rename) with its CF attributes
    (:func:`describe`); with ``checksum`` the hash of its data is stored in the :data:`CHECKSUM_ATTR`
    attribute (checked by :func:`verify_netcdf`)."""
    dataset = describe(dataset)
    if checksum:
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
