"""Untrusted text inside the panels' markdown, shown as the text it is.

viser renders raw HTML inside markdown without sanitising it (its client
says so: "markdown must come from a trusted server"), and every browser tab
sees the same panels. Text that comes from a user or a file (a cell's
text, an imported file's name, a YAML value quoted in an error) would
otherwise reach every tab as markup: ``<document>`` vanished from an import
error, and an ``<iframe srcdoc=...>`` would run. :func:`literal` escapes it
for markdown, so it shows verbatim and formats nothing.
"""

from __future__ import annotations

import html
import re

#: markdown's punctuation that can start formatting (CommonMark escapable),
#: with ':' and '@', which GFM's autolinks need ("http://...", "a@b.c")
_MARKDOWN_PUNCTUATION = re.compile(r"([\\`*_\[\]{}()#+\-.!|~>:@])")


def literal(text: object) -> str:
    """``text`` for a markdown document: shown verbatim on one line.

    HTML's ``&``, ``<`` and ``>`` become entities (the markdown renderer
    decodes them back to text), markdown punctuation is backslash-escaped,
    and line breaks become spaces (a line could start a heading or a list).
    """
    one_line = " ".join(str(text).splitlines())
    escaped = html.escape(one_line, quote=False)
    # the entities' own '&' and ';' are not markdown punctuation: no clash
    return _MARKDOWN_PUNCTUATION.sub(r"\\\1", escaped)


__all__ = ["literal"]
