"""Atomic file writes: write to a temporary file in the target folder, then rename over the target.

A reader never sees a half-written file, and an interrupted run leaves no partial output behind.
A write that fails because the disk (or the quota) is full raises one ``OSError`` with errno ENOSPC
(EDQUOT) naming the *target* (never the temporary), whatever the writing library raised
(:func:`is_disk_full`)."""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

#: errno values of a full disk or quota.
DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT})
#: Free space below which a failed write is taken for a full disk (HDF5/netCDF report ENOSPC only as
#: "NetCDF: HDF error"), bytes.
FULL_DISK_FREE_BYTES = 1 << 20


def is_disk_full(err: BaseException) -> bool:
    """Whether ``err`` is a full disk or quota (an ``OSError`` with errno ENOSPC or EDQUOT)."""
    return isinstance(err, OSError) and err.errno in DISK_FULL_ERRNOS


def _free_bytes(folder: Path) -> int | None:
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    return st.f_bavail * st.f_frsize


def _as_disk_full(err: BaseException, target: Path) -> OSError | None:
    """The full-disk error naming ``target`` if ``err`` (raised while writing it) is one, else ``None``."""
    if isinstance(err, OSError) and err.errno in DISK_FULL_ERRNOS:
        return OSError(err.errno, err.strerror or os.strerror(err.errno), str(target))
    if isinstance(err, (OSError, RuntimeError)):
        free = _free_bytes(target.parent)
        if free is not None and free < FULL_DISK_FREE_BYTES:
            return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target))
    return None


def fsync_folder(folder: str | Path) -> None:
    """Flush a folder's entries to disk (a rename in it survives a crash); a no-op where unsupported."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    """The process's umask (read without changing it where /proc tells it; else set and restored at
    import, while the process is still single-threaded)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Mode of a finished file: what ``open()`` would give (0666 less the umask), not mkstemp's 0600.
FILE_MODE = 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_path(target: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``target``; on success it is renamed to ``target``.

    On an exception the temporary file is removed and ``target`` is left untouched; a full disk is
    raised as ``OSError(ENOSPC, …, target)``."""
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        # the writer's PID in the name: a clean-up of stale temporaries removes only dead writers' files
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp", dir=target.parent)
    except OSError as err:
        full = _as_disk_full(err, target)
        if full is not None:
            raise full from err
        raise
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as fh:  # on disk before the rename: a crash leaves old or new, whole
            os.fsync(fh.fileno())
        os.chmod(tmp_path, FILE_MODE)
        os.replace(tmp_path, target)
        fsync_folder(target.parent)
    except Exception as err:
        full = _as_disk_full(err, target)
        if full is not None:
            raise full from err
        if isinstance(err, OSError) and err.filename in (str(tmp_path), tmp_path):
            # e.g. the target is a folder: name the file the caller asked for, not our temporary
            raise OSError(err.errno, err.strerror or str(err), str(target)) from err
        raise
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_atomic(target: str | Path, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp_path)`` and move the result to ``target`` atomically."""
    with atomic_path(target) as tmp:
        writer(tmp)
    return Path(target)


def write_text_atomic(target: str | Path, text: str) -> Path:
    return write_atomic(target, lambda p: p.write_text(text, encoding="utf-8"))


def temporary_owner(path: Path) -> int | None:
    """PID of the writer of a temporary made by :func:`atomic_path` (``.<name>.<pid>.<random>.tmp``)."""
    parts = path.name.split(".")
    for part in reversed(parts[:-2]):
        if part.isdigit():
            return int(part)
    return None
