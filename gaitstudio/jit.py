"""Compiled hot paths: numba's ``njit`` with the project's settings.

The control tick runs a handful of small numeric loops (IK, leg COMs, the
CPG update, the support polygon) a thousand times per simulated second.
Written as plain loops over float64 arrays and compiled by numba, each is
one call of a few microseconds instead of tens to hundreds of microseconds
of interpreted Python (``benchmarks/bench_physics.py``).

- One source: a kernel is ordinary Python; ``kernel.py_func`` is the same
  code uncompiled, which the tests compare against, and
  ``NUMBA_DISABLE_JIT=1`` runs everything uncompiled for debugging.
- Typed: every kernel declares its argument types (the aliases below), so it
  is compiled once, when its module is imported, never in the middle of a
  run, and a call with other types fails at once (``TypeError``). Arrays
  are float64 / bool / int64 of any layout; read-only ones (the ``*R``
  aliases) also accept writable arrays.
- ``cache=True``: the machine code is cached beside the module
  (``__pycache__``, or numba's user cache when that is not writable). The
  first import after an install compiles every kernel (~5 s on a desktop,
  ~20 s on a slow 2-core VM); later imports load them in well under a second.
- ``nogil=True``: a kernel releases the GIL, so the web app's render thread
  can run while the simulation thread computes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
from numba import types

F = TypeVar("F", bound=Callable[..., Any])

f8 = types.float64
"""A float [any unit] (Python floats and ints convert)."""
i8 = types.int64
"""An integer (index or count)."""
F1R = types.Array(types.float64, 1, "A", readonly=True)
"""(N,) float64 array, read by the kernel."""
F2R = types.Array(types.float64, 2, "A", readonly=True)
"""(N, M) float64 array, read by the kernel."""
B1R = types.Array(types.boolean, 1, "A", readonly=True)
"""(N,) bool array, read by the kernel."""
I1R = types.Array(types.int64, 1, "A", readonly=True)
"""(N,) int64 array, read by the kernel."""
F1W = types.Array(types.float64, 1, "A")
"""(N,) float64 array the kernel writes into."""


def kernel(*arg_types: Any) -> Callable[[F], F]:
    """Compile ``fn`` now for ``arg_types`` (nopython, cached, GIL released)."""

    def compile_(fn: F) -> F:
        return cast(F, numba.njit(tuple(arg_types), cache=True, nogil=True)(fn))

    return compile_


__all__ = ["B1R", "F1R", "F1W", "F2R", "I1R", "f8", "i8", "kernel"]
