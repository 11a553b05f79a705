"""read_only: copies that cannot be written."""

from __future__ import annotations

import numpy as np
import pytest

from gaitstudio.arrays import read_only


def test_read_only_copies_and_refuses_writes() -> None:
    source = np.array([1, 2, 3])
    out = read_only(source)
    assert out.dtype == np.float64 and np.array_equal(out, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        out[0] = 5.0
    source[0] = 9  # the copy does not follow its source
    assert out[0] == 1.0
    flags = read_only([True, False], bool)
    assert flags.dtype == np.bool_ and not flags.flags.writeable


def test_build_frozen_is_the_frozen_dataclass_and_checks_its_fields() -> None:
    import dataclasses

    from gaitstudio.arrays import build_frozen

    @dataclasses.dataclass(frozen=True)
    class Pair:
        a: int
        b: float

    built = build_frozen(Pair, {"a": 1, "b": 2.0})
    assert built == Pair(1, 2.0) and isinstance(built, Pair)
    with pytest.raises(dataclasses.FrozenInstanceError):
        built.a = 3  # type: ignore[misc]
    with pytest.raises(AssertionError, match="b"):
        build_frozen(Pair, {"a": 1})  # a field missing
    with pytest.raises(AssertionError, match="c"):
        build_frozen(Pair, {"a": 1, "b": 2.0, "c": 3})  # a field too many
