"""Array helpers shared by the core's frozen results."""

from __future__ import annotations

from typing import Any

import numpy as np


def read_only(array: object, dtype: Any = float) -> Any:
    """A read-only copy of ``array`` as ``dtype`` (the arrays frozen objects
    hand out: nobody can change them behind the owner's back)."""
    out: np.ndarray = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


__all__ = ["read_only"]
