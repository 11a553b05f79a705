"""The 3D scene: the robot (URDF), ground grid, support polygon, COM, trails.

Drawn from a :class:`~gaitstudio.web_panels.SimSnapshotLike` at ~30 Hz:

- everything under one frame, ``/world`` (:data:`WORLD`), which "Follow
  robot" shifts so that the robot stays over the origin;
- the URDF under ``/world/robot``, posed from the backend's base pose, with
  the joint angles mapped to the URDF's actuated joints by name;
- a ground grid of lines around the robot, moved in whole 1 m sections as
  it walks (viser's infinite grid shader was a third of a software-WebGL
  frame);
- the support polygon of the grounded feet (the backend's measured contacts
  in physics mode), filled on the ground: green when the controller's margin
  is >= 0.02 m, red otherwise;
- the centre of mass projected on the ground (a sphere);
- the next keyframe's polygon and the body target region as outlines, from
  the body frame to the world by the base pose;
- the last ~1 s of foot trails as fading dots (a point cloud: fat line
  segments rebuilt at 30 Hz cost ~30-50 ms a frame in software WebGL, a
  point cloud almost nothing); a red sphere on each foot the stability
  search froze.

Geometry helpers are small pure functions in
:mod:`gaitstudio.web_panels.scene_geometry`; :class:`Scene` only draws.
"""

from __future__ import annotations

import time
import warnings
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.transforms as vtf
import yourdfpy
from numpy.typing import NDArray
from viser.extras import ViserUrdf

from gaitstudio.web_panels import FloatArray, SimSnapshotLike
from gaitstudio.web_panels.scene_geometry import (
    COM_COLOR,
    GRID_LINE_PX,
    NEXT_COLOR,
    OUTLINE_Z_M,
    POLYGON_Z_M,
    RED,
    TARGET_COLOR,
    TRAIL_DOT_M,
    TRAIL_S,
    IntArray,
    at_height,
    body_to_world,
    fan_faces,
    grid_origin,
    ground_grid,
    ground_hull,
    joint_permutation,
    joint_rotations_wxyz,
    legend_html,
    matte,
    outline_segments,
    support_color,
    trail_cloud,
)

# -- drawing ----------------------------------------------------------------
#: A joint frame is turned when its angle moved more than this [rad].
JOINT_TOL_RAD: float = 1e-3
#: A new tab's camera is moved onto the robot again after this [s] until the
#: tab reports it there, for at most _FRAME_GIVE_UP_S [s] after its first
#: camera report.
_FRAME_RETRY_S = 0.5
_FRAME_GIVE_UP_S = 5.0
#: The centre of mass's plumb line ends this far above the base's height [m].
COM_LINE_ABOVE_BASE_M: float = 0.2
#: Every drawing of the world hangs under this frame. "Follow robot" moves
#: the frame so that the robot stays over the origin, where the cameras look:
#: one scene message in the frame's batch, instead of a camera move per tab,
#: which a page applies apart from the batch and draws as a frame of its own.
WORLD = "/world"
#: Intensity of the scene's ambient light (beside viser's default lights).
AMBIENT_LIGHT: float = 1.0


@dataclass(frozen=True)
class SceneHandles:
    """Scene nodes that are updated in place (others are re-added by name)."""

    robot_frame: viser.FrameHandle
    ground: viser.FrameHandle
    com: viser.IcosphereHandle
    com_line: viser.LineSegmentsHandle
    frozen_feet: tuple[viser.IcosphereHandle, ...]
    follow: viser.GuiCheckboxHandle


class Scene:
    """The robot and its ground drawings; ``update`` draws one snapshot."""

    def __init__(
        self,
        server: viser.ViserServer,
        urdf_path: Path | str,
        robot_joint_names: Sequence[str],
        num_legs: int,
        *,
        fps: float = 30.0,
        base_height_m: float = 0.21,
        follow_robot: bool = True,
        camera_offset_m: tuple[float, float, float] = (0.7, -0.9, 0.6),
    ) -> None:
        self._server = server
        self._camera_offset = np.asarray(camera_offset_m, float)
        # no shadow maps: without a GPU they are most of a frame's rendering,
        # which competes with the editor's plots for the browser's CPU; no
        # environment map: without a GPU the page builds its lighting in
        # software, seconds in which it answers nothing (docs/architecture.md),
        # so matte materials and an ambient light instead
        server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        server.scene.configure_environment_map(None)
        server.scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_LIGHT)
        urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=True, build_scene_graph=True)
        matte(urdf.scene.geometry.values())
        self._world = server.scene.add_frame(WORLD, show_axes=False)
        # the ground: a grid of lines that follows the robot in whole sections
        ground = server.scene.add_frame(f"{WORLD}/ground", show_axes=False)
        grid_points, grid_colors = ground_grid()
        server.scene.add_line_segments(
            f"{WORLD}/ground/grid",
            grid_points,
            grid_colors,
            thickness=GRID_LINE_PX,
            thickness_units="screen",
        )
        frame = server.scene.add_frame(
            f"{WORLD}/robot", show_axes=False, position=(0.0, 0.0, base_height_m)
        )
        self.urdf = ViserUrdf(server, urdf, root_node_name=f"{WORLD}/robot")
        self.perm = joint_permutation(robot_joint_names, self.urdf.get_actuated_joint_names())
        self.urdf.update_cfg(np.zeros(len(self.perm)))  # fixed joints and origins, once
        self._joints = _revolute_frames(self.urdf, robot_joint_names)
        self._nodes: dict[str, tuple[object, tuple[int, ...]]] = {}
        self._shown_angles: FloatArray | None = None
        com = server.scene.add_icosphere(f"{WORLD}/overlay/com", radius=0.03, color=COM_COLOR)
        # the ground dot is under the body: a plumb line up through the body
        # shows where it is from the usual, raised camera
        top = base_height_m + COM_LINE_ABOVE_BASE_M
        com_line = server.scene.add_line_segments(
            f"{WORLD}/overlay/com_line",
            points=np.array([[[0.0, 0.0, OUTLINE_Z_M], [0.0, 0.0, top]]]),
            colors=COM_COLOR,
            thickness=0.006,
        )
        frozen = tuple(
            server.scene.add_icosphere(
                f"{WORLD}/overlay/frozen_{i}", radius=0.035, color=RED, visible=False
            )
            for i in range(num_legs)
        )
        with server.gui.add_folder("View"):
            follow = server.gui.add_checkbox("Follow robot", initial_value=follow_robot)
            server.gui.add_html(legend_html())
        self.handles = SceneHandles(frame, ground, com, com_line, frozen, follow)
        self._ground_at: FloatArray = np.zeros(3)
        self._trail: deque[FloatArray] = deque(maxlen=max(2, round(TRAIL_S * fps)))
        self._last_time_s = -np.inf
        self._world_shift: FloatArray = np.zeros(3)  # the WORLD frame's position [m]
        self._following = bool(follow_robot)  # the Follow checkbox at the last update
        # camera framing of new tabs; written by the render thread and, as
        # single dict operations, by viser's callbacks (which only set flags)
        # client id -> start of the framing window [s] (its first camera report); -1: done
        self._framed: dict[int, float] = {}
        self._frame_sent: dict[int, tuple[float, FloatArray]] = {}  # id -> (time, look_at)
        server.on_client_connect(self._on_connect)
        server.on_client_disconnect(self._on_disconnect)

    def _on_connect(self, client: viser.ClientHandle) -> None:
        cid = client.client_id
        self._framed.setdefault(cid, time.time())
        client.camera.on_update(lambda camera: self._on_camera(cid, camera))

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        self._framed.pop(client.client_id, None)
        self._frame_sent.pop(client.client_id, None)

    def _on_camera(self, cid: int, camera: viser.CameraHandle) -> None:
        """A tab reported its camera (only the browser's reports call this):
        framing is done once a report shows the camera where it was put."""
        sent = self._frame_sent.get(cid)
        if sent is None or self._framed.get(cid, -1.0) < 0:
            return  # nothing sent yet: this is the tab's own starting camera
        look_at = np.asarray(camera.look_at)
        eye = np.asarray(camera.position) - look_at
        if np.allclose(look_at, sent[1], atol=0.02) and np.allclose(
            eye, self._camera_offset, atol=0.02
        ):
            self._framed[cid] = -1.0

    def _frame_new_clients(self, look_at: FloatArray) -> None:
        """Point each new tab's camera at the robot, from ``camera_offset_m``
        (viser's default eye at (3, 3, 3) m shows a small robot far away).

        A tab reports its own camera once it has loaded, which can undo an
        earlier move, so the move is repeated every ``_FRAME_RETRY_S`` until
        the tab reports the camera where it was put, for at most
        ``_FRAME_GIVE_UP_S`` after the tab's first report (a camera the user
        moves before that may be moved back once).
        """
        now = time.time()
        for cid, client in self._server.get_clients().items():
            since = self._framed.get(cid)
            if since is None or since < 0:
                continue
            eye = _camera_eye(client)
            if eye is None:
                # the tab has not reported its camera yet (a loaded machine
                # can take seconds): the give-up window starts at its report
                self._framed[cid] = now
                continue
            if now - since > _FRAME_GIVE_UP_S:
                self._framed[cid] = -1.0
                continue
            sent = self._frame_sent.get(cid)
            if sent is not None and now - sent[0] < _FRAME_RETRY_S:
                continue  # the last move is on its way
            self._frame_sent[cid] = (now, look_at.copy())
            _place_camera(client, look_at, self._camera_offset)

    def _hide(self, name: str) -> None:
        entry = self._nodes.get(name)
        if entry is not None:
            handle, _ = entry
            handle.visible = False  # type: ignore[attr-defined]

    def _draw_polygon(self, name: str, hull_xy: FloatArray, color: tuple[int, int, int]) -> None:
        """Filled convex polygon on the ground; updated in place when possible."""
        if len(hull_xy) < 3:
            self._hide(name)
            return
        vertices = at_height(hull_xy, POLYGON_Z_M).astype(np.float32)
        entry = self._nodes.get(name)
        key = (*vertices.shape, *color)
        if entry is not None and entry[1] == key:
            handle: Any = entry[0]
            handle.vertices = vertices
            handle.visible = True
            return
        handle = self._server.scene.add_mesh_simple(
            name, vertices, fan_faces(len(vertices)).astype(np.uint32),
            color=color, opacity=0.6, side="double", cast_shadow=False, receive_shadow=False,
        )  # fmt: skip
        self._nodes[name] = (handle, key)

    def _draw_segments(
        self, name: str, segments: FloatArray, color: tuple[int, int, int], thickness: float
    ) -> None:
        """Line segments (K, 2, 3); updated in place when K is unchanged."""
        if len(segments) == 0:
            self._hide(name)
            return
        points = segments.astype(np.float32)
        entry = self._nodes.get(name)
        if entry is not None and entry[1] == points.shape:
            handle: Any = entry[0]
            handle.points = points
            handle.visible = True
            return
        handle = self._server.scene.add_line_segments(
            name, points, colors=color, thickness=thickness
        )
        self._nodes[name] = (handle, points.shape)

    def _draw_outline(
        self, name: str, polygon_in_body: FloatArray, position: FloatArray, wxyz: FloatArray,
        color: tuple[int, int, int],
    ) -> None:  # fmt: skip
        poly = np.asarray(polygon_in_body, dtype=np.float64)
        if poly.ndim != 2 or len(poly) < 2:
            self._hide(name)
            return
        world = at_height(body_to_world(poly, position, wxyz), OUTLINE_Z_M)
        self._draw_segments(name, outline_segments(world), color, 0.012)

    def update(self, snapshot: SimSnapshotLike) -> None:
        """Draw the snapshot (call inside ``server.atomic()``)."""
        state = snapshot.backend
        if state is None:
            return
        position = np.asarray(state.base_position_in_world, dtype=np.float64)
        wxyz = np.asarray(state.base_wxyz_in_world, dtype=np.float64)
        self.handles.robot_frame.position = position
        self.handles.robot_frame.wxyz = wxyz
        ground_at = grid_origin(position)
        if np.all(np.isfinite(ground_at)) and not np.array_equal(ground_at, self._ground_at):
            self.handles.ground.position = ground_at
            self._ground_at = ground_at
        self._pose_joints(np.asarray(state.joint_angles, dtype=np.float64).reshape(-1))

        feet = np.asarray(state.feet_in_world, dtype=np.float64)
        grounded = np.asarray(state.foot_contacts, dtype=bool)
        ctrl = snapshot.controller
        margin = float(ctrl.margin_m) if ctrl is not None else float("nan")
        self._draw_polygon(
            f"{WORLD}/overlay/support", ground_hull(feet[grounded]), support_color(margin)
        )
        com = np.asarray(state.com_in_world, dtype=np.float64)
        self.handles.com.position = (float(com[0]), float(com[1]), OUTLINE_Z_M)
        self.handles.com_line.position = (float(com[0]), float(com[1]), 0.0)

        if ctrl is not None:
            self._draw_outline(
                f"{WORLD}/overlay/next", ctrl.next_polygon_in_body, position, wxyz, NEXT_COLOR
            )
            self._draw_outline(
                f"{WORLD}/overlay/target", ctrl.target_region_in_body, position, wxyz, TARGET_COLOR
            )
            enabled = np.asarray(ctrl.enabled, dtype=bool)
            if ctrl.held:  # a CPG hold, not the search: no leg marked
                enabled = np.ones_like(enabled)
            for i, sphere in enumerate(self.handles.frozen_feet):
                frozen = i < len(enabled) and not enabled[i]
                if frozen:
                    sphere.position = feet[i]
                if sphere.visible != frozen:
                    sphere.visible = frozen
        restarted = state.time_s < self._last_time_s  # a reset or a mode switch
        self._update_trails(state.time_s, feet, restarted)
        follow = bool(self.handles.follow.value)
        if (follow or restarted) and np.all(np.isfinite(position[:2])):
            # (a reset shows the robot at the origin again)
            shift = np.array([-position[0], -position[1], 0.0])
            if not np.array_equal(shift, self._world_shift):
                self._world.position = shift
                self._world_shift = shift
        if restarted or (follow and not self._following):
            # tabs framed while not following may look elsewhere: back to the robot
            self._aim_cameras(np.zeros(3))
        self._following = follow
        shown = position + self._world_shift  # where the page shows the robot
        self._frame_new_clients(np.array([shown[0], shown[1], 0.0]))

    def _aim_cameras(self, look_at: FloatArray) -> None:
        """Point every tab's camera at ``look_at`` [m], keeping its eye offset."""
        for client in self._server.get_clients().values():
            eye = _camera_eye(client)
            if eye is not None:
                _place_camera(client, look_at, eye)

    def _pose_joints(self, angles: FloatArray) -> None:
        """Turn the URDF's joint frames to these robot-order angles [rad]."""
        if self._joints is None:  # unexpected ViserUrdf internals: the slow path
            self.urdf.update_cfg(angles[self.perm])
            return
        frames, index, origin_wxyz, axes = self._joints
        q = angles[index]
        changed = (
            np.ones(len(q), dtype=bool)
            if self._shown_angles is None
            else np.abs(q - self._shown_angles) > JOINT_TOL_RAD
        )
        if not changed.any():
            return
        wxyz = joint_rotations_wxyz(origin_wxyz, axes, q)
        for k in np.flatnonzero(changed):
            frames[k].wxyz = wxyz[k]
        shown = q.copy() if self._shown_angles is None else self._shown_angles.copy()
        shown[changed] = q[changed]
        self._shown_angles = shown

    def _update_trails(self, time_s: float, feet: FloatArray, restarted: bool) -> None:
        """Add the feet at ``time_s`` [s] to the trail (emptied after a restart)."""
        if restarted:
            self._trail.clear()
        if time_s != self._last_time_s:
            self._trail.append(feet.copy())
            self._last_time_s = time_s
        points, colors = trail_cloud(np.asarray(self._trail))
        self._draw_points(f"{WORLD}/overlay/trails", points, colors)

    def _draw_points(
        self, name: str, points: NDArray[np.float32], colors: NDArray[np.uint8]
    ) -> None:
        """A point cloud of dots; updated in place when the count is unchanged."""
        if len(points) == 0:
            self._hide(name)
            return
        entry = self._nodes.get(name)
        if entry is not None and entry[1] == points.shape:
            handle: Any = entry[0]
            handle.points = points  # the colours depend on the shape only
            handle.visible = True
            return
        handle = self._server.scene.add_point_cloud(
            name, points, colors, point_size=TRAIL_DOT_M, point_shape="circle",
            precision="float32", point_shading="flat",
        )  # fmt: skip
        self._nodes[name] = (handle, points.shape)


def _place_camera(client: viser.ClientHandle, look_at: FloatArray, eye: FloatArray) -> None:
    """Point a tab's camera at ``look_at`` from ``look_at + eye`` [m]."""
    with warnings.catch_warnings():
        # a client that disconnects meanwhile: viser warns, nothing is lost
        warnings.simplefilter("ignore", UserWarning)
        with client.atomic():
            client.camera.position = look_at + eye  # (moves look_at along)
            client.camera.look_at = look_at


def _camera_eye(client: viser.ClientHandle) -> FloatArray | None:
    """Eye minus target of a tab's camera [m], or None before it reported one."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # it may be gone already
            return np.asarray(client.camera.position) - np.asarray(client.camera.look_at)
    except AssertionError:  # viser asserts the camera state exists
        return None


def _revolute_frames(
    urdf: ViserUrdf, robot_joint_names: Sequence[str]
) -> tuple[list[viser.SceneNodeHandle], IntArray, FloatArray, FloatArray] | None:
    """ViserUrdf's frames of the robot's revolute joints, with their origins.

    ``ViserUrdf.update_cfg`` asks trimesh for every link transform (~60 ms a
    frame on a busy machine); turning only the revolute frames is ~100 times
    cheaper. Returns None when ViserUrdf's internals are not as expected.
    """
    frames = getattr(urdf, "_joint_frames", None)
    joints = getattr(urdf, "_joint_map_values", None)
    if not frames or not joints or len(frames) != len(joints):
        return None
    where = {name: i for i, name in enumerate(robot_joint_names)}
    picked, index, origins, axes = [], [], [], []
    for frame, joint in zip(frames, joints, strict=True):
        if joint.type not in ("revolute", "continuous") or joint.name not in where:
            continue
        if joint.mimic is not None:
            return None
        origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=np.float64)
        picked.append(frame)
        index.append(where[joint.name])
        origins.append(vtf.SO3.from_matrix(origin[:3, :3]).wxyz)
        axes.append(np.asarray(joint.axis, dtype=np.float64))
    return picked, np.array(index, dtype=np.int64), np.array(origins), np.array(axes)
