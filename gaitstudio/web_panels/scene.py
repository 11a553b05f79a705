"""The 3D scene: the robot (URDF), ground, support polygon, COM, trails.

Drawn from a :class:`~gaitstudio.web_panels.SimSnapshotLike` at ~30 Hz:

- the URDF under the frame ``/robot``, posed from the backend's base pose,
  with the joint angles mapped to the URDF's actuated joints by name;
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

Geometry helpers are small pure functions; :class:`Scene` only draws.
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
from shapely import MultiPoint
from viser.extras import ViserUrdf

from gaitstudio.errors import RobotError
from gaitstudio.web_panels import FloatArray, SimSnapshotLike

IntArray = NDArray[np.int64]

#: Heights above the ground of the ground drawings [m] (avoid z-fighting).
POLYGON_Z_M: float = 0.01
OUTLINE_Z_M: float = 0.013
#: Margin from which the support polygon is green [m].
SAFE_MARGIN_M: float = 0.02
#: A joint frame is turned when its angle moved more than this [rad].
JOINT_TOL_RAD: float = 1e-3
#: A new tab's camera is moved onto the robot again after this [s] until the
#: tab reports it there, for at most _FRAME_GIVE_UP_S [s].
_FRAME_RETRY_S = 0.5
_FRAME_GIVE_UP_S = 5.0
#: The cameras follow the robot in steps of at least this [m].
FOLLOW_STEP_M: float = 0.01
#: Length of the foot trails [s].
TRAIL_S: float = 1.0

_GREEN = (60, 190, 90)
_RED = (220, 50, 50)
_NEXT_COLOR = (40, 90, 230)
_TARGET_COLOR = (240, 160, 20)
_TRAIL_COLOR = (90, 90, 90)
#: Colour the oldest trail dots fade towards.
_TRAIL_FADE_TO = (225, 225, 225)
#: Diameter of a trail dot [m].
TRAIL_DOT_M: float = 0.009


# -- pure geometry -----------------------------------------------------------
def joint_permutation(
    robot_joint_names: Sequence[str], urdf_joint_names: Sequence[str]
) -> IntArray:
    """Index of each URDF actuated joint in the robot's leg-major joint order.

    ``cfg = joint_angles.reshape(-1)[perm]`` then orders the robot's angles
    as the URDF wants them. Raises RobotError if a URDF joint is unknown.
    """
    where = {name: i for i, name in enumerate(robot_joint_names)}
    missing = [name for name in urdf_joint_names if name not in where]
    if missing:
        raise RobotError(f"URDF joints not in the robot description: {', '.join(missing)}")
    return np.array([where[name] for name in urdf_joint_names], dtype=np.int64)


def quat_multiply(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product a * b of quaternions (..., 4) in w, x, y, z order."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def joint_rotations_wxyz(
    origin_wxyz: FloatArray, axes: FloatArray, angles_rad: FloatArray
) -> FloatArray:
    """Child-frame orientations (J, 4) of revolute joints in their parent frame.

    A URDF revolute joint rotates its child by ``angle`` [rad] about ``axis``
    (expressed in the joint frame) after the joint origin's rotation:
    ``R = R_origin @ R_axis(angle)``. The child origin does not move.
    """
    axes = np.asarray(axes, dtype=np.float64)
    axes = axes / np.linalg.norm(axes, axis=-1, keepdims=True)
    half = 0.5 * np.asarray(angles_rad, dtype=np.float64)[..., None]
    turn = np.concatenate([np.cos(half), np.sin(half) * axes], axis=-1)
    return quat_multiply(origin_wxyz, turn)


def body_to_world(points_in_body: FloatArray, position: FloatArray, wxyz: FloatArray) -> FloatArray:
    """Transform body-frame points (K, 2) or (K, 3) [m] to the world (K, 3) [m].

    (K, 2) points get z = 0 in the body frame.
    """
    pts = np.asarray(points_in_body, dtype=np.float64).reshape(-1, np.shape(points_in_body)[-1])
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    rotation = vtf.SO3(np.asarray(wxyz, dtype=np.float64)).as_matrix()
    return pts @ rotation.T + np.asarray(position, dtype=np.float64)


def on_ground(points: FloatArray, height_m: float) -> FloatArray:
    """The points (K, >=2) projected onto the plane z = height_m: (K, 3) [m]."""
    pts = np.asarray(points, dtype=np.float64)
    return np.column_stack([pts[:, 0], pts[:, 1], np.full(len(pts), height_m)])


def ground_hull(points_xy: FloatArray) -> FloatArray:
    """Convex hull (H, 2) [m] of ground points; empty (0, 2) if degenerate."""
    pts = np.asarray(points_xy, dtype=np.float64)[:, :2]
    if len(pts) < 3:
        return np.zeros((0, 2))
    hull = MultiPoint(pts).convex_hull
    if hull.geom_type != "Polygon" or hull.area <= 1e-9:
        return np.zeros((0, 2))
    return np.asarray(hull.exterior.coords, dtype=np.float64)[:-1]


def fan_faces(num_vertices: int) -> IntArray:
    """Triangle fan (H - 2, 3) over a convex polygon's vertices."""
    k = np.arange(1, max(num_vertices - 1, 1), dtype=np.int64)
    return np.column_stack([np.zeros_like(k), k, k + 1])[: max(num_vertices - 2, 0)]


def outline_segments(points: FloatArray) -> FloatArray:
    """Closed outline of a polygon (K, 3) as line segments (K, 2, 3)."""
    pts = np.asarray(points, dtype=np.float64)
    return np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)


def trail_cloud(
    history: FloatArray, color: tuple[int, int, int] = _TRAIL_COLOR
) -> tuple[NDArray[np.float32], NDArray[np.uint8]]:
    """Foot trails from samples (F, N, 3) [m, oldest first] as a point cloud:
    points (F * N, 3) and RGB colours (F * N, 3), the oldest sample nearest
    :data:`_TRAIL_FADE_TO` and the newest exactly ``color``."""
    hist = np.asarray(history, dtype=np.float64)
    if hist.size == 0:  # no samples yet (an empty deque reads as shape (0,))
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8)
    if hist.ndim != 3 or hist.shape[2] != 3:
        raise ValueError(f"trail history: expected shape (F, N, 3), got {hist.shape}")
    samples, legs = hist.shape[:2]
    age = np.linspace(1.0, 0.0, samples) if samples > 1 else np.zeros(1)  # 1 = oldest
    rgb = (1.0 - age)[:, None] * np.asarray(color, float) + age[:, None] * np.asarray(
        _TRAIL_FADE_TO, float
    )
    colors = np.repeat(np.rint(rgb).astype(np.uint8), legs, axis=0)
    return hist.reshape(-1, 3).astype(np.float32), colors


def support_color(margin_m: float) -> tuple[int, int, int]:
    """Green when the margin is at least SAFE_MARGIN_M [m], else red."""
    return _GREEN if np.isfinite(margin_m) and margin_m >= SAFE_MARGIN_M else _RED


# -- drawing ----------------------------------------------------------------
@dataclass(frozen=True)
class SceneHandles:
    """Scene nodes that are updated in place (others are re-added by name)."""

    robot_frame: viser.FrameHandle
    com: viser.IcosphereHandle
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
        # which competes with the editor's plots for the browser's CPU
        server.scene.configure_default_lights(enabled=True, cast_shadow=False)
        urdf = yourdfpy.URDF.load(str(urdf_path), load_meshes=True, build_scene_graph=True)
        server.scene.add_grid(
            "/ground", width=8.0, height=8.0, cell_size=0.25, section_size=1.0, infinite_grid=True
        )
        frame = server.scene.add_frame(
            "/robot", show_axes=False, position=(0.0, 0.0, base_height_m)
        )
        self.urdf = ViserUrdf(server, urdf, root_node_name="/robot")
        self.perm = joint_permutation(robot_joint_names, self.urdf.get_actuated_joint_names())
        self.urdf.update_cfg(np.zeros(len(self.perm)))  # fixed joints and origins, once
        self._joints = _revolute_frames(self.urdf, robot_joint_names)
        self._nodes: dict[str, tuple[object, tuple[int, ...]]] = {}
        self._shown_angles: FloatArray | None = None
        com = server.scene.add_icosphere("/overlay/com", radius=0.03, color=(20, 20, 20))
        frozen = tuple(
            server.scene.add_icosphere(
                f"/overlay/frozen_{i}", radius=0.035, color=_RED, visible=False
            )
            for i in range(num_legs)
        )
        with server.gui.add_folder("View"):
            follow = server.gui.add_checkbox("Follow robot", initial_value=follow_robot)
        self.handles = SceneHandles(frame, com, frozen, follow)
        self._trail: deque[FloatArray] = deque(maxlen=max(2, round(TRAIL_S * fps)))
        self._last_time_s = -np.inf
        self._last_look_at: FloatArray | None = None
        # camera framing of new tabs; written by the render thread and, as
        # single dict operations, by viser's callbacks (which only set flags)
        self._framed: dict[int, float] = {}  # client id -> connect time [s]; -1: done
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
        ``_FRAME_GIVE_UP_S`` (a camera the user moves before that may be
        moved back once).
        """
        now = time.time()
        for cid, client in self._server.get_clients().items():
            since = self._framed.get(cid)
            if since is None or since < 0:
                continue
            if now - since > _FRAME_GIVE_UP_S:
                self._framed[cid] = -1.0
                continue
            eye = _camera_eye(client)
            if eye is None:
                continue  # the tab has not reported its camera yet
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
        vertices = on_ground(hull_xy, POLYGON_Z_M).astype(np.float32)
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
        world = on_ground(body_to_world(poly, position, wxyz), OUTLINE_Z_M)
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
        self._pose_joints(np.asarray(state.joint_angles, dtype=np.float64).reshape(-1))

        feet = np.asarray(state.feet_in_world, dtype=np.float64)
        grounded = np.asarray(state.foot_contacts, dtype=bool)
        ctrl = snapshot.controller
        margin = float(ctrl.margin_m) if ctrl is not None else float("nan")
        self._draw_polygon("/overlay/support", ground_hull(feet[grounded]), support_color(margin))
        com = np.asarray(state.com_in_world, dtype=np.float64)
        self.handles.com.position = (float(com[0]), float(com[1]), OUTLINE_Z_M)

        if ctrl is not None:
            self._draw_outline(
                "/overlay/next", ctrl.next_polygon_in_body, position, wxyz, _NEXT_COLOR
            )
            self._draw_outline(
                "/overlay/target", ctrl.target_region_in_body, position, wxyz, _TARGET_COLOR
            )
            enabled = np.asarray(ctrl.enabled, dtype=bool)
            for i, sphere in enumerate(self.handles.frozen_feet):
                frozen = i < len(enabled) and not enabled[i]
                if frozen:
                    sphere.position = feet[i]
                if sphere.visible != frozen:
                    sphere.visible = frozen
        self._update_trails(state.time_s, feet)
        self._frame_new_clients(np.array([position[0], position[1], 0.0]))
        if self.handles.follow.value:
            self._follow(position)
        else:
            self._last_look_at = None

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

    def _update_trails(self, time_s: float, feet: FloatArray) -> None:
        if time_s < self._last_time_s:
            self._trail.clear()
        if time_s != self._last_time_s:
            self._trail.append(feet.copy())
            self._last_time_s = time_s
        points, colors = trail_cloud(np.asarray(self._trail))
        self._draw_points("/overlay/trails", points, colors)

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

    def _follow(self, base_position: FloatArray) -> None:
        """Move every client's camera target (and eye) with the robot, keeping
        the eye where the user orbited it relative to the target."""
        look_at = np.array([base_position[0], base_position[1], 0.0])
        previous = self._last_look_at
        if previous is not None and float(np.linalg.norm(look_at - previous)) < FOLLOW_STEP_M:
            return
        self._last_look_at = look_at
        if previous is None:
            return  # the first pose: keep the initial camera the app chose
        for client in self._server.get_clients().values():
            eye = _camera_eye(client)
            if eye is not None:
                _place_camera(client, look_at, eye)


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
