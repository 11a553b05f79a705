"""Gait editor panel: the keyframe matrix K as a grid of text inputs, and Apply.

The panel keeps one :class:`~gaitstudio.studio.editor.GaitDraft` (what the user has
typed) as the single source of truth; every GUI edit makes a new draft with
one method of the draft, :func:`gaitstudio.studio.editor_check.validate` checks it, and
the widgets are refreshed from the draft. Grid rebuilds (adding or removing
keyframes) recreate the row handles; the draft survives them.

Layout: name, period, description; "Custom keyframe times"; one checkbox per
leg ("Raise leg 3": pi/2 in every keyframe); a folder per keyframe with one
text input per leg (``0``, ``pi``, ``3pi/2``, radians, as in the YAML
export), its time (when custom) and Up/Down/Duplicate/Remove; "Add
keyframe"; "Apply" (a transition to the edited gait, target "auto"); a
problems list naming keyframe and leg. A bad cell's label gets a warning sign
and its hint the message; nothing the user types raises.

Threads: Viser runs callbacks on its pool; the draft is swapped under a lock.
The render thread reads :attr:`EditorPanel.version` / :meth:`EditorPanel.state`
to redraw figures, and listeners (e.g. the preview worker's wake-up) are told
after each change; a listener must not block.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import viser

from gaitstudio.gait.model import Gait
from gaitstudio.sim.sim_loop import RequestTransition
from gaitstudio.studio.editor import GaitDraft
from gaitstudio.studio.editor_check import DraftCheck, too_few_feet_down, validate
from gaitstudio.web_panels import InputRefused, Post, SimSnapshotLike, guarded, notify
from gaitstudio.web_panels.markdown import literal

_LOG = logging.getLogger("gaitstudio.web")

#: Options of each keyframe row's button group.
ROW_ACTIONS: tuple[str, ...] = ("Up", "Down", "Duplicate", "Remove")
#: Mark prefixed to the label of an input whose text is invalid.
ERROR_MARK = "⚠"
#: Most problems listed in the problems markdown.
MAX_PROBLEMS_SHOWN = 12
#: Hints (tooltips) of the text inputs while their text is valid; an error
#: replaces them. Every input always has a hint: viser wraps an input that
#: has one in a tooltip, so a hint coming or going re-creates the input
#: under the user's caret and drops the keys typed next.
NAME_HINT = "letters, digits, '_' and '-'"
PERIOD_HINT = "seconds per cycle, > 0"
CELL_HINT = "this leg's phase at this keyframe: 3pi/2, 1.5pi or radians in [0, 2pi)"
TIME_HINT = "when the keyframe is reached, as a fraction of the cycle in [0, 1)"


@dataclass(frozen=True)
class EditorHandles:
    """GUI handles of the editor that live as long as the panel."""

    name: viser.GuiTextHandle
    period: viser.GuiTextHandle
    description: viser.GuiTextHandle
    custom_times: viser.GuiCheckboxHandle
    raised: tuple[viser.GuiCheckboxHandle, ...]
    grid: viser.GuiFolderHandle
    add: viser.GuiButtonHandle
    apply: viser.GuiButtonHandle
    problems: viser.GuiMarkdownHandle


@dataclass(frozen=True)
class RowHandles:
    """Handles of one keyframe row (recreated when the row count changes)."""

    folder: viser.GuiFolderHandle
    cells: tuple[viser.GuiTextHandle, ...]
    time: viser.GuiTextHandle
    actions: viser.GuiButtonGroupHandle


def cell_label(leg: str, error: str | None) -> str:
    """Label of a cell: ``Leg 3``, or ``⚠ Leg 3`` when its text is invalid."""
    return f"{ERROR_MARK} Leg {leg}" if error else f"Leg {leg}"


def problem_lines(draft: GaitDraft, check: DraftCheck) -> list[str]:
    """Every problem of a draft as plain text, keyframes from 1, legs by name."""
    lines: list[str] = []
    for (row, col), message in sorted(check.cell_errors.items()):
        lines.append(f"Keyframe {row + 1}, leg {draft.legs[col]}: {message}")
    for key, message in sorted(check.field_errors.items()):
        if key.startswith("times["):
            index = int(key[6:-1])
            lines.append(f"Keyframe {index + 1} time: {message}")
        elif key != "times" or not any(k.startswith("times[") for k in check.field_errors):
            lines.append(f"{key.capitalize()}: {message}")
    return lines


def problems_text(draft: GaitDraft, check: DraftCheck) -> str:
    """Markdown list of every problem and warning (the user's text in them
    shown literally: :func:`~gaitstudio.web_panels.markdown.literal`)."""
    lines = problem_lines(draft, check)
    if lines:
        shown = [f"- {literal(line)}" for line in lines[:MAX_PROBLEMS_SHOWN]]
        more = len(lines) - len(shown)
        tail = f"\n- ... and {more} more" if more > 0 else ""
        return f"**{len(lines)} problem{'s' if len(lines) != 1 else ''}** (Apply is refused):\n" + (
            "\n".join(shown) + tail
        )
    gait = check.gait
    assert gait is not None
    m = gait.num_keyframes
    head = (
        f"Valid gait **{literal(gait.name)}**: {m} keyframe{'s' if m != 1 else ''}, "
        f"period {gait.period_s:g} s"
    )
    if check.warnings:
        warn = "\n".join(f"- {literal(w)}" for w in check.warnings[:MAX_PROBLEMS_SHOWN])
        return f"{head}  \nWarnings:\n{warn}"
    return head


class EditorPanel:
    """The keyframe grid; ``Apply`` posts ``RequestTransition(gait, None, "auto")``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        post: Post,
        draft: GaitDraft,
        *,
        on_apply: Callable[[Gait], None] | None = None,
    ) -> None:
        self._gui = gui
        self._post = post
        self._on_apply = on_apply
        # the draft version whose Apply was asked to be pressed again (a gait
        # with too few feet down); an edit makes a new version
        self._confirmed_version: int | None = None
        self._lock = threading.RLock()
        self._local = threading.local()
        self._listeners: list[Callable[[], object]] = []
        self._draft = draft
        self._check = validate(draft)
        self.version = 0
        self.legs: tuple[str, ...] = tuple(draft.legs)
        self.rows: list[RowHandles] = []
        # what each text input was last given from the draft (id(handle) ->
        # text): a field is only written when the draft's text for it
        # changes, so a refresh never overwrites an edit still in flight
        # from the browser in another field
        self._pushed: dict[int, str] = {}
        with gui.add_folder("Gait editor"):
            name = gui.add_text("Name", draft.name, hint=NAME_HINT)
            period = gui.add_text("Period [s]", draft.period_text, hint=PERIOD_HINT)
            description = gui.add_text("Description", draft.description)
            custom = gui.add_checkbox(
                "Custom keyframe times",
                draft.times_text is not None,
                hint="off: keyframe k at k / M of the cycle",
            )
            with gui.add_folder("Raised legs", expand_by_default=False):
                raised = tuple(
                    gui.add_checkbox(
                        f"Raise leg {leg}", draft.is_raised(i), hint="pi/2 in every keyframe"
                    )
                    for i, leg in enumerate(self.legs)
                )
            grid = gui.add_folder("Keyframes (phases: 0, pi, 3pi/2 or radians)")
            add = gui.add_button("Add keyframe", hint="a copy of the last keyframe")
            apply = gui.add_button(
                "Apply", color="green", hint="make this gait the live target (transition)"
            )
            problems = gui.add_markdown("")
        self.handles = EditorHandles(
            name, period, description, custom, raised, grid, add, apply, problems
        )
        name.on_update(self._callback(lambda e: self._edit(lambda d: d.set_name(_text(e)))))
        period.on_update(self._callback(lambda e: self._edit(lambda d: d.set_period(_text(e)))))
        description.on_update(
            self._callback(lambda e: self._edit(lambda d: d.set_description(_text(e))))
        )
        custom.on_update(self._callback(self._on_custom_times))
        for i, box in enumerate(raised):
            box.on_update(self._callback(self._raise_handler(i)))
        add.on_click(self._callback(lambda _e: self._edit(lambda d: d.add_keyframe())))
        apply.on_click(self._callback(self._on_apply_click))
        with self._lock:
            self._refresh()

    # -- public ---------------------------------------------------------------
    @property
    def draft(self) -> GaitDraft:
        """The draft now shown."""
        return self._draft

    @property
    def check(self) -> DraftCheck:
        """:func:`validate` of :attr:`draft`."""
        return self._check

    def state(self) -> tuple[int, GaitDraft, DraftCheck]:
        """(version, draft, check), consistent with each other."""
        with self._lock:
            return self.version, self._draft, self._check

    def add_listener(self, listener: Callable[[], object], *, first: bool = False) -> None:
        """Call ``listener()`` (from the editing thread) after every change;
        ``first``: before the listeners added so far."""
        if first:
            self._listeners.insert(0, listener)
        else:
            self._listeners.append(listener)

    def set_draft(self, draft: GaitDraft) -> None:
        """Show another draft (e.g. a loaded gait); its legs must be the editor's.

        Raises:
            InputRefused: other legs than the robot's.
        """
        if tuple(draft.legs) != self.legs:
            raise InputRefused(
                f"the editor's legs are {', '.join(self.legs)}; got {', '.join(draft.legs)}"
            )
        with self._lock:
            self._set(draft)
        self._notify()

    def load_gait(self, gait: Gait) -> None:
        """Show ``gait`` (reordered to the editor's legs when needed)."""
        try:
            gait = gait.for_robot(self.legs)
        except Exception as exc:
            raise InputRefused(str(exc)) from exc
        self.set_draft(GaitDraft.from_gait(gait))

    def apply(self) -> Gait:
        """Post a transition to the edited gait; raises InputRefused if it is invalid."""
        check = self._check
        gait = check.gait
        if gait is None:
            count = len(check.cell_errors) + len(check.field_errors)
            raise InputRefused(f"the gait has {count} problem(s); see the list under Apply")
        if self._on_apply is not None:
            self._on_apply(gait)
        self._post(RequestTransition(gait, None, "auto"))
        return gait

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Nothing live to show (the draft is redrawn when it changes)."""

    # -- editing --------------------------------------------------------------
    def _callback(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        """A guarded callback that ignores the events of the panel's own refresh."""

        def handler(event: Any) -> None:
            if getattr(self._local, "refreshing", False):
                return
            fn(event)

        handler.__name__ = getattr(fn, "__name__", "editor_callback")
        return guarded(handler)

    def _edit(self, change: Callable[[GaitDraft], GaitDraft]) -> None:
        with self._lock:
            self._set(change(self._draft))
        self._notify()

    def _set(self, draft: GaitDraft) -> None:
        """Swap the draft and refresh the widgets (lock held; then :meth:`_notify`)."""
        self._draft = draft
        self._check = validate(draft)
        self.version += 1
        self._refresh()

    def _notify(self) -> None:
        """Tell the listeners (outside the lock, so they may call :meth:`state`)."""
        for listener in self._listeners:
            try:
                listener()
            except Exception:
                _LOG.exception("editor listener failed")

    def _cell_handler(self, row: int, col: int) -> Callable[[Any], None]:
        return lambda e: self._edit(lambda d: d.set_cell(row, col, _text(e)))

    def _time_handler(self, row: int) -> Callable[[Any], None]:
        return lambda e: self._edit(lambda d: d.set_time(row, _text(e)))

    def _raise_handler(self, col: int) -> Callable[[Any], None]:
        return lambda e: self._edit(lambda d: d.set_raised(col, bool(e.target.value)))

    def _row_handler(self, row: int) -> Callable[[Any], None]:
        def handler(event: Any) -> None:
            action = event.target.value
            count = self._draft.num_keyframes
            if action == "Up" and row == 0:
                raise InputRefused(f"Keyframe {row + 1} is the first already")
            if action == "Down" and row == count - 1:
                raise InputRefused(f"Keyframe {row + 1} is the last already")
            if action == "Up":
                self._edit(lambda d: d.move_keyframe(row, -1))
            elif action == "Down":
                self._edit(lambda d: d.move_keyframe(row, 1))
            elif action == "Duplicate":
                self._edit(lambda d: d.duplicate_keyframe(row))
            elif action == "Remove":
                self._edit(lambda d: d.remove_keyframe(row))
            else:
                raise InputRefused(f"unknown keyframe action {action!r}")

        return handler

    def _on_custom_times(self, event: Any) -> None:
        if bool(event.target.value):
            self._edit(lambda d: d if d.times_text is not None else d.set_time(0, "0"))
        else:
            self._edit(lambda d: d.use_uniform_times())

    def _on_apply_click(self, event: Any) -> None:
        check, version = self._check, self.version
        risky = check.gait is not None and too_few_feet_down(check.gait)
        if risky and self._confirmed_version != version:
            # a gait that cannot stand at times: ask once per version
            self._confirmed_version = version
            notify(
                getattr(event, "client", None),
                "Press Apply again to run it",
                "At times this gait has fewer than 3 feet on the ground (see the "
                "warnings): the robot may not stay up. Apply again to run it anyway.",
                color="yellow",
                auto_close_s=10.0,
            )
            return
        self._confirmed_version = None
        gait = self.apply()
        notify(
            getattr(event, "client", None),
            "Applied",
            f"Transition to {gait.name} requested: the Transitions panel shows its progress.",
            color="green",
        )

    # -- drawing ----------------------------------------------------------------
    def _build_rows(self, count: int) -> None:
        """Recreate the keyframe folders (``count`` rows) inside the grid folder."""
        for row in self.rows:
            row.folder.remove()
        self.rows = []
        self._pushed.clear()  # new handles (and ids may be reused)
        gui = self._gui
        with self.handles.grid:
            for k in range(count):
                with gui.add_folder(f"Keyframe {k + 1}") as folder:
                    cells = tuple(
                        gui.add_text(f"Leg {leg}", "", hint=CELL_HINT) for leg in self.legs
                    )
                    time = gui.add_text("Time (cycle fraction)", "", visible=False, hint=TIME_HINT)
                    actions = gui.add_button_group("Keyframe", ROW_ACTIONS)
                for i, cell in enumerate(cells):
                    cell.on_update(self._callback(self._cell_handler(k, i)))
                time.on_update(self._callback(self._time_handler(k)))
                actions.on_click(self._callback(self._row_handler(k)))
                self.rows.append(RowHandles(folder, cells, time, actions))

    def _show(
        self, handle: viser.GuiTextHandle, value: str, label: str, error: str | None, hint: str
    ) -> None:
        """Show the draft's ``value`` in a text input (only when the draft's
        text for it changed since it was last shown) and its label and hint
        (``hint`` while valid)."""
        key = id(handle)
        if self._pushed.get(key) != value:
            self._pushed[key] = value
            if handle.value != value:
                handle.value = value  # type: ignore[misc]
        _show_label(handle, label, error, hint)

    def _refresh(self) -> None:
        """Make every widget show the draft (call with the lock held)."""
        self._local.refreshing = True
        try:
            self._refresh_widgets()
        finally:
            self._local.refreshing = False

    def _refresh_widgets(self) -> None:
        draft, check = self._draft, self._check
        if len(self.rows) != draft.num_keyframes:
            self._build_rows(draft.num_keyframes)
        h = self.handles
        show = self._show
        show(h.name, draft.name, "Name", check.field_errors.get("name"), NAME_HINT)
        show(
            h.period, draft.period_text, "Period [s]", check.field_errors.get("period"), PERIOD_HINT
        )
        if h.description.value != draft.description:
            h.description.value = draft.description  # type: ignore[misc]
        custom = draft.times_text is not None
        if h.custom_times.value != custom:
            h.custom_times.value = custom  # type: ignore[misc]
        for i, box in enumerate(h.raised):
            raised = draft.is_raised(i)
            if box.value != raised:
                box.value = raised  # type: ignore[misc]
        for k, row in enumerate(self.rows):
            for i, cell in enumerate(row.cells):
                error = check.cell_errors.get((k, i))
                show(cell, draft.cells[k][i], cell_label(self.legs[i], None), error, CELL_HINT)
            time_text = "" if draft.times_text is None else draft.times_text[k]
            time_error = check.field_errors.get(f"times[{k}]")
            show(row.time, time_text, "Time (cycle fraction)", time_error, TIME_HINT)
            if row.time.visible != custom:
                row.time.visible = custom
        text = problems_text(draft, check)
        if h.problems.content != text:
            h.problems.content = text


def _text(event: Any) -> str:
    value = event.target.value
    return value if isinstance(value, str) else str(value)


def _show_label(handle: viser.GuiTextHandle, label: str, error: str | None, hint: str) -> None:
    """A text input's label and hint: ``⚠ label`` and the message on error,
    else ``label`` and ``hint`` (never no hint: see :data:`CELL_HINT`)."""
    shown_label = f"{ERROR_MARK} {label}" if error else label
    if handle.label != shown_label:
        handle.label = shown_label
    shown_hint = error if error else hint
    if handle.hint != shown_hint:
        handle.hint = shown_hint


__all__ = [
    "CELL_HINT",
    "ERROR_MARK",
    "NAME_HINT",
    "PERIOD_HINT",
    "ROW_ACTIONS",
    "TIME_HINT",
    "EditorHandles",
    "EditorPanel",
    "RowHandles",
    "cell_label",
    "problem_lines",
    "problems_text",
]
