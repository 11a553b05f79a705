"""The package's top-level API: every advertised name resolves, lazily."""

from __future__ import annotations

import subprocess
import sys

import pytest

import gaitstudio


@pytest.mark.parametrize("name", gaitstudio.__all__)
def test_every_public_name_resolves(name: str) -> None:
    assert getattr(gaitstudio, name) is not None


def test_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no_such_name"):
        _ = gaitstudio.no_such_name  # type: ignore[attr-defined]


def test_import_is_cheap() -> None:
    code = "import sys, gaitstudio; print('pinocchio' in sys.modules, 'mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_all_lists_exactly_the_lazy_exports() -> None:
    assert sorted(gaitstudio.__all__) == sorted(gaitstudio._EXPORTS)
