"""The paper's notation and reported numbers, for ``gaitstudio tables``.

Gait short names (T, W, TT, H, Q) and the values of its Tables I-III and of
its search statistics (Section V.D), as printed (read from the OCR copy in
``../shared/paper``; where the copy is ambiguous the reading is explained).
Units: liftoffs (count), leg stoppage [%], coupling time [s], search
percentages [%], update time [ms].
"""

from __future__ import annotations

SHORT = {"tripod": "T", "wave": "W", "tetrapod": "TT", "hind": "H", "quadruped": "Q"}
LONG = {v: k for k, v in SHORT.items()}

PAPER_T1 = {
    ("T", "W"): 3, ("T", "TT"): 3, ("T", "H"): 3, ("T", "Q"): 3,
    ("W", "T"): 1, ("W", "TT"): 1, ("W", "H"): 2, ("W", "Q"): 1,
    ("TT", "T"): 1, ("TT", "W"): 1, ("TT", "H"): 2, ("TT", "Q"): 1,
}  # fmt: skip
PAPER_T2 = {
    "T->W": (0.29, 0.29, 0.29, 0.29, 0.29),
    "T->TT": (0, 0, 0, 0, 0),
    "T->H": (0.76, 0.76, 0.76, 0.67, 0.57),
    "T->Q": (1.24, 1.24, 1.24, 1.14, 1.05),
    "TT->T": (0.57, 0.57, 0.57, 0.57, 0.57),
    "TT->W": (0, 0, 0, 0, 0),
    "TT->H": (2.14, 2.14, 1.86, 1.86, 1.43),
    "TT->Q": (6.86, 5.71, 4.57, 3.14, 1.43),
}
LAMBDAS = (0.0, 1.0, 2.0, 5.0, 25.0)
# The OCR copy prints five numbers in the T row ("0.458 0.523 0.354 1.154
# 0.667"); 0.523 also appears in the TT row's W cell, so it is read as a
# duplicate: T row = W 0.458, TT 0.354, H 1.154, Q 0.667.
PAPER_T3 = {
    "T->W": 0.458, "T->TT": 0.354, "T->H": 1.154, "T->Q": 0.667,
    "TT->T": 0.529, "TT->W": 0.523, "TT->H": 0.579, "TT->Q": 0.579,
}  # fmt: skip
PAPER_SEARCH = {
    "first_arrangement_pct": 96.6,
    "within_5_pct": 98.87,
    "within_10_pct": 99.87,
    "worst_update_ms": 40.0,
}


def paper_metric(metric: str) -> str:
    """The key of :data:`PAPER_SEARCH` a search statistics row compares with
    (``first_arrangement_pct_without_h_signed`` -> ``first_arrangement_pct``)."""
    for base in PAPER_SEARCH:
        if metric.startswith(base):
            return base
    raise KeyError(f"no paper metric for {metric!r}")


T2_T3_TRANSITIONS = ("T->W", "T->TT", "T->H", "T->Q", "TT->T", "TT->W", "TT->H", "TT->Q")
SEARCH_WINDOW = 1500  #: updates after each transition start (paper Sec. V.D)
SEARCH_CYCLES = 5
"""Destination cycles after coupling in the search statistics' window (the
paper's "five full gait cycles following the transition period", Sec. V.D)."""


__all__ = [
    "LAMBDAS",
    "LONG",
    "PAPER_SEARCH",
    "PAPER_T1",
    "PAPER_T2",
    "PAPER_T3",
    "SEARCH_CYCLES",
    "SEARCH_WINDOW",
    "SHORT",
    "T2_T3_TRANSITIONS",
    "paper_metric",
]
