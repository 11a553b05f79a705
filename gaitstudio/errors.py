"""One exception tree for everything gaitstudio refuses."""

from __future__ import annotations

DOCUMENT_FIELD = "<document>"
"""The ``field`` of a :class:`FileFormatError` about the file as a whole."""


class GaitstudioError(Exception):
    """Base class of every error gaitstudio raises on purpose."""


class FileFormatError(GaitstudioError):
    """A gait or robot file is invalid.

    The message names the file, the field (with the YAML line where known)
    and what was expected, so the command line can print it as is.
    """

    def __init__(
        self,
        file: str,
        field: str,
        expected: str,
        line: int | None = None,
    ) -> None:
        self.file = file
        self.field = field
        self.expected = expected
        self.line = line
        where = f"{file}"
        if line is not None:
            where += f", line {line}"
        # the whole document (not a field): "bad.yaml: a mapping ..."
        what = "" if field == DOCUMENT_FIELD else f"field '{field}': "
        super().__init__(f"{where}: {what}{expected}")


class GaitError(GaitstudioError):
    """A gait is invalid (bad matrix, times, names) outside any file."""


class RobotError(GaitstudioError):
    """A robot description is invalid or a robot query cannot be answered."""


class InstallError(GaitstudioError):
    """gaitstudio's own files (its built-in gaits and robots) cannot be found."""


class ControllerError(GaitstudioError):
    """A controller request is invalid (e.g. a gait for another robot)."""
