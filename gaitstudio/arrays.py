"""Array helpers shared by the core's frozen results."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")

_FIELDS: dict[type, frozenset[str]] = {}  # build_frozen's field names per class


def read_only(array: object, dtype: Any = float) -> Any:
    """A read-only copy of ``array`` as ``dtype`` (the arrays frozen objects
    hand out: nobody can change them behind the owner's back)."""
    out: np.ndarray = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def build_frozen(cls: type[T], fields: dict[str, Any]) -> T:
    """An instance of the frozen dataclass ``cls`` with ``fields``, built
    without its ``__init__`` (one ``object.__setattr__`` per field, ~0.3 us
    each: a cost per control tick). Still frozen. That ``fields`` names
    every field and no other is an ``assert`` (on in the tests, skipped
    under ``python -O``)."""
    if __debug__:
        names = _FIELDS.get(cls)
        if names is None:
            names = _FIELDS[cls] = frozenset(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]
        assert fields.keys() == names, set(fields) ^ names
    obj: T = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


__all__ = ["build_frozen", "read_only"]
