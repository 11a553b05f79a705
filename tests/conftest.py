"""Fixtures shared by the test modules: Daisy's model and the gait library.

Module-scoped, as each test module had them: a module gets its own objects
(Pinocchio data and the library dict are not shared between modules).
"""

from __future__ import annotations

import os

import pytest

from gaitstudio.gait import Gait, load_library
from gaitstudio.robot import Robot, load_robot_spec


def pytest_configure(config: pytest.Config) -> None:
    """Compile (or load) the numba kernels once, in the main process, before
    pytest-xdist starts its workers: from a cold cache (a fresh clone) the
    workers would otherwise both compile for ~20 s at collection, and the
    first app a test starts (with its preview process) would load on a
    machine that has no core to spare."""
    # the suite runs on the built-in gait library, whatever a developer's own
    # folder holds (tests that need one set it themselves)
    os.environ.pop("GAITSTUDIO_GAITS", None)
    if hasattr(config, "workerinput"):  # a worker: the cache is warm by now
        return
    import gaitstudio.cpg_scalar
    import gaitstudio.physics_kernels
    import gaitstudio.stance  # noqa: F401  (with leg_kernels and stability)


@pytest.fixture(scope="module")
def robot() -> Robot:
    """Daisy, from ``robots/daisy``."""
    return Robot(load_robot_spec("daisy"))


@pytest.fixture(scope="module")
def library() -> dict[str, Gait]:
    """The gait library, by name."""
    return load_library()
