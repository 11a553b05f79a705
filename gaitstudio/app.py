"""The web app (``gaitstudio serve``): a Viser server, the sim loop, the panels.

Threads and ownership (DESIGN.md "Data flow"):

- the sim loop thread (:class:`gaitstudio.sim.sim_loop.SimLoop`) alone owns the
  controller and the backend, and publishes immutable snapshots;
- Viser's thread pool runs GUI callbacks, which only post commands;
- one render thread (started by :meth:`App.start`) reads the latest
  snapshot at ~30 Hz and updates the panels and the 3D scene.
"""

from __future__ import annotations

import logging
import statistics
import threading
import time
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser

from gaitstudio.defaults import (
    DEFAULT_DT_S,
    DEFAULT_GAIT,
    DEFAULT_HOST,
    DEFAULT_LAMBDA,
    DEFAULT_PORT,
    DEFAULT_ROBOT,
)
from gaitstudio.errors import GaitstudioError
from gaitstudio.gait.model import Gait
from gaitstudio.sim.sim_loop import MODES, SimLoop
from gaitstudio.studio.editor import GaitDraft
from gaitstudio.web_guard import bound_uploads, guarded_server
from gaitstudio.web_panels import GaitLike, SimSnapshotLike
from gaitstudio.web_panels.edit_priority import HOLD_S, MAX_WAIT_S, EditClock, scene_waits
from gaitstudio.web_panels.editor import EditorPanel
from gaitstudio.web_panels.files import FilesPanel
from gaitstudio.web_panels.footfall import FootfallPanel
from gaitstudio.web_panels.gait import GaitPanel
from gaitstudio.web_panels.legs import LegsPanel
from gaitstudio.web_panels.phase_circles import PhaseCirclesPanel
from gaitstudio.web_panels.prediction import TransitionPredictor
from gaitstudio.web_panels.preview import PreviewPanel, PreviewWorker
from gaitstudio.web_panels.preview_compute import LocalPreviews, Previews, ProcessPreviews
from gaitstudio.web_panels.scene import Scene
from gaitstudio.web_panels.sim import SimPanel
from gaitstudio.web_panels.stability import StabilityPanel
from gaitstudio.web_panels.transitions import TransitionsPanel

_LOG = logging.getLogger("gaitstudio.web")

#: Render (publish-to-browser) rate of the app [Hz].
RENDER_HZ: float = 30.0
#: Transition predictions wait this long after an edit [s]: the editor's
#: previews use the same worker process.
EDIT_QUIET_S: float = 3.0


@dataclass(frozen=True)
class RobotView:
    """What the app needs to draw a robot.

    Attributes:
        urdf_path: URDF file of the robot.
        joint_names: the robot's joint names, leg-major (N * 3).
        num_legs: number of legs N.
        standing_height_m: body height above the ground when standing [m].
        camera_offset_m: where a new tab's camera starts, from the robot [m].
    """

    urdf_path: Path
    joint_names: tuple[str, ...]
    num_legs: int
    standing_height_m: float
    leg_names: tuple[str, ...] = ()
    camera_offset_m: tuple[float, float, float] = (0.7, -0.9, 0.6)

    @property
    def legs(self) -> tuple[str, ...]:
        """Leg names (``"1".."N"`` when not given)."""
        return self.leg_names or tuple(str(i + 1) for i in range(self.num_legs))


@dataclass(frozen=True)
class FrameStats:
    """Render cost per frame [ms] over the frames kept by the app."""

    frames: int
    median_ms: float
    p99_ms: float
    max_ms: float


def first_destination(gaits: Mapping[str, GaitLike], running: str) -> str | None:
    """The destination the Transitions panel offers first: the first gait
    (in ``gaits``' order) other than ``running`` that walks on every leg, so
    a first press makes an everyday transition (the library's first gait,
    alphabetically, is hind, which raises the front legs and shifts the
    body 0.3 m back); else the first other gait; None without one."""
    others = [name for name in gaits if name != running]
    for name in others:
        raised = getattr(gaits[name], "raised_legs", None)
        if raised is not None and not bool(raised.any()):
            return name
    return others[0] if others else None


class App:
    """The composed web app; build on port 0 in tests, then :meth:`close`."""

    def __init__(
        self,
        server: viser.ViserServer,
        sim: SimLoop,
        robot: RobotView,
        gaits: Mapping[str, GaitLike],
        *,
        initial_gait: str,
        mode: str = "physics",
        lam: float = DEFAULT_LAMBDA,
        render_hz: float = RENDER_HZ,
        previews: Previews | None = None,
        library_folder: Path | None = None,
    ) -> None:
        """``previews``: where the editor's previews are computed (the app
        owns and closes it); default :class:`LocalPreviews` without a robot,
        which leaves the stability preview out. ``library_folder``: where the
        Files panel saves (default :func:`gaitstudio.gait.files.library_dir`)."""
        self.server = server
        self.sim = sim
        self.render_period_s = 1.0 / float(render_hz)
        server.gui.configure_theme(control_width="large")
        with server.gui.add_folder("gaitstudio"):
            server.gui.add_markdown(
                "Keyframe CPG gait studio. Pick a destination gait and press "
                "**Transition**; the ground polygon turns red below 0.02 m margin."
            )
        self.sim_panel = SimPanel(server.gui, sim.post, mode=mode)
        self.gait_panel = GaitPanel(server.gui, sim.post, gaits, lam=lam)
        self.transitions = TransitionsPanel(
            server.gui, sim.post, gaits, initial_destination=first_destination(gaits, initial_gait)
        )
        self.gaits: dict[str, Any] = dict(gaits)
        self.previews: Previews = LocalPreviews(None) if previews is None else previews
        self.legs = LegsPanel(
            server.gui, robot.legs, sim.post, self.previews, lambda: self.gaits,
            self._on_synthesised, self._running_gait, scene=server.scene,
        )  # fmt: skip
        self.stability = StabilityPanel(server.gui)
        self._build_editor(server.gui, robot, initial_gait, self.previews, library_folder)
        #: predicts the selected transition from the live state (with a robot)
        self.predictor: TransitionPredictor | None = None
        if self.previews.has_robot:
            self.predictor = TransitionPredictor(
                sim.post, self.previews.predict, self.transitions.selection,
                strip=self.previews.strip,
                idle=lambda: time.monotonic() - self.edit_clock.edited_at_s > EDIT_QUIET_S,
            )  # fmt: skip
            predictor = self.predictor
            self.transitions.prediction = lambda: predictor.latest
            self.transitions.strip = lambda: predictor.latest_strip
        self.scene = Scene(
            server,
            robot.urdf_path,
            robot.joint_names,
            robot.num_legs,
            fps=render_hz,
            base_height_m=robot.standing_height_m,
            camera_offset_m=robot.camera_offset_m,
        )
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_tick: tuple[int, float] | None = None
        self.frame_times_s: deque[float] = deque(maxlen=10_000)
        self.render_errors = 0
        #: frames drawn without the 3D scene (it waited for an edit's figures)
        self.scene_skips = 0
        #: failed updates per panel class name (the render loop goes on)
        self.panel_errors: dict[str, int] = {}

    @property
    def url(self) -> str:
        """``http://HOST:PORT`` of the server (the port actually bound)."""
        return f"http://{self.server.get_host()}:{self.server.get_port()}"

    def _build_editor(
        self,
        gui: viser.GuiApi,
        robot: RobotView,
        initial_gait: str,
        previews: Previews,
        library_folder: Path | None,
    ) -> None:
        """The editor tabs: Gait editor (+ phase circles), Preview, Footfall, Files."""
        start = self.gaits.get(initial_gait)
        legs = robot.legs
        if isinstance(start, Gait):
            try:
                draft = GaitDraft.from_gait(start.for_robot(legs))
            except GaitstudioError:
                draft = GaitDraft.blank(legs)
        else:
            draft = GaitDraft.blank(legs)
        tabs = gui.add_tab_group()
        with tabs.add_tab("Gait editor"):
            self.editor = EditorPanel(gui, self.sim.post, draft, on_apply=self._on_apply)
            self.phase_circles = PhaseCirclesPanel(gui, self.editor)
        self.preview_worker = PreviewWorker(self.editor)
        self.edit_clock = EditClock()
        #: how long the 3D scene holds still after an edit, and at most while
        #: its previews are computed [s] (both 0: never; see edit_priority)
        self.edit_hold_s, self.edit_wait_s = HOLD_S, MAX_WAIT_S
        self.editor.add_listener(self.edit_clock.edited)
        with tabs.add_tab("Preview"):
            self.preview = PreviewPanel(gui, self.editor, self.preview_worker, previews)
        with tabs.add_tab("Footfall"):
            self.footfall = FootfallPanel(gui, legs)
        # after the convergence preview: the benchmarked figure comes first
        self.preview_worker.add_job("footfall", self.footfall.show_gait)
        with tabs.add_tab("Files"):
            self.files = FilesPanel(
                gui, self.editor, self._real_gaits, self.set_gaits, directory=library_folder
            )
        self.editor_tabs = tabs

    def _real_gaits(self) -> dict[str, Gait]:
        return {name: g for name, g in self.gaits.items() if isinstance(g, Gait)}

    def _on_synthesised(self, gait: Gait) -> None:
        """A gait for the working legs joins the library and opens in the editor."""
        self.set_gaits({gait.name: gait})
        self.editor.load_gait(gait)

    def _running_gait(self) -> str | None:
        snapshot = self.sim.latest()
        ctrl = None if snapshot is None else snapshot.controller
        return None if ctrl is None else str(ctrl.gait_name)

    def _on_apply(self, gait: Gait) -> None:
        """An applied edited gait joins the gaits offered by the other panels."""
        self.set_gaits({gait.name: gait})

    def set_gaits(self, gaits: Mapping[str, GaitLike]) -> None:
        """Offer more gaits (e.g. imported ones) in the gait and transition panels."""
        self.gaits.update(gaits)
        self.gait_panel.set_gaits(gaits)
        files = getattr(self, "files", None)
        if files is not None:
            files.refresh_library()
        names: Sequence[str] = (*self.transitions.gait_names, *gaits)
        self.transitions.set_gait_names(tuple(dict.fromkeys(names)), gaits)

    def render_once(self) -> bool:
        """Draw the latest snapshot if it is new; True if something was drawn."""
        snapshot: SimSnapshotLike | None = self.sim.latest()
        if snapshot is None:
            return False
        key = (snapshot.tick, float(getattr(snapshot, "published_wall_time", snapshot.sim_time_s)))
        if key == self._last_tick:
            return False
        self._last_tick = key
        start = time.perf_counter()
        panels = self._panels()
        if self._scene_may_draw():
            panels = (*panels, self.scene)
        else:
            self.scene_skips += 1
        with self.server.atomic():
            for panel in panels:
                try:
                    panel.update(snapshot)
                except Exception:  # one broken panel must not stop the others
                    self._panel_failed(panel)
        self.frame_times_s.append(time.perf_counter() - start)
        return True

    def _scene_may_draw(self) -> bool:
        """False for a moment after an edit (see :mod:`~gaitstudio.web_panels.edit_priority`)."""
        worker = self.preview_worker
        return not scene_waits(
            time.monotonic(),
            self.edit_clock.edited_at_s,
            self.editor.version,
            worker.done_version,
            hold_s=self.edit_hold_s,
            max_wait_s=self.edit_wait_s,
        )

    def _panel_failed(self, panel: object) -> None:
        """Count a panel's failed update; log the first few of each panel."""
        name = type(panel).__name__
        count = self.panel_errors.get(name, 0) + 1
        self.panel_errors[name] = count
        self.render_errors += 1
        if count <= 3:
            _LOG.exception("%s.update failed", name)

    def _panels(self) -> tuple[Any, ...]:
        """Panels updated from the render loop, the cheap phase circles first."""
        return (
            self.phase_circles, self.sim_panel, self.gait_panel, self.transitions,
            self.legs, self.stability, self.preview, self.footfall, self.files,
        )  # fmt: skip

    def _render_loop(self) -> None:
        next_frame = time.monotonic()
        while not self._stop.is_set():
            try:
                self.render_once()
            except Exception:  # a bad frame must not end the app
                self.render_errors += 1
                if self.render_errors <= 3:
                    _LOG.exception("render failed")
            next_frame += self.render_period_s
            delay = next_frame - time.monotonic()
            if delay < 0:
                next_frame = time.monotonic()
                delay = 0.0
            self._stop.wait(delay)

    def start(self) -> None:
        """Start the sim loop and the render thread."""
        self.sim.start()
        self.preview_worker.start()
        if self.predictor is not None:
            self.predictor.start()
        self._thread = threading.Thread(target=self._render_loop, name="gaitstudio-render")
        self._thread.daemon = True
        self._thread.start()

    def frame_stats(self) -> FrameStats:
        """Median, p99 and max render cost per frame [ms]."""
        times = sorted(1e3 * t for t in self.frame_times_s)
        if not times:
            return FrameStats(0, float("nan"), float("nan"), float("nan"))
        p99 = times[min(len(times) - 1, int(0.99 * len(times)))]
        return FrameStats(len(times), statistics.median(times), p99, times[-1])

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop rendering, the sim loop and the server (each within ``timeout_s``)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
        self.sim_panel.close()  # no put-back of a refused value after this
        self.gait_panel.close()
        self.transitions.close()
        # the worker process is stopped first: a preview job waiting on it
        # (e.g. while the process is still starting) then ends at once
        self.preview_worker.request_stop()
        self.previews.close()
        self.legs.close(timeout_s)
        if self.predictor is not None:
            self.predictor.close(timeout_s)  # (a synthesis under way ended with the previews)
        self.preview_worker.stop(timeout_s)
        self.sim.stop(timeout_s)
        self.server.stop()


def build_app(
    robot: str = DEFAULT_ROBOT,
    gait: str = DEFAULT_GAIT,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    *,
    mode: str = "physics",
    control_dt_s: float = DEFAULT_DT_S,
    publish_hz: float = RENDER_HZ,
    verbose: bool = False,
    allow_origins: Sequence[str] = (),
) -> App:
    """Load the robot and the gait library, build the sim loop and the app.

    The app is not started (call :meth:`App.start`). Raises GaitstudioError
    subclasses for an unknown robot or gait. The websocket takes the app's
    own origin and ``allow_origins`` only, and bounded frames and uploads
    (:mod:`gaitstudio.web_guard`).
    """
    from gaitstudio.control.controller import ControllerParams, GaitController
    from gaitstudio.gait.files import load_library, resolve_gait
    from gaitstudio.robot.model import Robot, load_robot_spec
    from gaitstudio.sim.backend import Backend, KinematicBackend
    from gaitstudio.sim.physics import MujocoBackend, PhysicsParams, control_substeps

    if mode not in MODES:
        raise GaitstudioError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    control_substeps(control_dt_s, PhysicsParams().timestep_s)  # a whole number of physics steps
    robot_model = Robot(load_robot_spec(robot))
    legs = tuple(robot_model.leg_names)
    start_gait = resolve_gait(gait, legs=legs)
    library: dict[str, Any] = dict(load_library(legs=legs))
    library.setdefault(start_gait.name, start_gait)
    params = ControllerParams()

    def make_controller() -> GaitController:
        # (called on the sim thread at each reset, a mode switch included)
        mode_params = params.for_physics() if sim.mode == "physics" else params
        return GaitController(robot_model, start_gait, mode_params)

    def make_backend(which: str) -> Backend:
        if which == "physics":
            return MujocoBackend(robot_model)
        return KinematicBackend(robot_model)

    sim = SimLoop(make_controller, make_backend, mode, control_dt_s, publish_hz, 1.0)
    server = guarded_server(host, port, allow_origins=allow_origins, verbose=verbose)
    spec = robot_model.spec
    # start close enough to see the legs and the support polygon (3/4 view)
    reach = max(max(abs(v) for v in leg.nominal_foot) for leg in spec.legs)
    camera = (2.4 * reach, -3.0 * reach, 2.0 * reach)
    server.initial_camera.position = camera  # "Reset view"
    server.initial_camera.look_at = (0.0, 0.0, 0.0)
    view = RobotView(
        urdf_path=Path(spec.urdf_path),
        joint_names=tuple(robot_model.joint_names_in_order),
        num_legs=int(robot_model.num_legs),
        standing_height_m=float(spec.standing_height_m),
        leg_names=legs,
        camera_offset_m=camera,
    )
    previews: ProcessPreviews | None = None
    try:
        # the editor's previews run in a worker process, with its own robot model
        previews = ProcessPreviews(spec)
        app = App(
            server, sim, view, library, initial_gait=start_gait.name, mode=mode,
            lam=float(params.cpg.lam), previews=previews,
        )  # fmt: skip
        bound_uploads(
            server,
            lambda client_id, name, why: app.files.upload_refused(
                server.get_clients().get(client_id), name, why
            ),
        )
        return app
    except Exception:
        if previews is not None:
            previews.close()
        server.stop()
        raise
