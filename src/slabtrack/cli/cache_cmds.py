"""CLI commands ``slabtrack cache path|list|clear``: where the modal-basis cache lives
(``modal.cache_dir``, else ``SLABTRACK_CACHE_DIR``, else ``$XDG_CACHE_HOME/slabtrack`` or
``~/.cache/slabtrack``), what it holds and how to empty it (docs/user_guide.md, Cache).

One entry is one cached basis: ``modal-<key>.npz`` and its side files ``modal-<key>.<name>.npy`` (mode
shapes, reuse seeds), tens to hundreds of MB for the 3D model.  ``clear`` deletes only such files,
never anything else that happens to be in the folder.  The folder is also announced once, on the first
use by a command that computes a basis (:func:`announce_new_cache`).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from slabtrack.cli.common import ConfigOption, JsonOption, config_from_options, console, emit_json, is_quiet
from slabtrack.errors import SlabtrackInputError

#: Prefix of every file of a cache entry (``slabtrack.modal.cache``).
ENTRY_PREFIX = "modal-"


@dataclass(frozen=True)
class CacheEntry:
    """One cached modal basis: its key, files, total size (bytes) and last modification (Unix time, s)."""

    key: str
    files: tuple[Path, ...]
    size_bytes: int
    modified_unix_s: float

    def to_dict(self) -> dict:
        return {"key": self.key, "files": [str(f) for f in self.files], "size_bytes": self.size_bytes,
                "modified_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(self.modified_unix_s))}


def cache_dir_of(config: Path | None) -> tuple[Path, str]:
    """The cache folder of ``config`` (or of the defaults) and where it comes from.

    Parameters
    ----------
    config : Path or None
        The TOML config file of ``--config`` (None: the defaults).

    Returns
    -------
    tuple of (Path, str)
        The folder and its source: ``"modal.cache_dir"``, ``"SLABTRACK_CACHE_DIR"`` or ``"default"``."""
    from slabtrack.modal.cache import default_cache_dir

    cfg = config_from_options(config)
    if cfg.modal.cache_dir:
        return Path(cfg.modal.cache_dir), "modal.cache_dir"
    import os

    source = "SLABTRACK_CACHE_DIR" if os.environ.get("SLABTRACK_CACHE_DIR") else "default"
    return default_cache_dir(), source


def cache_entries(folder: Path) -> list[CacheEntry]:
    """The entries in ``folder``, largest first (an absent folder holds none).

    Parameters
    ----------
    folder : Path
        The modal cache folder.

    Returns
    -------
    list of CacheEntry
        One per cache key: its files, their total size in bytes and the newest modification time."""
    groups: dict[str, list[Path]] = {}
    if folder.is_dir():
        for f in folder.iterdir():
            if f.is_file() and f.name.startswith(ENTRY_PREFIX):
                groups.setdefault(f.name[len(ENTRY_PREFIX):].split(".")[0], []).append(f)
    out = []
    for key, files in groups.items():
        stats = [f.stat() for f in files]
        out.append(CacheEntry(key, tuple(sorted(files)), sum(s.st_size for s in stats),
                              max(s.st_mtime for s in stats)))
    return sorted(out, key=lambda e: (-e.size_bytes, e.key))


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


_announced: set[str] = set()


def announce_new_cache(folder: Path) -> None:
    """One stderr line naming the cache folder when it holds no basis yet (the first use), once per
    process; not with ``--quiet``.

    Parameters
    ----------
    folder : Path
        The modal cache folder about to be used."""
    if is_quiet() or str(folder) in _announced or cache_entries(folder):
        return
    _announced.add(str(folder))
    sys.stderr.write(f"modal bases are cached in {folder} (see slabtrack cache list / clear)\n")


def path_cmd(config: ConfigOption = None, json_out: JsonOption = False) -> int:
    """Print the folder of the modal-basis cache (modal.cache_dir, SLABTRACK_CACHE_DIR or ~/.cache/slabtrack)."""
    folder, source = cache_dir_of(config)
    if json_out:
        emit_json({"path": str(folder), "source": source, "exists": folder.is_dir()})
    else:
        console.print(str(folder), soft_wrap=True)
    return 0


def list_cmd(config: ConfigOption = None, json_out: JsonOption = False) -> int:
    """List the cached modal bases: key, size and age, largest first, and the total."""
    folder, _ = cache_dir_of(config)
    entries = cache_entries(folder)
    total = sum(e.size_bytes for e in entries)
    if json_out:
        emit_json({"path": str(folder), "n_entries": len(entries), "size_bytes": total,
                   "entries": [e.to_dict() for e in entries]})
        return 0
    console.print(f"{len(entries)} cached bases, {_mb(total)} in {folder}", soft_wrap=True)
    for e in entries:
        console.print(f"  {e.key}  {_mb(e.size_bytes):>10}  {e.to_dict()['modified_utc']}  ({len(e.files)} files)")
    return 0


def clear_cmd(
    config: ConfigOption = None,
    older_than_days: Annotated[float | None, typer.Option(
        "--older-than-days", help="Only entries not modified for this many days, d (default: all).")] = None,
    yes: Annotated[bool, typer.Option("--yes", help="Really delete (without it nothing is deleted).")] = False,
    json_out: JsonOption = False,
) -> int:
    """Delete cached modal bases (they are recomputed when needed); only the cache's own files go."""
    if older_than_days is not None and not (older_than_days >= 0 and older_than_days < float("inf")):
        raise SlabtrackInputError("--older-than-days", f"must be a finite number of days ≥ 0, got {older_than_days}")
    folder, _ = cache_dir_of(config)
    cutoff = time.time() - older_than_days * 86400.0 if older_than_days is not None else float("inf")
    chosen = [e for e in cache_entries(folder) if e.modified_unix_s <= cutoff]
    size = sum(e.size_bytes for e in chosen)
    if not yes:
        raise SlabtrackInputError("--yes", f"would delete {len(chosen)} cached bases ({_mb(size)}) in {folder}; "
                                  "pass --yes to delete them")
    for e in chosen:
        for f in e.files:
            f.unlink(missing_ok=True)
    if json_out:
        emit_json({"path": str(folder), "n_deleted": len(chosen), "size_bytes": size})
    else:
        console.print(f"deleted {len(chosen)} cached bases ({_mb(size)}) from {folder}", soft_wrap=True)
    return 0


def register(app: typer.Typer) -> None:
    """Add the ``cache`` sub-app and its commands to the root app."""
    cache_app = typer.Typer(help="The modal-basis cache: where it is, what it holds, emptying it.",
                            no_args_is_help=True)
    cache_app.command("path")(path_cmd)
    cache_app.command("list")(list_cmd)
    cache_app.command("clear")(clear_cmd)
    app.add_typer(cache_app, name="cache")
