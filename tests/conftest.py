"""Fixtures shared by the test modules: Daisy's model and the gait library.

Module-scoped, as each test module had them: a module gets its own objects
(Pinocchio data and the library dict are not shared between modules).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from gaitstudio.gait.files import load_library
from gaitstudio.gait.model import Gait
from gaitstudio.robot.model import Robot, load_robot_spec


def pytest_configure(config: pytest.Config) -> None:
    """Compile (or load) the numba kernels once, in the main process, before
    pytest-xdist starts its workers: from a cold cache (a fresh clone) the
    workers would otherwise both compile for ~20 s at collection, and the
    first app a test starts (with its preview process) would load on a
    machine that has no core to spare."""
    # the suite runs on the built-in gait library, whatever a developer's own
    # folder holds (tests that need one set it themselves), and never writes
    # into the real home: the user's folder (XDG) is an empty temporary one,
    # for this process, its pytest-xdist workers and the servers tests start
    os.environ.pop("GAITSTUDIO_GAITS", None)
    if hasattr(config, "workerinput"):  # a worker: the cache is warm by now
        return
    session_data = tempfile.mkdtemp(prefix="gaitstudio-tests-xdg-")
    config.add_cleanup(lambda: shutil.rmtree(session_data, ignore_errors=True))
    os.environ["XDG_DATA_HOME"] = session_data


@pytest.fixture(autouse=True)
def user_data_in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Every test gets its own user data folder (``$XDG_DATA_HOME``, not
    created): a Save without a folder of its own lands in ``tmp_path``, never
    in ``~/.local/share`` nor in another test's library."""
    folder = tmp_path / "xdg-data"
    monkeypatch.setenv("XDG_DATA_HOME", str(folder))
    return folder


@pytest.fixture(scope="module")
def robot() -> Robot:
    """Daisy, from ``robots/daisy``."""
    return Robot(load_robot_spec("daisy"))


@pytest.fixture(scope="module")
def library() -> dict[str, Gait]:
    """The gait library, by name."""
    return load_library()


@pytest.fixture
def four_legged_robot(tmp_path: Path) -> Path:
    """Daisy without its middle legs, as a robot folder (a four-legged robot)."""
    import xml.etree.ElementTree as ET

    robots = Path(__file__).resolve().parents[1] / "robots"
    folder = tmp_path / "quad4"
    folder.mkdir()
    tree = ET.parse(robots / "daisy" / "daisy.urdf")
    root = tree.getroot()
    for el in list(root):
        if el.get("name", "").startswith(("L3_", "L4_")):
            root.remove(el)
    tree.write(folder / "daisy.urdf")
    lines, skip = [], False
    for line in (robots / "daisy" / "robot.yaml").read_text().splitlines():
        if line.strip().startswith('- name: "3"') or line.strip().startswith('- name: "4"'):
            skip = True
            continue
        if skip and line.strip().startswith("- name:"):
            skip = False
        if not skip:
            lines.append(line.replace("name: daisy", "name: quad4"))
    (folder / "robot.yaml").write_text("\n".join(lines) + "\n")
    return folder
