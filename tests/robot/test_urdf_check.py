"""Hostile robot folders: URDF size, runaway parses, files outside the folder
(robot/urdf_check.py, through robot.spec.load_robot_spec as every command loads it)."""

from __future__ import annotations

import os
import re
import shutil
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import pytest

from gaitstudio.errors import FileFormatError
from gaitstudio.limits import MAX_URDF_BYTES
from gaitstudio.robot.spec import load_robot_spec
from gaitstudio.robot.urdf_check import read_urdf

DAISY_DIR = Path(__file__).resolve().parents[2] / "robots" / "daisy"
BOX = '<geometry><box size="0.5 0.32 0.08"/></geometry>'


def _robot(tmp_path: Path, edit: Callable[[str], str]) -> Path:
    """A copy of Daisy's folder whose URDF text is ``edit(text)``."""
    folder = tmp_path / "robot"
    shutil.copytree(DAISY_DIR, folder)
    urdf = folder / "daisy.urdf"
    urdf.write_text(edit(urdf.read_text()))
    return folder


def _refused_fast(folder: Path) -> tuple[FileFormatError, float, float]:
    """The refusal of ``folder``, its time [s] and traced peak memory [bytes]."""
    start = time.perf_counter()
    with pytest.raises(FileFormatError) as info:
        load_robot_spec(folder)
    elapsed = time.perf_counter() - start
    tracemalloc.start()
    try:
        with pytest.raises(FileFormatError):
            load_robot_spec(folder)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return info.value, elapsed, peak


def _mesh(filename: str) -> Callable[[str], str]:
    return lambda text: text.replace(BOX, f'<geometry><mesh filename="{filename}"/></geometry>', 1)


def test_daisy_reads_with_its_names() -> None:
    summary = read_urdf(DAISY_DIR / "daisy.urdf", DAISY_DIR)
    assert summary.root == "base_link" and "L1_foot" in summary.links
    assert summary.joints["L1_J1_base"] == "revolute" and summary.files == ()


def test_a_mesh_inside_the_folder_is_accepted(tmp_path: Path) -> None:
    folder = _robot(tmp_path, _mesh("meshes/body.stl"))
    (folder / "meshes").mkdir()
    (folder / "meshes" / "body.stl").write_bytes(b"solid body\nendsolid body\n")
    assert load_robot_spec(folder).name == "daisy"
    assert read_urdf(folder / "daisy.urdf", folder).files == (folder / "meshes" / "body.stl",)


@pytest.mark.parametrize(
    ("filename", "words"),
    [
        ("../../../../../../etc/passwd", "inside the robot folder"),
        ("/etc/passwd", "inside the robot folder"),
        ("package://daisy/meshes/body.stl", "package:// URL"),
        ("file:///etc/passwd", "file:// URL"),
        ("https://example.com/body.stl", "https:// URL"),
        ("meshes/missing.stl", "not found"),
        ("outside.stl", "inside the robot folder"),  # a link in the folder, to /etc/passwd
    ],
)
def test_mesh_paths_outside_the_folder_refused(tmp_path: Path, filename: str, words: str) -> None:
    folder = _robot(tmp_path, _mesh(filename))
    os.symlink("/etc/passwd", folder / "outside.stl")
    error, elapsed, _ = _refused_fast(folder)
    assert error.file == str(folder / "daisy.urdf")
    assert error.field == "link 'base_link' <mesh> filename" and error.line == 22
    assert words in str(error) and elapsed < 2.0


def _meshes_everywhere(text: str) -> str:
    """Every cylinder geometry gets a mesh of its own, b0.stl, b1.stl, ..."""
    count = iter(range(1000))
    return re.sub(
        "<geometry><cylinder",
        lambda _m: f'<geometry><mesh filename="b{next(count)}.stl"/><cylinder',
        text,
    )


def test_meshes_are_bounded_one_by_one_and_together(tmp_path: Path) -> None:
    from gaitstudio.limits import MAX_MESH_BYTES, MAX_MESHES_BYTES

    folder = _robot(tmp_path, _mesh("big.stl"))
    with open(folder / "big.stl", "wb") as handle:
        handle.truncate(MAX_MESH_BYTES + 1)  # sparse: nothing written
    error, elapsed, _ = _refused_fast(folder)
    assert f"a file of at most {MAX_MESH_BYTES} bytes" in str(error) and elapsed < 2.0
    folder = _robot(tmp_path / "all", _meshes_everywhere)
    count = (folder / "daisy.urdf").read_text().count("<mesh ")
    assert count * MAX_MESH_BYTES > MAX_MESHES_BYTES
    for i in range(count):
        with open(folder / f"b{i}.stl", "wb") as handle:
            handle.truncate(MAX_MESH_BYTES)
    error, elapsed, _ = _refused_fast(folder)
    assert "in all" in str(error) and error.field.endswith("<mesh> filename") and elapsed < 2.0


def test_the_urdf_itself_must_be_inside_the_folder(tmp_path: Path) -> None:
    folder = tmp_path / "robot"
    shutil.copytree(DAISY_DIR, folder)
    shutil.copy(DAISY_DIR / "daisy.urdf", tmp_path / "elsewhere.urdf")
    yaml_path = folder / "robot.yaml"
    yaml_path.write_text(yaml_path.read_text().replace("daisy.urdf", "../elsewhere.urdf"))
    with pytest.raises(FileFormatError) as info:
        load_robot_spec(folder)
    assert (info.value.field, info.value.line) == ("urdf", 3)
    assert "inside the robot folder" in str(info.value)


def _many_links(count: int) -> Callable[[str], str]:
    links = "".join(f'<link name="x{i}"/>\n' for i in range(count))
    return lambda text: text.replace("</robot>", links + "</robot>")


def _comment(size: int) -> Callable[[str], str]:
    return lambda text: text.replace("</robot>", "<!--" + "x" * size + "--></robot>")


@pytest.mark.parametrize(
    ("edit", "field", "words"),
    [
        (_many_links(2_000_000 // 8), "<document>", f"a URDF of at most {MAX_URDF_BYTES} bytes"),
        (_comment(200_000_000 // 40), "<document>", "at most"),  # 5 MB, cut to test time
        (_many_links(150_000), "<document>", "at most 50000 XML elements"),  # 3.3 MB
        (
            lambda t: t.replace(
                "<robot", '<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;">]>\n<robot'
            ),
            "<document>",
            "without DOCTYPE",
        ),
        (lambda t: t.replace("</robot>", "<link"), "<document>", "well-formed URDF XML"),
    ],
)
def test_huge_or_runaway_urdf_refused_fast_and_small(
    tmp_path: Path, edit: Callable[[str], str], field: str, words: str
) -> None:
    folder = _robot(tmp_path, edit)
    error, elapsed, peak = _refused_fast(folder)
    assert error.file == str(folder / "daisy.urdf") and error.field == field
    assert words in str(error)
    assert elapsed < 2.0 and peak < 200e6


def test_a_200_mb_urdf_is_refused_unread(tmp_path: Path) -> None:
    folder = _robot(tmp_path, lambda text: text)
    with open(folder / "daisy.urdf", "r+b") as handle:
        handle.truncate(200_000_000)  # sparse: nothing written, 200 MB long
    error, elapsed, peak = _refused_fast(folder)
    assert "found 200000000" in str(error) and elapsed < 0.5 and peak < 10e6
