"""Atomic writes leave nothing behind (atomic_write.py, used by save_gait)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

import gaitstudio.atomic_write as atomic_write
from gaitstudio.atomic_write import STALE_TEMP_S, remove_stale_temp_files, write_text_atomic
from gaitstudio.gait.files import load_gait, load_library, save_gait

ROOT = Path(__file__).resolve().parent.parent

_KILLED_SAVE = """
import os, signal, sys
from gaitstudio.gait.files import load_library, save_gait
gait = load_library()["tripod"]
os.replace = lambda *a: os.kill(os.getpid(), signal.SIGKILL)  # kill -9 before the rename
save_gait(gait, sys.argv[1])
"""


def _temps(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_a_save_killed_before_its_rename_is_cleaned_by_the_next_write(tmp_path: Path) -> None:
    target = tmp_path / "tripod.yaml"
    done = subprocess.run(
        [sys.executable, "-c", _KILLED_SAVE, str(target)], cwd=ROOT, timeout=60, check=False
    )
    assert done.returncode == -9 and not target.exists()
    (left,) = _temps(tmp_path)  # what 23 of 30 kill -9 races left
    assert left.startswith(".tripod.yaml.")
    old = tmp_path / ".wave.yaml.abc12345.tmp"  # an earlier version's, long stale
    old.write_text("x")
    os.utime(old, (time.time() - 2 * STALE_TEMP_S,) * 2)
    live = tmp_path / f".hind.yaml.{os.getpid()}.zzz99999.tmp"  # a live writer's: kept
    live.write_text("x")
    other = tmp_path / ".notes.txt.1.abcdef12.tmp"  # not a gait's
    other.write_text("x")
    gait = load_library()["tripod"]
    save_gait(gait, target)
    assert load_gait(target) == gait
    assert _temps(tmp_path) == sorted([live.name, other.name])


def test_the_folder_is_flushed_after_the_rename(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    synced: list[tuple[str, bool]] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd: int) -> None:
        synced.append(("fsync", stat.S_ISDIR(os.fstat(fd).st_mode)))
        real_fsync(fd)

    def replace(src: str, dst: str) -> None:
        synced.append(("rename", False))
        real_replace(src, dst)

    monkeypatch.setattr(atomic_write.os, "fsync", fsync)
    monkeypatch.setattr(atomic_write.os, "replace", replace)
    write_text_atomic(tmp_path / "a.yaml", "name: a\n")
    assert synced == [("fsync", False), ("rename", False), ("fsync", True)]
    assert (tmp_path / "a.yaml").read_text() == "name: a\n"
    assert stat.S_IMODE((tmp_path / "a.yaml").stat().st_mode) == 0o644


def test_a_failed_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*_args: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic_write.os, "replace", fail)
    with pytest.raises(OSError, match="No space"):
        write_text_atomic(tmp_path / "a.yaml", "name: a\n")
    assert list(tmp_path.iterdir()) == []
    assert remove_stale_temp_files(tmp_path / "missing") == []
