"""The limits users read in docs/formats.md are the ones the code applies (limits.py)."""

from __future__ import annotations

from pathlib import Path

from gaitstudio import limits
from gaitstudio.web_guard import MAX_UPLOAD_PARTS
from gaitstudio.yaml_safe import MAX_ALIASES, MAX_DEPTH, MAX_NODES

FORMATS = Path(__file__).resolve().parent.parent / "docs" / "formats.md"


def _mb(value: int) -> str:
    return f"{value // 1_000_000} MB"


def test_the_documented_limits_are_the_applied_ones() -> None:
    rows = {
        line.split("|")[1].strip(): line.split("|")[2].strip()
        for line in FORMATS.read_text(encoding="utf-8").splitlines()
        if line.startswith("| ") and line.count("|") == 3
    }
    assert rows["gait file, robot.yaml"] == (
        f"{_mb(limits.MAX_YAML_BYTES)}, {MAX_NODES:,} YAML values, {MAX_ALIASES} aliases, "
        f"depth {MAX_DEPTH}"
    )
    assert rows["a number in YAML"] == f"{limits.MAX_NUMBER_DIGITS} characters"
    assert rows["keyframes / legs of a gait"] == f"{limits.MAX_KEYFRAMES} / {limits.MAX_LEGS}"
    assert rows["legs of a robot"] == f"{limits.MAX_LEGS}"
    assert rows["URDF"] == (
        f"{_mb(limits.MAX_URDF_BYTES)} (checked unread), {limits.MAX_URDF_ELEMENTS:,} XML "
        "elements, no DOCTYPE/entities"
    )
    assert rows["a mesh or texture file"] == (
        f"{_mb(limits.MAX_MESH_BYTES)} each, {_mb(limits.MAX_MESHES_BYTES)} in all, "
        "inside the robot folder"
    )
    assert rows["Import YAML upload (web app)"] == (
        f"{_mb(limits.MAX_UPLOAD_BYTES)} declared or sent, {MAX_UPLOAD_PARTS} parts, "
        f"{limits.MAX_UPLOADS_IN_FLIGHT} at a time per tab"
    )
    assert rows["one websocket message (web app)"].startswith(_mb(limits.MAX_FRAME_BYTES))
