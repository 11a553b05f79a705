"""Tests of the sim loop's commands and snapshot (sim_commands.py)."""

from __future__ import annotations

import dataclasses
import inspect
import typing

import pytest

from gaitstudio.sim import sim_commands, sim_loop
from gaitstudio.sim.sim_commands import Command, SetPaused, SimSnapshot


def _command_classes() -> tuple[type, ...]:
    return typing.get_args(Command)


def test_every_command_class_is_in_the_union_and_handled_by_the_loop() -> None:
    defined = {
        obj
        for obj in vars(sim_commands).values()
        if isinstance(obj, type)
        and dataclasses.is_dataclass(obj)
        and obj.__module__ == sim_commands.__name__
        and obj is not SimSnapshot
    }
    assert set(_command_classes()) == defined
    source = inspect.getsource(sim_loop.SimLoop._apply)
    for cls in defined:
        assert f"isinstance(cmd, {cls.__name__})" in source, cls.__name__


@pytest.mark.parametrize("cls", [*_command_classes(), SimSnapshot])
def test_commands_and_snapshots_are_frozen(cls: type) -> None:
    assert cls.__dataclass_params__.frozen  # type: ignore[attr-defined]


def test_a_posted_command_cannot_change_under_the_loop() -> None:
    cmd = SetPaused(True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cmd.paused = False  # type: ignore[misc]


def test_sim_loop_re_exports_the_same_objects() -> None:
    for name in ("Command", "SimSnapshot", "SimLoopError", "MODES", *sim_loop.__all__):
        if hasattr(sim_commands, name):
            assert getattr(sim_loop, name) is getattr(sim_commands, name)
