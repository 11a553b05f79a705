"""Gait files (``gaits/*.yaml``, format version 1): load, validate, save, library.

Format reference: ``docs/formats.md``. Import these names from here (or
from :mod:`gaitstudio`). This module uses :mod:`gaitstudio.gait.model`; the
model never imports it back.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from gaitstudio.atomic_write import write_text_atomic
from gaitstudio.errors import DOCUMENT_FIELD, FileFormatError, GaitError
from gaitstudio.gait.names import LEG_NAME_PATTERN, NAME_PATTERN
from gaitstudio.gait.phase import FloatArray, format_phase, parse_phase
from gaitstudio.limits import MAX_KEYFRAMES, MAX_LEGS
from gaitstudio.package_data import builtin_dir, user_data_dir
from gaitstudio.yaml_safe import (
    YamlDocument,
    check_keys,
    parse_yaml,
    read_limited,
)

if TYPE_CHECKING:
    from gaitstudio.gait.model import Gait


GAIT_KEYS = ("name", "description", "period", "legs", "keyframes", "times")
"""Every key a gait file may have."""
GAIT_REQUIRED_KEYS = ("name", "period", "keyframes")
"""Keys a gait file must have."""
GAITS_ENV = "GAITSTUDIO_GAITS"
"""Environment variable naming the folder of the user's own gaits (:func:`library_dir`)."""


def _is_number(value: object) -> bool:
    """True for int/float YAML values (not booleans)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _fail(source: str, doc: YamlDocument, path: str, expected: str) -> FileFormatError:
    """A FileFormatError for ``path`` with its line."""
    return FileFormatError(source, path, expected, doc.line(path))


def _read_name(data: Mapping[str, Any], source: str, doc: YamlDocument) -> str:
    """The gait name (validated)."""
    name = data["name"]
    if not isinstance(name, str) or not NAME_PATTERN.match(name):
        raise _fail(source, doc, "name", f"1-64 letters, digits, '_' or '-', got {name!r}")
    return name


def _read_period(data: Mapping[str, Any], source: str, doc: YamlDocument) -> float:
    """The period [s] (a finite number > 0)."""
    period = data["period"]
    if not _is_number(period) or not math.isfinite(period) or period <= 0:
        raise _fail(source, doc, "period", f"a number of seconds > 0, got {period!r}")
    return float(period)


def _read_keyframes(data: Mapping[str, Any], source: str, doc: YamlDocument) -> FloatArray:
    """The (M, N) keyframe matrix [rad], each phase parsed and wrapped."""
    rows = data["keyframes"]
    if not isinstance(rows, list) or not rows:
        raise _fail(
            source,
            doc,
            "keyframes",
            "a non-empty list of keyframes (lists of phases), "
            f"got {type(rows).__name__ if rows != [] else 'an empty list'}",
        )
    if len(rows) > MAX_KEYFRAMES:  # before any phase is read
        raise _fail(source, doc, "keyframes", f"at most {MAX_KEYFRAMES} keyframes, got {len(rows)}")
    width: int | None = None
    matrix: list[list[float]] = []
    for k, row in enumerate(rows):
        path = f"keyframes[{k}]"
        if not isinstance(row, list) or not row:
            raise _fail(source, doc, path, "a non-empty list of phases, one per leg")
        if len(row) > MAX_LEGS:
            raise _fail(source, doc, path, f"at most {MAX_LEGS} phases (legs), got {len(row)}")
        if width is None:
            width = len(row)
        elif len(row) != width:
            raise _fail(source, doc, path, f"{width} phases like keyframes[0], got {len(row)}")
        parsed = []
        for i, value in enumerate(row):
            try:
                parsed.append(parse_phase(value))
            except ValueError as exc:
                where = f"keyframe {k + 1}, column {i + 1}, counting from 1"
                raise _fail(source, doc, f"{path}[{i}]", f"a phase ({where}): {exc}") from None
        matrix.append(parsed)
    return np.array(matrix, dtype=float)


def _read_legs(
    data: Mapping[str, Any], source: str, doc: YamlDocument, num_legs: int
) -> tuple[str, ...]:
    """Leg names (numbers become text), unique, one per keyframe column."""
    if "legs" not in data:
        return ()
    legs = data["legs"]
    if not isinstance(legs, list):
        raise _fail(source, doc, "legs", "a list of leg names")
    if len(legs) > MAX_LEGS:
        raise _fail(source, doc, "legs", f"at most {MAX_LEGS} leg names, got {len(legs)}")
    names: list[str] = []
    for i, leg in enumerate(legs):
        text = str(leg) if isinstance(leg, (int, str)) and not isinstance(leg, bool) else None
        if text is None or not LEG_NAME_PATTERN.match(text):
            raise _fail(
                source,
                doc,
                f"legs[{i}]",
                f"a leg name (letters, digits, '_', '.', '-'), got {leg!r}",
            )
        if text in names:
            raise _fail(source, doc, f"legs[{i}]", f"each leg once; {text!r} is repeated")
        names.append(text)
    if len(names) != num_legs:
        raise _fail(
            source, doc, "legs", f"{num_legs} leg names (one per keyframe column), got {len(names)}"
        )
    return tuple(names)


def _read_times(
    data: Mapping[str, Any], source: str, doc: YamlDocument, num_keyframes: int
) -> FloatArray:
    """Keyframe times (cycle fractions): first 0, strictly increasing, < 1."""
    if "times" not in data:
        return np.zeros(0)
    times = data["times"]
    if not isinstance(times, list) or len(times) != num_keyframes:
        count = len(times) if isinstance(times, list) else type(times).__name__
        raise _fail(source, doc, "times", f"a list of {num_keyframes} cycle fractions, got {count}")
    previous = -1.0
    for i, value in enumerate(times):
        path = f"times[{i}]"
        if not _is_number(value) or not math.isfinite(value):
            raise _fail(source, doc, path, f"a number (cycle fraction), got {value!r}")
        if i == 0 and value != 0:
            raise _fail(source, doc, path, f"0 (the first keyframe starts the cycle), got {value}")
        if value <= previous or value >= 1:
            raise _fail(source, doc, path, f"a fraction > times[{i - 1}] and < 1, got {value}")
        previous = float(value)
    return np.array(times, dtype=float)


def gait_from_mapping(
    data: Any,
    source: str,
    legs: Sequence[str] | None = None,
    doc: YamlDocument | None = None,
) -> Gait:
    """Build a gait from parsed YAML data, validating every field.

    Args:
        data: the file's top-level mapping.
        source: file name used in error messages.
        legs: a robot's leg names; when given the gait is checked and
            reordered with :meth:`Gait.for_robot`.
        doc: the parsed document, for line numbers (optional).

    Raises:
        FileFormatError: naming ``source``, the field and what was expected.
    """
    doc = doc if doc is not None else YamlDocument(data)
    if not isinstance(data, dict):
        found = "an empty file" if data is None else type(data).__name__
        raise _fail(
            source, doc, DOCUMENT_FIELD, f"a mapping with keys name, period, keyframes; got {found}"
        )
    check_keys(data, GAIT_KEYS, GAIT_REQUIRED_KEYS, source, doc)
    name = _read_name(data, source, doc)
    description = data.get("description", "")
    if description is None:
        description = ""
    if not isinstance(description, str):
        raise _fail(source, doc, "description", "text")
    period = _read_period(data, source, doc)
    keyframes = _read_keyframes(data, source, doc)
    leg_names = _read_legs(data, source, doc, keyframes.shape[1])
    times = _read_times(data, source, doc, keyframes.shape[0])
    from gaitstudio.gait.model import Gait

    try:
        gait = Gait(name, keyframes, period, times, leg_names, description)
    except GaitError as exc:  # pragma: no cover - the readers check everything first
        raise _fail(source, doc, DOCUMENT_FIELD, str(exc)) from None
    if legs is not None:
        try:
            gait = gait.for_robot(legs)
        except GaitError as exc:
            if "legs" in data:
                raise _fail(source, doc, "legs", f"the robot's legs: {exc}") from None
            raise _fail(  # no legs list: the columns are legs 1..n
                source,
                doc,
                "keyframes",
                f"{keyframes.shape[1]} columns for the robot's {len(legs)} legs "
                f"({', '.join(legs)}); give each column's leg in a 'legs' list",
            ) from None
    return gait


def load_gait_text(
    text: str | bytes, source: str = "<text>", legs: Sequence[str] | None = None
) -> Gait:
    """Parse a gait from YAML text or bytes (e.g. an upload).

    Raises:
        FileFormatError: naming ``source``.
    """
    doc = parse_yaml(text, source)
    return gait_from_mapping(doc.data, source, legs=legs, doc=doc)


def load_gait(path: str | Path, legs: Sequence[str] | None = None) -> Gait:
    """Load a gait file (format version 1).

    Raises:
        FileFormatError: naming the file, field, line and what was expected.
    """
    source = str(path)
    return load_gait_text(read_limited(path, source), source, legs=legs)


def _yaml_number(value: float) -> str:
    """A float as YAML text that PyYAML reads back as the same float."""
    text = repr(float(value))
    mantissa, sep, exponent = text.partition("e")
    if sep and "." not in mantissa:
        text = f"{mantissa}.0e{exponent}"
    return text


def _yaml_text_entry(key: str, text: str) -> str:
    """``key: text`` as YAML that reads back to exactly ``text``.

    PyYAML's single-quoted style folds some line breaks (e.g. U+0085), so
    double quotes (every character escapable) are used when needed.
    """
    entry = yaml.safe_dump({key: text}, allow_unicode=True, width=1 << 30).rstrip("\n")
    if yaml.safe_load(entry) != {key: text}:
        entry = yaml.safe_dump(
            {key: text}, allow_unicode=True, width=1 << 30, default_style='"'
        ).rstrip("\n")
    return entry


def gait_to_yaml(gait: Gait) -> str:
    """YAML text of a gait (format version 1); loading it gives ``gait`` exactly.

    Phases are written as ``k pi/q`` strings where that is exact, else as
    floats [rad]; times are written only when not uniform.
    """
    plain = yaml.safe_load(gait.name) == gait.name
    lines = [f"name: {gait.name if plain else json.dumps(gait.name)}"]
    if gait.description:
        lines.append(_yaml_text_entry("description", gait.description))
    lines.append(f"period: {_yaml_number(gait.period_s)}  # [s] per gait cycle")
    lines.append("legs: [" + ", ".join(json.dumps(leg) for leg in gait.legs) + "]")
    lines.append("keyframes:  # phases [rad]; 0 = liftoff, pi = touchdown")
    for row in gait.keyframes:
        lines.append("  - [" + ", ".join(format_phase(float(p)) for p in row) + "]")
    if not gait.uniform_times:
        lines.append("times: [" + ", ".join(_yaml_number(t) for t in gait.times) + "]")
    return "\n".join(lines) + "\n"


def save_gait(gait: Gait, path: str | Path, overwrite: bool = False) -> Path:
    """Write a gait file atomically (:func:`~gaitstudio.atomic_write.write_text_atomic`:
    temp file in the same folder, rename, folder flushed; stale temp files
    of killed writers removed).

    A new file gets mode 0644 like the library's files (the temp file would
    be 0600); a replaced file keeps its mode.

    Returns:
        The path written.

    Raises:
        FileExistsError: when ``path`` exists and ``overwrite`` is False.
    """
    target = Path(path)
    if target.exists() and not overwrite:
        raise FileExistsError(f"{target} exists; pass overwrite=True to replace it")
    text = gait_to_yaml(gait)
    try:
        mode = target.stat().st_mode & 0o777
    except FileNotFoundError:
        mode = 0o644
    return write_text_atomic(target, text, mode)


def builtin_gaits_dir() -> Path:
    """The built-in gait library (the paper's gaits): the repository's
    ``gaits/``, shipped in a wheel as ``gaitstudio/data/gaits``
    (:func:`gaitstudio.package_data.builtin_dir`).

    Raises:
        InstallError: the folder is missing (a broken install).
    """
    return builtin_dir("gaits")


def user_gaits_dir() -> Path:
    """The user's own gaits by default: ``$XDG_DATA_HOME/gaitstudio/gaits``
    (``~/.local/share/gaitstudio/gaits``); it may not exist yet."""
    return user_data_dir() / "gaits"


def library_dir() -> Path:
    """Where new gaits are saved: ``$GAITSTUDIO_GAITS`` if set, else
    :func:`user_gaits_dir`; never the built-in folder (inside an installed
    package). It may not exist yet (Save creates it)."""
    override = os.environ.get(GAITS_ENV)
    if override:
        return Path(override).expanduser()
    return user_gaits_dir()


def library_dirs() -> tuple[Path, ...]:
    """The folders of the gait library, in order: the built-in gaits, then
    the user's (:func:`library_dir`; its gaits join the built-in ones and
    replace those of the same name)."""
    builtin, own = builtin_gaits_dir(), library_dir()
    if own.resolve() == builtin.resolve():
        return (builtin,)
    return (builtin, own)


def _library_files(directory: Path) -> list[Path]:
    """The ``*.yaml`` files of a folder in file-name order."""
    return sorted(p for p in directory.glob("*.yaml") if p.is_file())


def load_library(
    directory: str | Path | None = None, legs: Sequence[str] | None = None
) -> dict[str, Gait]:
    """All gaits by name: of ``directory``, or of every folder of
    :func:`library_dirs` (a later folder's gait replaces an earlier one of the
    same name); in file-name order within a folder.

    Raises:
        FileFormatError: for a bad file or two files of one folder with the same gait name.
    """
    folders = (Path(directory),) if directory is not None else library_dirs()
    gaits: dict[str, Gait] = {}
    for folder in folders:
        own: dict[str, Gait] = {}
        for path in _library_files(folder):
            gait = load_gait(path, legs=legs)
            if gait.name in own:
                raise FileFormatError(
                    str(path), "name", f"a name not used by another file ({gait.name!r} is)", None
                )
            own[gait.name] = gait
        gaits.update(own)
    return gaits


def resolve_gait(name_or_path: str | Path, legs: Sequence[str] | None = None) -> Gait:
    """A gait from a library name (``tripod``) or a path to a YAML file.

    Raises:
        GaitError: unknown library name (listing the known ones).
        FileFormatError: a bad file.
    """
    text = str(name_or_path)
    looks_like_path = (
        isinstance(name_or_path, Path)
        or text.endswith((".yaml", ".yml"))
        or os.sep in text
        or "/" in text
    )
    if looks_like_path:
        return load_gait(text, legs=legs)
    folders = library_dirs()
    if NAME_PATTERN.match(text):
        # by gait name, as load_library: the user's own gaits first, the file
        # named after the gait tried before the others of its folder
        for folder in reversed(folders):
            candidate = folder / f"{text}.yaml"
            paths = _library_files(folder)
            if candidate.is_file():
                paths = [candidate, *(p for p in paths if p != candidate)]
            for path in paths:
                gait = load_gait(path, legs=legs)
                if gait.name == text:
                    return gait
    known = ", ".join(dict.fromkeys(p.stem for f in folders for p in _library_files(f))) or "none"
    where = " and ".join(str(f) for f in folders)
    raise GaitError(f"unknown gait {text!r}: not a file, and the library ({where}) has: {known}")
