"""Files panel: the gait library, Load, Save, Export YAML and Import YAML.

- ``Load`` puts the selected library gait into the editor.
- ``Save`` writes the edited gait into the user's gaits folder
  (:func:`gaitstudio.gait.files.library_dir`: ``$GAITSTUDIO_GAITS`` or
  ``~/.local/share/gaitstudio/gaits``, created by the first save; never the
  built-in gaits inside the package; or the folder given) as
  ``<sanitised name>.yaml``, atomically (:func:`gaitstudio.gait.files.save_gait`).
  An existing file is never replaced silently: Save shows an ``Overwrite``
  button naming the file, and only a click on it replaces the file.
- ``Export YAML`` sends the edited gait to the browser as a download, in the
  gait file format (:func:`gaitstudio.gait.files.gait_to_yaml`).
- ``Import YAML`` reads an uploaded file with
  :func:`gaitstudio.gait.files.load_gait_text` (safe YAML, nothing executed, size
  and alias limits): a valid gait joins the app's gaits (the ``Destination
  gait`` dropdown) and the editor; a bad file gets a notification naming the
  file and the problem.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser

from gaitstudio.atomic_write import remove_stale_temp_files
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.files import gait_to_yaml, library_dir, load_gait_text, save_gait
from gaitstudio.gait.model import Gait
from gaitstudio.studio.editor_check import gait_warnings
from gaitstudio.web_panels import InputRefused, SimSnapshotLike, choice, guarded, notify
from gaitstudio.web_panels.editor import EditorPanel, problem_lines
from gaitstudio.web_panels.markdown import literal

#: Longest uploaded file name shown in messages [characters].
MAX_SHOWN_NAME = 80
_UNSAFE = re.compile(r"[^A-Za-z0-9_-]+")


def safe_file_stem(name: str) -> str:
    """A file name stem from a gait name: letters, digits, '_' and '-' only
    (others become '_'), at most 64 characters, never empty or hidden."""
    stem = _UNSAFE.sub("_", name).strip("_")[:64]
    return stem or "gait"


def shown_name(name: object) -> str:
    """An uploaded file name, made printable and short for messages."""
    text = "".join(ch if ch.isprintable() else "?" for ch in str(name))
    return text if len(text) <= MAX_SHOWN_NAME else text[: MAX_SHOWN_NAME - 1] + "…"


@dataclass(frozen=True)
class FilesHandles:
    """GUI handles of the files panel."""

    library: viser.GuiDropdownHandle[str]
    load: viser.GuiButtonHandle
    save: viser.GuiButtonHandle
    overwrite: viser.GuiButtonHandle
    export: viser.GuiButtonHandle
    upload: viser.GuiUploadButtonHandle
    status: viser.GuiMarkdownHandle


class FilesPanel:
    """Library dropdown + Load/Save (with overwrite confirmation)/Export/Import."""

    def __init__(
        self,
        gui: viser.GuiApi,
        editor: EditorPanel,
        gaits: Callable[[], Mapping[str, Gait]],
        add_gaits: Callable[[Mapping[str, Gait]], None],
        *,
        directory: Path | str | None = None,
    ) -> None:
        self._editor = editor
        self._gaits = gaits
        self._add_gaits = add_gaits
        self._directory = None if directory is None else Path(directory)
        self._lock = threading.Lock()
        self._pending: tuple[Path, str] | None = None
        remove_stale_temp_files(self.directory)  # of saves killed before their rename
        names = self._names()
        with gui.add_folder("Files"):
            library = gui.add_dropdown(
                "Gait", names or ("-",), initial_value=(names or ("-",))[0],
                hint="the library's files, and the gaits applied or imported in this "
                "session (on disk only once saved)",
            )  # fmt: skip
            load = gui.add_button("Load", hint="put the selected gait into the editor")
            save = gui.add_button("Save", hint="save the edited gait into your gaits folder")
            overwrite = gui.add_button("Overwrite", color="red", visible=False)
            export = gui.add_button("Export YAML", hint="download the edited gait")
            upload = gui.add_upload_button(
                "Import YAML", mime_type=".yaml,.yml,text/yaml,application/x-yaml"
            )
            status = gui.add_markdown(f"Your gaits folder (Save): `{self.directory}`")
        self.handles = FilesHandles(library, load, save, overwrite, export, upload, status)
        load.on_click(guarded(self._on_load))
        save.on_click(guarded(self._on_save))
        overwrite.on_click(guarded(self._on_overwrite))
        export.on_click(guarded(self._on_export))
        upload.on_upload(guarded(self._on_import))
        editor.add_listener(self._forget_pending)

    @property
    def directory(self) -> Path:
        """Where Save writes (the library folder unless given)."""
        return self._directory if self._directory is not None else library_dir()

    def _names(self) -> tuple[str, ...]:
        return tuple(self._gaits())

    def refresh_library(self, select: str | None = None) -> None:
        """Offer the app's gaits in the dropdown (selecting ``select``)."""
        names = self._names()
        if not names:
            return
        dropdown = self.handles.library
        if tuple(dropdown.options) != names:
            dropdown.options = names
        if select is not None and select in names:
            dropdown.value = select  # type: ignore[misc]

    # -- load / save --------------------------------------------------------
    def _on_load(self, _event: Any) -> None:
        self._forget_pending()
        names = self._names()
        name = choice(self.handles.library.value, names, "Gait")
        self._editor.load_gait(self._gaits()[name])
        self.handles.status.content = f"Loaded **{literal(name)}** into the editor."

    def _valid_gait(self, action: str) -> Gait:
        """The edited gait; else InputRefused naming its first problem (and
        the Files status says so, so it never shows an older success)."""
        check = self._editor.check
        if check.gait is not None:
            return check.gait
        lines = problem_lines(self._editor.draft, check)
        first = lines[0] if lines else "it is not valid"
        more = f" (and {len(lines) - 1} more)" if len(lines) > 1 else ""
        text = f"{action} refused: the edited gait has problems: {first}{more}."
        text += " Fix them in the editor."
        self.handles.status.content = literal(text)
        raise InputRefused(text)

    def save(self, overwrite: bool = False) -> Path | None:
        """Save the edited gait; None (and the Overwrite button) if the file exists."""
        gait = self._valid_gait("Save")
        stem = safe_file_stem(gait.name)
        path = self.directory / f"{stem}.yaml"
        with self._lock:
            if overwrite:
                pending = self._pending
                if pending is None or pending[0] != path:
                    raise InputRefused("nothing to overwrite: press Save first")
            elif path.exists():
                self._pending = (path, gait.name)
                self.handles.overwrite.label = "Overwrite"
                self.handles.overwrite.visible = True
                self.handles.status.content = (
                    f"`{path.name}` exists in the library. Press **Overwrite** to replace it."
                )
                return None
            elif self._gaits().get(gait.name, gait) != gait:
                # no file of that name here, but another gait of that name (a
                # built-in one, or this session's): saving would replace it
                # (the gait itself, e.g. just applied or imported, is no other)
                self._pending = (path, gait.name)
                self.handles.overwrite.label = "Replace"
                self.handles.overwrite.visible = True
                self.handles.status.content = (
                    f"A gait named **{literal(gait.name)}** is already in the library. Press "
                    "**Replace** to save yours under that name: it takes that gait's place "
                    f"(in Files and Destination gait) while `{path.name}` is in `{self.directory}`."
                    " Or rename yours first."
                )
                return None
            self.directory.mkdir(parents=True, exist_ok=True)
            try:
                save_gait(gait, path, overwrite=overwrite)
            except FileExistsError:
                self._pending = (path, gait.name)
                self.handles.overwrite.label = "Overwrite"
                self.handles.overwrite.visible = True
                self.handles.status.content = f"`{path.name}` exists. Press **Overwrite**."
                return None
            self._pending = None
            self.handles.overwrite.visible = False
        self._add_gaits({gait.name: gait})
        self.refresh_library(select=gait.name)
        self.handles.status.content = f"Saved **{literal(gait.name)}** to `{path}`."
        return path

    def _forget_pending(self) -> None:
        """An edit cancels a pending overwrite (the confirmation was for the old gait)."""
        if self._pending is not None:
            self._pending = None
            self.handles.overwrite.visible = False

    def _on_save(self, event: Any) -> None:
        if self.save() is None:
            if self.handles.overwrite.label == "Replace":
                _notify(event, "Name taken", "Press Replace to save under it.", "yellow")
            else:
                _notify(event, "File exists", "Press Overwrite to replace it.", "yellow")

    def _on_overwrite(self, _event: Any) -> None:
        self.save(overwrite=True)

    # -- export / import ------------------------------------------------------
    def export_bytes(self) -> tuple[str, bytes]:
        """(file name, YAML bytes) of the edited gait (InputRefused if invalid)."""
        gait = self._valid_gait("Export")
        return f"{safe_file_stem(gait.name)}.yaml", gait_to_yaml(gait).encode("utf-8")

    def _on_export(self, event: Any) -> None:
        self._forget_pending()  # the Overwrite prompt was for Save, not this
        name, data = self.export_bytes()
        client = getattr(event, "client", None)
        if client is None:
            raise InputRefused("no browser to send the file to")
        client.send_file_download(name, data, save_immediately=True)
        self.handles.status.content = f"Exported `{name}`."

    def import_bytes(self, file_name: str, content: bytes) -> Gait:
        """Read an uploaded gait: join the app's gaits and load it into the editor.

        Raises:
            InputRefused: naming the file and the problem (the file's
                FileFormatError text, or the legs that do not fit).
        """
        return self._import(file_name, content)[0]

    def _import(self, file_name: str, content: bytes) -> tuple[Gait, tuple[str, ...]]:
        """:meth:`import_bytes`, with the gait's warnings (shown in the status)."""
        self._forget_pending()
        shown = shown_name(file_name)
        try:
            gait = load_gait_text(content, shown, legs=self._editor.legs)
            gait = gait.for_robot(self._editor.legs)
        except Exception as exc:  # a GaitstudioError names the field; anything else too
            text = str(exc) if isinstance(exc, GaitstudioError) else (
                f"unexpected error ({type(exc).__name__}: {exc})"
            )  # fmt: skip
            if shown not in text:
                text = f"{shown}: {text}"
            self.handles.status.content = f"Import failed: {literal(text)}"
            raise InputRefused(text) from exc
        self._add_gaits({gait.name: gait})
        self.refresh_library(select=gait.name)
        self._editor.load_gait(gait)
        status = f"Imported **{literal(gait.name)}** from {literal(shown)}."
        warnings = gait_warnings(gait)
        if warnings:
            status += " Warning: " + "; ".join(literal(w) for w in warnings) + "."
        self.handles.status.content = status
        return gait, warnings

    def upload_refused(self, client: Any, file_name: str, reason: str) -> None:
        """An upload the server dropped before it was read (too large: see
        :func:`gaitstudio.web_guard.bound_uploads`): the Files status says
        so, and ``client`` (the tab that sent it, or None) gets a notification."""
        text = f"{shown_name(file_name)}: refused unread: expected {reason}"
        self.handles.status.content = f"Import failed: {literal(text)}"
        notify(client, "Import failed", text, "red", auto_close_s=8.0)

    def _on_import(self, event: Any) -> None:
        uploaded = event.target.value
        name = getattr(uploaded, "name", "upload")
        content = getattr(uploaded, "content", b"")
        try:
            gait, warnings = self._import(name, content)
        except InputRefused as exc:
            _notify(event, "Import failed", str(exc), "red")
            return
        body = f"{gait.name} from {shown_name(name)}"
        if warnings:  # valid, but e.g. it cannot stand statically somewhere
            _notify(event, "Imported, with a warning", f"{body}: {'; '.join(warnings)}", "yellow")
        else:
            _notify(event, "Imported", body, "green")

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Keep the dropdown in step with the app's gaits."""
        names = self._names()
        if names and tuple(self.handles.library.options) != names:
            self.refresh_library()


def _notify(event: Any, title: str, body: str, color: str) -> None:
    notify(getattr(event, "client", None), title, body, color, auto_close_s=8.0)


__all__ = ["FilesHandles", "FilesPanel", "safe_file_stem", "shown_name"]
