"""The few SVG pieces every inline drawing of the app shares.

The phase circles (:mod:`gaitstudio.web_panels.circle_svg`) and the charts
(:mod:`gaitstudio.web_panels.chart_svg`) are SVG documents shown with
viser's ``add_html``, which puts the markup into the page as is: every text
goes through :func:`text` (or ``html.escape``), never raw. Coordinates are
px of the document's own viewBox; the document is scaled to the panel's
width.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

#: The drawings' font family (the panel's sans-serif).
FONT_STYLE = "font-family:sans-serif"


def num(value: float) -> str:
    """A coordinate [px] as SVG text (0.1 px)."""
    return f"{value:.1f}"


def text(x: float, y: float, content: str, style: str, anchor: str = "start") -> str:
    """A ``<text>`` at (x, y) [px], ``content`` escaped; ``style`` is CSS."""
    return (
        f'<text x="{num(x)}" y="{num(y)}" text-anchor="{anchor}" style="{FONT_STYLE};{style}">'
        f"{html.escape(content)}</text>"
    )


def document(width_px: float, height_px: float, title: str, body: Sequence[str]) -> str:
    """An SVG document of the given size [px] with ``title`` at the top left
    (and as its accessible label, by which tests and benchmarks find it)."""
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {num(width_px)} {num(height_px)}" '
        f'width="100%" role="img" aria-label="{html.escape(title)}" '
        f'style="display:block;background:white">'
    )
    return "".join([head, text(6.0, 15.0, title, "font-size:12px;fill:#222"), *body, "</svg>"])


__all__ = ["FONT_STYLE", "document", "num", "text"]
