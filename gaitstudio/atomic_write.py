"""Files written whole or not at all, and nothing left behind by a crash.

:func:`write_text_atomic` writes a temporary file in the target's folder
(``.NAME.PID.XXXXXXXX.tmp``), flushes it to disk, renames it over the
target and then flushes the folder too, so that after a power cut the
folder holds the old file or the new one, never a part. A process killed
between the write and the rename (``kill -9``) leaves its temporary file;
:func:`remove_stale_temp_files` removes such files, and runs before every
write and when the web app starts: a temporary file is stale when the
process named in it is gone, or when it is over :data:`STALE_TEMP_S` old
(a live writer's file is a few milliseconds old).
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import time
from pathlib import Path

STALE_TEMP_S = 60.0
"""A temporary file older than this [s] is stale whoever wrote it."""

_TEMP = re.compile(r"^\.(?P<name>.+?)\.(?:(?P<pid>\d+)\.)?[A-Za-z0-9_]{6,}\.tmp$")
"""``.NAME.PID.RANDOM.tmp`` (and ``.NAME.RANDOM.tmp`` of earlier versions)."""


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists (a reused pid counts as alive)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. another user's process
        return True
    return True


def remove_stale_temp_files(folder: Path, suffix: str = ".yaml") -> list[Path]:
    """Remove the stale temporary files of :func:`write_text_atomic` for
    targets ending in ``suffix`` in ``folder``; returns those removed.
    A missing folder has none."""
    removed: list[Path] = []
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    for entry in entries:
        match = _TEMP.match(entry.name)
        if match is None or not match["name"].endswith(suffix):
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            pid = match["pid"]
            stale = (pid is not None and not _alive(int(pid))) or (
                now - entry.stat(follow_symlinks=False).st_mtime > STALE_TEMP_S
            )
            if stale:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except FileNotFoundError:  # removed meanwhile (another process cleaning)
            continue
    return removed


def _fsync_folder(folder: Path) -> None:
    """Flush a folder's entries (the rename) to disk, where the OS allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):  # e.g. a file system that cannot
            os.fsync(fd)
    finally:
        os.close(fd)


def write_text_atomic(target: Path, text: str, mode: int = 0o644) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically, with file ``mode``;
    the temporary file is removed if anything fails before the rename.

    Returns:
        ``target``.
    """
    folder = target.parent if str(target.parent) else Path(".")
    remove_stale_temp_files(folder, suffix=target.suffix or ".tmp")
    fd, temp_name = tempfile.mkstemp(
        prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp", dir=folder
    )
    try:
        os.fchmod(fd, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp_name, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temp_name)
        raise
    _fsync_folder(folder)
    return target


__all__ = ["STALE_TEMP_S", "remove_stale_temp_files", "write_text_atomic"]
