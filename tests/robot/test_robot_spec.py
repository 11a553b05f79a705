"""robot.yaml: loading by name, folder or file, and errors naming file and field."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from gaitstudio.errors import FileFormatError, RobotError
from gaitstudio.package_data import builtin_dir
from gaitstudio.robot.spec import load_robot_spec, robots_dir

DAISY_DIR = Path(__file__).resolve().parents[2] / "robots" / "daisy"


def test_load_by_name_folder_and_file(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    by_name = load_robot_spec("daisy")
    assert load_robot_spec(DAISY_DIR) == by_name
    assert load_robot_spec(DAISY_DIR / "robot.yaml") == by_name
    assert by_name.leg_names == ("1", "2", "3", "4", "5", "6")
    assert by_name.foot_radius_m == 0.02 and by_name.standing_height_m == 0.21
    assert by_name.urdf_path == (DAISY_DIR / "daisy.urdf").resolve()
    assert robots_dir() == builtin_dir("robots") == DAISY_DIR.parent
    shutil.copytree(DAISY_DIR, tmp_path / "other")
    monkeypatch.setenv("GAITSTUDIO_ROBOTS", str(tmp_path))
    assert robots_dir() == tmp_path
    assert load_robot_spec("other").folder == (tmp_path / "other").resolve()
    with pytest.raises(RobotError, match="unknown robot 'daisy'"):
        load_robot_spec("daisy")


def _broken(tmp_path: Path, old: str, new: str) -> Path:
    folder = tmp_path / "broken"
    shutil.copytree(DAISY_DIR, folder)
    path = folder / "robot.yaml"
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "field", "line"),
    [
        ("stride_length:", "stride_lenght:", "stride_lenght", 6),
        ("urdf: daisy.urdf", "urdf: missing.urdf", "urdf", 3),
        ("L1_J2_shoulder,", "L1_J2_shoulderr,", "legs[0].joints[1]", None),
        ("foot: L3_foot", "foot: L3_hand", "legs[2].foot", None),
        ("base_link: base_link", "base_link: L1_hip", "base_link", 4),
        ("standing_height: 0.21", "standing_height: tall", "standing_height", 5),
        ("standing_height: 0.21", "standing_height: -0.2", "standing_height", 5),
        ('name: "2"', 'name: "1"', "legs[1].name", None),
        ("nominal_foot: [0.55, 0.50]", "nominal_foot: [0.55]", "legs[0].nominal_foot", None),
        (
            "swing_clearance: 0.08 ",
            "swing_clearance: !!python/object:os.system 0.08 ",
            "swing_clearance",
            7,
        ),
        ("    foot: L2_foot\n", "", "legs[1].foot", None),
    ],
)
def test_bad_robot_yaml_names_file_and_field(
    tmp_path: Path, old: str, new: str, field: str, line: int | None
) -> None:
    path = _broken(tmp_path, old, new)
    with pytest.raises(FileFormatError) as info:
        load_robot_spec(path)
    assert info.value.file == str(path)
    assert info.value.field == field
    assert str(path) in str(info.value) and field in str(info.value)
    if line is not None:
        assert info.value.line == line


def test_loading_a_spec_does_not_need_pinocchio() -> None:
    import subprocess
    import sys

    code = (
        "import sys; from gaitstudio.robot.spec import load_robot_spec; "
        "load_robot_spec('daisy'); print('pinocchio' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
