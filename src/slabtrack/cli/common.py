"""Helpers shared by the CLI command modules: JSON output, config loading from options, up-front checks of
output paths and option combinations, progress on stderr.

Errors name the field one way per source: a CLI option that is not a config field by the flag as typed
(``--realisations``), a value checked by the config schema by its dotted path (``design.t1``)."""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.config.base import flush_warnings, set_quiet
from slabtrack.errors import NumericalCheckError, SlabtrackInputError
from slabtrack.io.results import finite_json_data, plain_data

#: Human-readable output goes to stdout; progress and diagnostics to stderr so that --json stays clean.
console = Console()
err_console = Console(stderr=True)

_state = {"quiet": False}


def set_cli_quiet(quiet: bool) -> None:
    """``slabtrack --quiet``: no warnings and no progress on stderr (errors are always printed)."""
    _state["quiet"] = bool(quiet)
    set_quiet(quiet)


def is_quiet() -> bool:
    return _state["quiet"]


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one valid JSON document on stdout: a non-finite number becomes ``null`` with a
    ``<key>_reason`` beside it; a non-finite top-level value is a numerical-check error (exit 3)."""
    data = plain_data(obj)
    if isinstance(data, float) and not math.isfinite(data):
        raise NumericalCheckError("result", f"the result is not a finite number ({data})")
    if isinstance(data, list) and any(isinstance(v, float) and not math.isfinite(v) for v in data):
        raise NumericalCheckError("result", "the result list contains non-finite numbers")
    text = json.dumps(finite_json_data(data), indent=None, allow_nan=False)
    flush_warnings()
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def config_from_options(config: Path | None, **overrides: dict[str, Any] | None) -> SlabtrackConfig:
    """Load ``config`` (or the defaults) and apply per-section overrides from CLI options.

    ``overrides`` maps a section name to a dict of the options the user gave (``None`` values, i.e.
    options not given, are dropped)."""
    changes: dict[str, Any] = {}
    for section, values in overrides.items():
        if not values:
            continue
        given = {k: v for k, v in values.items() if v is not None}
        if given:
            changes[section] = given
    return load_config(config, changes)


# ---------------------------------------------------------------------------------- option checks
def conflict(first: str, second: str, why: str = "") -> SlabtrackInputError:
    """The error of two options that cannot be combined (names both)."""
    return SlabtrackInputError(first, f"cannot be combined with {second}" + (f" ({why})" if why else ""))


def check_finite(flag: str, value: float | None, *, positive: bool = False, minimum: float | None = None,
                 maximum: float | None = None, unit: str = "") -> float | None:
    """A CLI number that is not a config field: finite, optionally > 0 and within [minimum, maximum]."""
    if value is None:
        return None
    u = f" {unit}" if unit else ""
    if not math.isfinite(value):
        raise SlabtrackInputError(flag, f"must be a finite number, got {value}")
    if positive and not value > 0:
        raise SlabtrackInputError(flag, f"must be > 0{u}, got {value:g}")
    if minimum is not None and value < minimum:
        raise SlabtrackInputError(flag, f"must be ≥ {minimum:g}{u}, got {value:g}")
    if maximum is not None and value > maximum:
        raise SlabtrackInputError(flag, f"must be ≤ {maximum:g}{u}, got {value:g}")
    return float(value)


def check_count(flag: str, value: int, low: int, high: int, hint: str = "") -> int:
    """An integer option within [low, high]; above ``high`` the hint (e.g. ``pass --yes``) is named."""
    if value < low:
        raise SlabtrackInputError(flag, f"must be ≥ {low}, got {value}")
    if value > high:
        raise SlabtrackInputError(flag, f"must be ≤ {high}, got {value}" + (f"; {hint}" if hint else ""))
    return value


def _probe_writable_dir(path: Path, flag: str) -> None:
    """Create ``path`` (and missing parents) and a file in it, then remove what was created: the file
    system is left as it was, and an unwritable target fails before any work."""
    created: list[Path] = []
    p = path
    while not p.exists():
        created.append(p)
        if p.parent == p:
            break
        p = p.parent
    if p.exists() and not p.is_dir():
        raise SlabtrackInputError(flag, f"cannot create {path}: {p} is a file, not a folder")
    try:
        for d in reversed(created):
            d.mkdir()
        fd, probe = tempfile.mkstemp(prefix=".slabtrack-probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise SlabtrackInputError(flag, f"cannot write to {path}: {err.strerror or err}") from None
    finally:
        for d in created:
            try:
                d.rmdir()
            except OSError:
                pass


def check_output_dir(path: Path | str | None, flag: str = "--out") -> Path | None:
    """An output folder that exists as a folder or can be created, and is writable; checked up front
    (nothing is left behind by the check)."""
    if path is None:
        return None
    p = Path(path)
    if str(path).strip() == "":
        raise SlabtrackInputError(flag, "must name a folder")
    if p.exists() and not p.is_dir():
        raise SlabtrackInputError(flag, f"{p} exists and is not a folder")
    _probe_writable_dir(p, flag)
    return p


def check_output_file(path: Path | str | None, flag: str) -> Path | None:
    """An output file whose folder is writable and that is not itself a folder."""
    if path is None:
        return None
    p = Path(path)
    if str(path).strip() == "" or p.name in ("", ".", ".."):
        raise SlabtrackInputError(flag, "must name a file")
    if p.is_dir():
        raise SlabtrackInputError(flag, f"{p} is a folder; name a file")
    if p.exists() and not os.access(p, os.W_OK):
        raise SlabtrackInputError(flag, f"{p} is not writable")
    _probe_writable_dir(p.parent if str(p.parent) else Path("."), flag)
    return p


def check_cache_dir(cfg: SlabtrackConfig) -> None:
    """``modal.cache_dir`` (or ``SLABTRACK_CACHE_DIR``) must be a writable folder: checked before the
    basis is computed rather than after."""
    from slabtrack.modal.cache import default_cache_dir

    target = Path(cfg.modal.cache_dir) if cfg.modal.cache_dir else default_cache_dir()
    field = "modal.cache_dir" if cfg.modal.cache_dir else "SLABTRACK_CACHE_DIR"
    if target.exists() and not target.is_dir():
        raise SlabtrackInputError(field, f"{target} exists and is not a folder")
    _probe_writable_dir(target, field)


# ---------------------------------------------------------------------------------------- progress
def status(message: str) -> None:
    """One progress line on stderr (not with --quiet); the input is accepted by then, so the warnings
    held back during validation are printed first."""
    flush_warnings()
    if not is_quiet():
        sys.stderr.write(f"{message}\n")
        sys.stderr.flush()


@contextmanager
def progress_bar(description: str, total: int | None, enabled: bool = True) -> Iterator[Any]:
    """A rich progress bar on stderr; yields ``advance(n=1)``.  Disabled output (or --quiet) yields a
    no-op.  On a stderr that is not a terminal (a log, CI) it prints plain lines instead: one at the
    start and at most one every 10 s after, so a long command always shows it is alive."""
    flush_warnings()
    if not enabled or is_quiet():
        yield lambda n=1: None
        return
    if not sys.stderr.isatty():
        done = [0, time.monotonic()]
        of = f"/{total}" if total else ""
        status(f"{description}: started")

        def advance(n: int = 1) -> None:
            done[0] += n
            now = time.monotonic()
            if now - done[1] >= 10.0:
                done[1] = now
                status(f"{description}: {done[0]}{of}")

        yield advance
        return
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with Progress(*columns, console=err_console, transient=True) as prog:
        task = prog.add_task(description, total=total)
        yield lambda n=1: prog.advance(task, n)
