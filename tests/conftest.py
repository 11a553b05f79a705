"""Fixtures shared by the test modules: Daisy's model and the gait library.

Module-scoped, as each test module had them: a module gets its own objects
(Pinocchio data and the library dict are not shared between modules).
"""

from __future__ import annotations

import pytest

from gaitstudio.gait import Gait, load_library
from gaitstudio.robot import Robot, load_robot_spec


@pytest.fixture(scope="module")
def robot() -> Robot:
    """Daisy, from ``robots/daisy``."""
    return Robot(load_robot_spec("daisy"))


@pytest.fixture(scope="module")
def library() -> dict[str, Gait]:
    """The gait library, by name."""
    return load_library()
