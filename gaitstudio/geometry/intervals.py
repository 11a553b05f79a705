"""Runs of consecutive True samples, the one building block of the
footfall diagrams, the stability preview's unstable intervals and the
editor's "too few feet down" warnings.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def true_runs(flags: ArrayLike) -> list[tuple[int, int]]:
    """Half-open index ranges [start, end) of the runs of True in 1-D
    ``flags``, in order; a run still on at the end closes at ``len(flags)``.

    >>> true_runs([False, True, True, False, True])
    [(1, 3), (4, 5)]
    """
    f = np.asarray(flags, dtype=bool).reshape(-1)
    edges = np.diff(np.concatenate(([False], f, [False])).astype(np.int8))
    starts = np.flatnonzero(edges == 1).tolist()
    ends = np.flatnonzero(edges == -1).tolist()
    return list(zip(starts, ends, strict=True))


__all__ = ["true_runs"]
