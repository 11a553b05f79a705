"""One exception tree for everything gaitstudio refuses.

Every exception class of the package derives from :class:`GaitstudioError`
(``tests/test_errors.py`` walks every module to hold it), and the public
ones are defined here, beside it; the modules that raise them import them
from here and re-export them (``gaitstudio.sim.physics.PhysicsError`` is this
module's). A class that callers may also catch as a built-in error keeps
that built-in as a second base (``ValueError``, ``RuntimeError``). Two
private classes signal inside one module and never leave it:
``urdf_check._Refused`` and ``yaml_safe._LimitError`` (both become a
:class:`FileFormatError`).

::

    GaitstudioError
    ├── FileFormatError      a gait or robot file (file, field, line)
    ├── GaitError            a gait outside any file
    ├── RobotError           a robot description or query
    ├── InstallError         the built-in gaits and robots are missing
    ├── ControllerError      a controller request
    ├── EditorError          misuse of the editor API
    ├── PreviewError         misuse of a preview function
    ├── PreviewTimeout       a preview worker too slow (web app)
    ├── PreviewWorkerDied    a preview worker died twice (web app)
    ├── PreviewsClosed       (also RuntimeError) previews asked after close()
    ├── InputRefused         a browser client's value (web app)
    ├── NonFiniteError       (also ValueError) NaN/inf into a fast path
    ├── PhysicsError         (also ValueError) physics settings or inputs
    ├── SimLoopError         (also ValueError) sim-loop settings or commands
    └── StabilityInputError  (also ValueError) bad stability-function input
"""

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


class EditorError(GaitstudioError):
    """Programming misuse of the editor API (bad row/column index, wrong type).

    Never raised for what the user typed: that becomes a message in
    :class:`gaitstudio.studio.editor_check.DraftCheck`.
    """


class PreviewError(GaitstudioError):
    """Programming misuse of a preview function (bad shapes, bad arguments)."""


class PreviewTimeout(GaitstudioError):
    """A preview took longer than
    :data:`gaitstudio.web_panels.preview_compute.TIMEOUT_S` in the worker
    and was dropped."""


class PreviewWorkerDied(GaitstudioError):
    """The worker process died twice on one preview (which was dropped, not
    run in the app's own process, which it might take down too)."""


class PreviewsClosed(GaitstudioError, RuntimeError):
    """A preview was asked of
    :class:`gaitstudio.web_panels.preview_compute.ProcessPreviews` after its
    close()."""


class InputRefused(GaitstudioError):
    """A value sent by a browser client is not acceptable (shown, not raised)."""


class NonFiniteError(GaitstudioError, ValueError):
    """An input of a fast path is NaN or infinite."""


class PhysicsError(GaitstudioError, ValueError):
    """Invalid physics settings or inputs (bad shapes, non-finite values)."""


class SimLoopError(GaitstudioError, ValueError):
    """An invalid sim-loop setting or command (mode, speed, tick count)."""


class StabilityInputError(GaitstudioError, ValueError):
    """An input to a stability function has the wrong shape or is not finite."""


class SynthesisError(GaitstudioError):
    """``gaitstudio synthesize`` found no statically stable gait for the
    working legs (the message says why), or was asked for unknown legs."""


__all__ = [
    "DOCUMENT_FIELD",
    "ControllerError",
    "EditorError",
    "FileFormatError",
    "GaitError",
    "GaitstudioError",
    "InputRefused",
    "InstallError",
    "NonFiniteError",
    "PhysicsError",
    "PreviewError",
    "PreviewTimeout",
    "PreviewWorkerDied",
    "PreviewsClosed",
    "RobotError",
    "SimLoopError",
    "StabilityInputError",
    "SynthesisError",
]
