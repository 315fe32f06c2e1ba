"""Helpers shared by the CLI command modules: JSON output, config loading from options, progress."""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from slabtrack.config import SlabtrackConfig, load_config
from slabtrack.io.results import _plain

#: Human-readable output goes to stdout; progress and diagnostics to stderr so that --json stays clean.
console = Console()
err_console = Console(stderr=True)


def emit_json(obj: Any) -> None:
    """Print ``obj`` as one JSON document on stdout."""
    sys.stdout.write(json.dumps(_plain(obj), indent=None) + "\n")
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


@contextmanager
def progress_bar(description: str, total: int | None, enabled: bool = True) -> Iterator[Any]:
    """A rich progress bar on stderr; yields ``advance(n=1)``.  Disabled output yields a no-op."""
    if not enabled:
        yield lambda n=1: None
        return
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with Progress(*columns, console=err_console, transient=True) as prog:
        task = prog.add_task(description, total=total)
        yield lambda n=1: prog.advance(task, n)
