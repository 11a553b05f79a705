"""Safe, bounded YAML reading with field paths and line numbers.

Used for gait files and robot files. Nothing a file says is executed: only
the plain YAML types (mappings, sequences, strings, numbers, booleans, null)
are built; any other tag (``!!python/object``, ...) is refused. A file built
to be huge in memory is refused quickly: files over :data:`MAX_FILE_BYTES`
are not parsed, and composition and the tree walk count nodes and aliases.

Every value gets a field path (``keyframes[2][3]``, ``legs[0].name``) and the
1-based line it starts on, so errors can name both.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from yaml.events import AliasEvent
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from gaitstudio.errors import DOCUMENT_FIELD, FileFormatError, GaitstudioError
from gaitstudio.limits import MAX_NUMBER_DIGITS
from gaitstudio.limits import MAX_YAML_BYTES as MAX_FILE_BYTES

MAX_ALIASES = 64
"""At most this many YAML aliases (``*name``) per document."""
MAX_NODES = 10_000
"""At most this many nodes composed, and visited by the tree walk (a gait at
the limits of :mod:`gaitstudio.limits` has ~2,600; PyYAML composes ~20,000 a
second, so this bounds the parse to well under a second)."""
MAX_DEPTH = 32
"""At most this nesting depth of sequences/mappings."""

_TAG = "tag:yaml.org,2002:"
_SCALAR_TAGS = frozenset(_TAG + t for t in ("str", "int", "float", "bool", "null"))
_NUMBER_TAGS = frozenset(_TAG + t for t in ("int", "float"))


@dataclass(frozen=True)
class YamlDocument:
    """A parsed YAML document: plain data and the line of each field path.

    Attributes:
        data: dicts, lists, str, int, float, bool and None.
        lines: field path -> 1-based line where its value (for mapping
            entries: its key) starts.
    """

    data: Any
    lines: Mapping[str, int] = field(default_factory=dict)

    def line(self, path: str) -> int | None:
        """Line of ``path``, else of its nearest parent that has one."""
        while path:
            if path in self.lines:
                return self.lines[path]
            cut = max(path.rfind("["), path.rfind("."))
            if cut <= 0:
                break
            path = path[:cut]
        return self.lines.get(path)


class _LimitedLoader(yaml.SafeLoader):
    """SafeLoader that counts composed nodes and aliases and bounds depth."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.node_count = 0
        self.alias_count = 0
        self.depth = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:  # type: ignore[override]
        self.node_count += 1
        if self.node_count > MAX_NODES:
            line = self.peek_event().start_mark.line + 1
            raise _LimitError(f"more than {MAX_NODES} YAML values", line)
        if self.check_event(AliasEvent):
            self.alias_count += 1
            if self.alias_count > MAX_ALIASES:
                raise _LimitError(f"more than {MAX_ALIASES} YAML aliases")
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                raise _LimitError(f"nesting deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)  # type: ignore[no-any-return]
        finally:
            self.depth -= 1


class _LimitError(GaitstudioError):
    """A size/alias/depth limit was hit (turned into FileFormatError)."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message)
        self.line = line


def decode_bytes(raw: bytes, source: str) -> str:
    """UTF-8 text of a file's bytes, refusing binary data and oversize files.

    Raises:
        FileFormatError: over :data:`MAX_FILE_BYTES`, NUL bytes, not UTF-8.
    """
    if len(raw) > MAX_FILE_BYTES:
        raise FileFormatError(
            source, DOCUMENT_FIELD, f"a text file of at most {MAX_FILE_BYTES} bytes"
        )
    if b"\x00" in raw:
        raise FileFormatError(source, DOCUMENT_FIELD, "YAML text, found binary data (NUL bytes)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(
            source, DOCUMENT_FIELD, f"UTF-8 text, found invalid byte at offset {exc.start}"
        ) from None


def read_limited(path: str | Path, source: str | None = None) -> str:
    """Read a small UTF-8 text file (see :func:`decode_bytes`).

    Raises:
        FileFormatError: missing/unreadable file, or what decode_bytes refuses.
    """
    name = source if source is not None else str(path)
    try:
        with open(path, "rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise FileFormatError(name, DOCUMENT_FIELD, "an existing file (not found)") from None
    except IsADirectoryError:
        raise FileFormatError(name, DOCUMENT_FIELD, "a file, found a directory") from None
    except OSError as exc:
        raise FileFormatError(name, DOCUMENT_FIELD, f"a readable file ({exc.strerror})") from None
    return decode_bytes(raw, name)


def parse_yaml(text: str | bytes, source: str) -> YamlDocument:
    """Parse one YAML document safely into plain data with line numbers.

    Raises:
        FileFormatError: naming ``source``, for invalid YAML, limits, tags
            other than the plain types, merge keys, non-text or duplicate
            mapping keys.
    """
    if isinstance(text, bytes):
        text = decode_bytes(text, source)
    if len(text) > MAX_FILE_BYTES:
        raise FileFormatError(source, DOCUMENT_FIELD, f"at most {MAX_FILE_BYTES} characters")
    if "\x00" in text:
        raise FileFormatError(source, DOCUMENT_FIELD, "YAML text, found binary data (NUL bytes)")
    if _max_flow_depth(text) > MAX_DEPTH:
        raise FileFormatError(
            source,
            DOCUMENT_FIELD,
            f"a small YAML file, found brackets nested over {MAX_DEPTH} deep",
        )
    loader = _LimitedLoader(text)
    try:
        node = loader.get_single_node()
        lines: dict[str, int] = {}
        budget = [MAX_NODES]
        data = None if node is None else _build(loader, node, "", lines, budget, source, 0)
    except _LimitError as exc:
        raise FileFormatError(
            source, DOCUMENT_FIELD, f"a small YAML file, found {exc}", exc.line
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "syntax error"
        opened = exc.context_mark
        if exc.context and opened is not None and line is not None and opened.line + 1 < line:
            # e.g. a bracket left open: say where it started, not only where it broke
            problem += f" ({exc.context} started on line {opened.line + 1})"
        raise FileFormatError(
            source, DOCUMENT_FIELD, f"YAML syntax error: {problem}", line
        ) from None
    except yaml.YAMLError as exc:
        raise FileFormatError(source, DOCUMENT_FIELD, f"YAML syntax error: {exc}") from None
    except RecursionError:
        raise FileFormatError(source, DOCUMENT_FIELD, "a less deeply nested YAML file") from None
    finally:
        loader.dispose()
    return YamlDocument(data, lines)


def _max_flow_depth(text: str) -> int:
    """Deepest nesting of ``[``/``{`` brackets (quotes ignored: an upper bound).

    PyYAML's scanner is slow on deeply nested flow collections, so this cheap
    vectorised count runs before parsing.
    """
    codes = np.frombuffer(text.encode("utf-8", "replace"), dtype=np.uint8)
    opens = (codes == ord("[")) | (codes == ord("{"))
    closes = (codes == ord("]")) | (codes == ord("}"))
    if not opens.any():
        return 0
    return int(np.max(np.cumsum(opens.astype(np.int64) - closes.astype(np.int64))))


def _tag(node: Node) -> str:
    """A node's tag as written (``!!python/object/...``), for messages."""
    tag = str(node.tag)
    return "tag " + ("!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else repr(tag))


def _build(
    loader: _LimitedLoader,
    node: Node,
    path: str,
    lines: dict[str, int],
    budget: list[int],
    source: str,
    depth: int,
) -> Any:
    """Plain data of ``node``; records lines; counts visits against ``budget``."""
    budget[0] -= 1
    if budget[0] < 0:
        raise _LimitError(f"more than {MAX_NODES} YAML values after alias expansion")
    if depth > MAX_DEPTH:
        raise _LimitError(f"nesting deeper than {MAX_DEPTH} levels")
    line = node.start_mark.line + 1
    lines.setdefault(path, line)
    field_name = path or DOCUMENT_FIELD
    if isinstance(node, ScalarNode):
        if node.tag not in _SCALAR_TAGS:
            raise FileFormatError(
                source, field_name, f"plain YAML data (no tags), found {_tag(node)}", line
            )
        return _scalar(loader, node, field_name, source, line)
    if isinstance(node, SequenceNode):
        if node.tag != _TAG + "seq":
            raise FileFormatError(
                source, field_name, f"plain YAML data (no tags), found {_tag(node)}", line
            )
        return [
            _build(loader, child, f"{path}[{i}]", lines, budget, source, depth + 1)
            for i, child in enumerate(node.value)
        ]
    if isinstance(node, MappingNode):
        if node.tag != _TAG + "map":
            raise FileFormatError(
                source, field_name, f"plain YAML data (no tags), found {_tag(node)}", line
            )
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key_line = key_node.start_mark.line + 1
            if not isinstance(key_node, ScalarNode) or key_node.tag != _TAG + "str":
                raise FileFormatError(
                    source, field_name, "text keys (no merge keys, tags or lists)", key_line
                )
            key = str(key_node.value)
            child_path = f"{path}.{key}" if path else key
            if key in out:
                raise FileFormatError(source, child_path, "each key only once", key_line)
            lines[child_path] = key_line
            out[key] = _build(loader, value_node, child_path, lines, budget, source, depth + 1)
        return out
    raise FileFormatError(source, field_name, "plain YAML data", line)  # pragma: no cover


def _scalar(
    loader: _LimitedLoader, node: ScalarNode, field_name: str, source: str, line: int
) -> Any:
    """A plain scalar's value; a number of over :data:`MAX_NUMBER_DIGITS`
    characters (Python refuses to read integers of over 4300 digits, and
    nothing a gait or robot file holds needs so many) is refused first."""
    if node.tag in _NUMBER_TAGS and len(str(node.value)) > MAX_NUMBER_DIGITS:
        raise FileFormatError(
            source,
            field_name,
            f"a number of at most {MAX_NUMBER_DIGITS} characters, "
            f"found one of {len(str(node.value))}",
            line,
        )
    try:
        return loader.construct_object(node)
    except (ValueError, OverflowError) as exc:
        reason = str(exc).split(":")[0]
        raise FileFormatError(source, field_name, f"a readable value ({reason})", line) from None


def check_keys(
    mapping: Mapping[str, Any],
    allowed: Iterable[str],
    required: Iterable[str],
    source: str,
    doc: YamlDocument,
    path: str = "",
) -> None:
    """Refuse unknown keys (suggesting close matches) and missing required keys.

    Raises:
        FileFormatError: naming the first unknown or missing key.
    """
    allowed_set = sorted(set(allowed))
    for key in mapping:
        if key not in allowed_set:
            child = f"{path}.{key}" if path else key
            hint = difflib.get_close_matches(key, allowed_set, n=1)
            expected = f"one of the keys {', '.join(allowed_set)}"
            if hint:
                expected += f" (did you mean '{hint[0]}'?)"
            raise FileFormatError(
                source, child, f"unknown key; expected {expected}", doc.line(child)
            )
    for key in required:
        if key not in mapping:
            child = f"{path}.{key}" if path else key
            raise FileFormatError(source, child, "this key is required", doc.line(path))
