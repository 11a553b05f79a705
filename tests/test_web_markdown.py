"""Untrusted text in the panels' markdown shows verbatim (web_panels/markdown.py)."""

from __future__ import annotations

import html
import re

from hypothesis import given, settings
from hypothesis import strategies as st
from markdown_it import MarkdownIt

from gaitstudio.web_panels.markdown import literal

# CommonMark with raw HTML passed through, as viser's renderer does
_RENDER = MarkdownIt("commonmark", {"html": True}).render


def _shown(markdown: str) -> str:
    """The text a reader sees: one paragraph's content, tags refused."""
    out = _RENDER(markdown).strip()
    assert out.startswith("<p>") and out.endswith("</p>"), out
    inner = out[3:-4]
    assert "<" not in inner, f"markup in the output: {out}"
    return html.unescape(inner)


def test_markup_and_formatting_are_shown_as_text() -> None:
    for text in (
        "<iframe srcdoc='<script>alert(1)</script>'>",
        "field '<document>': but got '<stream end>'",
        "**bold** _it_ `code` [link](javascript:alert(1)) ![img](x)",
        "# heading",
        "- item",
        "1. item",
        "&amp; &lt; \\*",
        "| a | b |",
    ):
        assert _shown(literal(text)) == text


def test_gfm_autolinks_are_broken_up() -> None:
    """viser renders with GFM, which links bare URLs and e-mail addresses;
    the CommonMark renderer here does not, so check the markup itself."""
    for text in ("see http://example.com/x", "www.example.com", "me@example.com"):
        escaped = literal(text)
        assert "http://" not in escaped and "www." not in escaped
        assert "@" not in escaped.replace("\\@", "")  # every @ escaped
        assert _shown(escaped) == text


def test_line_breaks_cannot_start_a_block() -> None:
    assert _shown(literal("first\n# second\n- third")) == "first # second - third"


_visible = st.text(
    st.characters(codec="utf-8", categories=("L", "N", "P", "S", "Zs")), min_size=1, max_size=60
).filter(lambda t: t.strip() == t and t.strip() != "" and "  " not in t)


@settings(max_examples=300, deadline=None)
@given(_visible)
def test_any_one_line_text_renders_verbatim(text: str) -> None:
    assert _shown(literal(text)) == text


def test_the_panels_escape_what_users_and_files_bring() -> None:
    """The editor's problem list and the Files status quote user and file
    text: it arrives escaped (no raw '<' in the markdown)."""
    from gaitstudio.gait.files import load_library
    from gaitstudio.studio.editor import GaitDraft
    from gaitstudio.studio.editor_check import validate
    from gaitstudio.web_panels.editor import problems_text

    draft = GaitDraft.from_gait(load_library()["tripod"]).set_cell(0, 0, "<b>x</b>")
    text = problems_text(draft, validate(draft))
    assert "<b>" not in text and re.search(r"&lt;b&gt;x&lt;/b&gt;", text)
    assert "'&lt;b&gt;x&lt;/b&gt;'" in _RENDER(text)
