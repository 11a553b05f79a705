"""Reading the app's SVG drawings back in tests (ElementTree, no browser)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

#: The SVG namespace, as ElementTree spells tags.
NS = "{http://www.w3.org/2000/svg}"


def parse(svg: str) -> ET.Element:
    """The document's root; it must be well-formed XML and an ``<svg>``."""
    root = ET.fromstring(svg)
    assert root.tag == f"{NS}svg"
    return root


def path_pieces(d: str) -> list[list[tuple[float, float]]]:
    """A path's data as its pieces of (x, y) points (each starts at an M)."""
    out: list[list[tuple[float, float]]] = []
    for cmd, x, y in re.findall(r"([ML])(-?[\d.]+),(-?[\d.]+)", d):
        if cmd == "M":
            out.append([])
        out[-1].append((float(x), float(y)))
    return out


def plot_area(svg: str) -> tuple[float, float, float, float]:
    """(left, top, width, height) [px] of a chart's plot area (its outline,
    the one unfilled rect)."""
    rect = next(r for r in parse(svg).iter(f"{NS}rect") if r.get("fill") == "none")
    return tuple(float(rect.get(k, 0)) for k in ("x", "y", "width", "height"))  # type: ignore[return-value]
