"""What the editor's figures share: leg colours, the margin floor, captions.

The figures themselves are inline SVG: the phase circles in
:mod:`gaitstudio.web_panels.circle_svg`, the previews and footfall diagrams
in :mod:`gaitstudio.web_panels.charts` (drawn by
:mod:`gaitstudio.web_panels.chart_svg`). The captions are Markdown shown
beside the previews. Margins in metres.
"""

from __future__ import annotations

import math
from typing import Any

#: One colour per leg (cycled for robots with more legs). Leg 6 is brown,
#: not tab10's cyan, which was hard to tell from leg 1's blue.
LEG_COLORS: tuple[str, ...] = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#17becf",
    "#e377c2",
)
#: Where an undefined stability margin (< 3 feet down) is drawn [m].
MARGIN_FLOOR_M: float = -0.05


def leg_color(index: int) -> str:
    """Colour of leg ``index`` (0-based)."""
    return LEG_COLORS[index % len(LEG_COLORS)]


def coupling_caption(preview: Any) -> str:
    """Markdown: the time to couple per seed, or that a run did not couple."""
    times = preview.coupling_time_s
    seeds = preview.seeds
    parts = [
        f"seed {s}: {t:.2f} s" if t is not None else f"seed {s}: not coupled"
        for s, t in zip(seeds, times, strict=True)
    ]
    done = [t for t in times if t is not None]
    if len(done) == len(times):
        head = f"Time to couple: **{max(done):.2f} s** (worst of {len(times)} random starts)"
    else:
        head = (
            f"**Did not couple** within {float(preview.time_s[-1]):.1f} s "
            f"for {len(times) - len(done)} of {len(times)} random starts"
        )
    return f"{head}  \n{'; '.join(parts)} (tolerance {preview.tol_rad:g} rad)"


def stability_caption(preview: Any) -> str:
    """Markdown: min margin, and a warning naming every unstable moment."""
    low = preview.min_margin_m
    low_text = f"{low:.3f} m" if math.isfinite(low) else "none: fewer than 3 feet down at times"
    how = (
        "the controller's own kinematic run"
        if preview.method == "controller"
        else "a quick model of the controller"
    )
    if not preview.warnings:
        return f"Statically stable over the cycle: min margin **{low_text}** ({how})"
    lines = "\n".join(f"- {w}" for w in preview.warnings)
    shading = []
    if preview.unstable_intervals:
        shading.append("red: the COM outside the support")
    if preview.kept_back_intervals:
        shading.append("orange: the controller keeps legs back")
    key = f"\n\nShaded in the figure: {'; '.join(shading)}." if shading else ""
    return f"**Warning: unstable** (min margin {low_text}; {how}):\n{lines}{key}"


__all__ = ["LEG_COLORS", "MARGIN_FLOOR_M", "coupling_caption", "leg_color", "stability_caption"]
