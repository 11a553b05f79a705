"""The few SVG pieces every inline drawing of the app shares.

The phase circles (:mod:`gaitstudio.web_panels.circle_svg`) and the charts
(:mod:`gaitstudio.web_panels.chart_svg`) are SVG documents shown with
viser's ``add_html``, which puts the markup into the page as is: every text
goes through :func:`text`, :func:`tooltip` or :func:`attr`, never raw. Coordinates are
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


def attr(value: str) -> str:
    """``value`` escaped for a double-quoted attribute (colours, styles, dashes)."""
    return html.escape(str(value), quote=True)


def tooltip(content: str) -> str:
    """A ``<title>`` child (the hover tooltip of its parent), escaped; "" for no text."""
    return f"<title>{html.escape(content)}</title>" if content else ""


def text(
    x: float,
    y: float,
    content: str,
    style: str,
    anchor: str = "start",
    tip: str = "",
    transform: str = "",
) -> str:
    """A ``<text>`` at (x, y) [px]; ``style`` is CSS; everything escaped;
    ``tip``: a tooltip (e.g. the whole of a shortened text); ``transform``:
    an SVG transform (e.g. a rotation)."""
    moved = f' transform="{attr(transform)}"' if transform else ""
    return (
        f'<text x="{num(x)}" y="{num(y)}" text-anchor="{attr(anchor)}"{moved} '
        f'style="{FONT_STYLE};{attr(style)}">{tooltip(tip)}{html.escape(content)}</text>'
    )


def shortened(content: str, width_px: float, char_px: float) -> str:
    """``content`` cut to about ``width_px`` at ``char_px`` per character,
    with an ellipsis when cut."""
    room = max(4, int(width_px / char_px))
    return content if len(content) <= room else content[: room - 1] + "…"


def document(width_px: float, height_px: float, title: str, body: Sequence[str]) -> str:
    """An SVG document of the given size [px] with ``title`` at the top left
    (and as its accessible label, by which tests and benchmarks find it)."""
    head = (
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {num(width_px)} {num(height_px)}" '
        f'width="100%" role="img" aria-label="{html.escape(title)}" '
        f'style="display:block;background:white">'
    )
    heading = shortened(title, width_px - 12.0, 6.6)
    tip = title if heading != title else ""
    return "".join(
        [head, text(6.0, 15.0, heading, "font-size:12px;fill:#222", tip=tip), *body, "</svg>"]
    )


__all__ = ["FONT_STYLE", "attr", "document", "num", "shortened", "text", "tooltip"]
