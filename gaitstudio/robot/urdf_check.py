"""A robot's URDF read once, bounded, before Pinocchio, MuJoCo or Viser see it.

:func:`read_urdf` refuses a URDF over :data:`~gaitstudio.limits.MAX_URDF_BYTES`
before parsing it, parses it with expat counting elements (at most
:data:`~gaitstudio.limits.MAX_URDF_ELEMENTS`; no DOCTYPE or entity
declarations, so nothing expands), and checks every file it names (``<mesh
filename>``, ``<texture filename>``): a path relative to the URDF's folder,
or an absolute one, that resolves (symbolic links followed) inside the robot
folder, to an existing file of at most
:data:`~gaitstudio.limits.MAX_MESH_BYTES` (and all of them together at
most :data:`~gaitstudio.limits.MAX_MESHES_BYTES`). URLs (``package://``,
``file://``, any ``scheme://``) are refused: the robot folder is
self-contained, and MuJoCo reads no ``package://`` path. Every refusal is a
:class:`~gaitstudio.errors.FileFormatError` naming the URDF, the element
and the line.
"""

from __future__ import annotations

import os
import re
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

from gaitstudio.errors import DOCUMENT_FIELD, FileFormatError, GaitstudioError
from gaitstudio.limits import MAX_MESH_BYTES, MAX_MESHES_BYTES, MAX_URDF_BYTES, MAX_URDF_ELEMENTS

_FILE_ELEMENTS = ("mesh", "texture")
"""URDF elements whose ``filename`` attribute names a file."""
_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*://")


@dataclass(frozen=True)
class UrdfSummary:
    """What the robot description needs from a URDF.

    Attributes:
        links: link names.
        joints: joint name -> joint type (``revolute``, ``fixed``, ...).
        root: the one link that is no joint's child, else None.
        files: the files its meshes and textures name, resolved (absolute).
    """

    links: frozenset[str]
    joints: dict[str, str] = field(default_factory=dict)
    root: str | None = None
    files: tuple[Path, ...] = ()


class _Refused(GaitstudioError):
    """Raised from an expat handler to stop the parse (see :func:`read_urdf`)."""

    def __init__(self, field_name: str, expected: str, line: int | None) -> None:
        super().__init__(expected)
        self.field_name, self.expected, self.line = field_name, expected, line


def _read_bytes(urdf: Path) -> bytes:
    """The URDF's bytes, refused unread when over :data:`MAX_URDF_BYTES`."""
    source = str(urdf)
    try:
        size = urdf.stat().st_size
        if size > MAX_URDF_BYTES:
            raise FileFormatError(
                source, DOCUMENT_FIELD, f"a URDF of at most {MAX_URDF_BYTES} bytes, found {size}"
            )
        with open(urdf, "rb") as handle:
            data = handle.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise FileFormatError(source, DOCUMENT_FIELD, f"a readable file ({exc.strerror})") from None
    if len(data) > MAX_URDF_BYTES:  # grew since stat
        raise FileFormatError(source, DOCUMENT_FIELD, f"a URDF of at most {MAX_URDF_BYTES} bytes")
    return data


def resolve_named_file(filename: str, urdf_dir: Path, folder: Path) -> Path:
    """The file a URDF attribute names, resolved inside ``folder``.

    Raises:
        ValueError: with the reason (a URL, outside the folder, missing,
            too large).
    """
    if _URL.match(filename):
        scheme = filename.split("://", 1)[0]
        raise ValueError(
            f"a path relative to the URDF's folder, found a {scheme}:// URL {filename!r} "
            "(URLs are not resolved: the robot folder holds its meshes)"
        )
    if not filename.strip() or "\x00" in filename:
        raise ValueError(f"a file name, found {filename!r}")
    root = folder.resolve()
    path = (urdf_dir / filename).resolve()
    if not path.is_relative_to(root):
        raise ValueError(f"a file inside the robot folder {root}, found {filename!r}")
    if not path.is_file():
        raise ValueError(f"an existing file inside the robot folder, not found: {filename!r}")
    size = path.stat().st_size
    if size > MAX_MESH_BYTES:
        raise ValueError(f"a file of at most {MAX_MESH_BYTES} bytes, {filename!r} has {size}")
    return path


def read_urdf(urdf: Path, folder: Path) -> UrdfSummary:
    """Read and check a URDF of the robot folder ``folder`` (see the module doc).

    Raises:
        FileFormatError: naming the URDF, the element or ``<document>``,
            and the line.
    """
    data = _read_bytes(urdf)
    parser = xml.parsers.expat.ParserCreate()
    links: set[str] = set()
    joints: dict[str, str] = {}
    children: set[str] = set()
    files: list[Path] = []
    sizes: dict[Path, int] = {}
    stack: list[str] = []
    owner = [""]  # the link or joint the current element is in (for messages)
    count = [0]

    def line() -> int:
        return int(parser.CurrentLineNumber)

    def no_declarations(*_args: object) -> None:
        raise _Refused(DOCUMENT_FIELD, "a URDF without DOCTYPE or entity declarations", line())

    def start(tag: str, attrs: dict[str, str]) -> None:
        count[0] += 1
        if count[0] > MAX_URDF_ELEMENTS:
            raise _Refused(DOCUMENT_FIELD, f"at most {MAX_URDF_ELEMENTS} XML elements", line())
        depth = len(stack)
        stack.append(tag)
        if depth == 0:
            if tag != "robot":
                raise _Refused(DOCUMENT_FIELD, f"a <robot> root element, found <{tag}>", line())
        elif depth == 1 and tag in ("link", "joint"):
            name = attrs.get("name", "")
            owner[0] = f"{tag} '{name}'"
            if tag == "link":
                links.add(name)
            else:
                joints[name] = attrs.get("type", "")
        elif depth == 2 and stack[1] == "joint" and tag == "child":
            children.add(attrs.get("link", ""))
        if tag in _FILE_ELEMENTS:
            where = f"{owner[0]} <{tag}> filename" if owner[0] else f"<{tag}> filename"
            try:
                path = resolve_named_file(attrs.get("filename", ""), urdf.parent, folder)
            except ValueError as exc:
                raise _Refused(where, str(exc), line()) from None
            files.append(path)
            sizes.setdefault(path, path.stat().st_size)
            if sum(sizes.values()) > MAX_MESHES_BYTES:
                expected = f"meshes and textures of at most {MAX_MESHES_BYTES} bytes in all"
                raise _Refused(where, expected, line())

    def end(_tag: str) -> None:
        stack.pop()
        if len(stack) == 1:
            owner[0] = ""

    parser.StartDoctypeDeclHandler = no_declarations
    parser.EntityDeclHandler = no_declarations
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except _Refused as exc:
        raise FileFormatError(str(urdf), exc.field_name, exc.expected, exc.line) from None
    except xml.parsers.expat.ExpatError as exc:
        reason = xml.parsers.expat.errors.messages.get(exc.code, "syntax error")
        raise FileFormatError(
            str(urdf), DOCUMENT_FIELD, f"well-formed URDF XML ({reason})", exc.lineno
        ) from None
    roots = sorted(links - children)
    return UrdfSummary(
        frozenset(links), joints, roots[0] if len(roots) == 1 else None, tuple(files)
    )


def inside_folder(path: Path, folder: Path) -> bool:
    """True when ``path`` (resolved, links followed) lies inside ``folder``."""
    return Path(os.path.realpath(path)).is_relative_to(Path(os.path.realpath(folder)))


__all__ = ["UrdfSummary", "inside_folder", "read_urdf", "resolve_named_file"]
