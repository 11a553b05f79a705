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
