"""Pure geometry and styling of the 3D scene: frames, polygons, trails, colours.

Small functions of arrays (no viser handles), used by
:class:`gaitstudio.web_panels.scene.Scene` and tested on their own. Points
are (N, 3) [m] in the world frame unless a name says otherwise;
quaternions are (w, x, y, z).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import trimesh
import viser.transforms as vtf
from numpy.typing import NDArray
from shapely import MultiPoint

from gaitstudio.errors import RobotError
from gaitstudio.web_panels import FloatArray

IntArray = NDArray[np.int64]

#: Heights above the ground of the ground drawings [m] (avoid z-fighting).
POLYGON_Z_M: float = 0.01
OUTLINE_Z_M: float = 0.013
#: Margin from which the support polygon is green [m].
SAFE_MARGIN_M: float = 0.02
#: Length of the foot trails [s].
TRAIL_S: float = 1.0

#: Colours (RGB): support polygon safe / not safe (and frozen feet), the next
#: keyframe's polygon, the body's target region, the newest trail dots.
GREEN = (60, 190, 90)
RED = (220, 50, 50)
NEXT_COLOR = (40, 90, 230)
TARGET_COLOR = (240, 160, 20)
TRAIL_COLOR = (90, 90, 90)
COM_COLOR = (20, 20, 20)  #: the COM dot and its plumb line
#: Colour the oldest trail dots fade towards.
TRAIL_FADE_TO = (225, 225, 225)
#: Diameter of a trail dot [m].
TRAIL_DOT_M: float = 0.009
#: The ground grid (:func:`ground_grid`): half its width, its cells and
#: darker sections [m], where its fade to the background starts [m] (a
#: line's middle, at its offset from the centre, is that far away).
GRID_HALF_M: float = 5.0
GRID_CELL_M: float = 0.25
GRID_SECTION_M: float = 1.0
GRID_FADE_FROM_M: float = 0.5
#: Each grid line is cut in this many segments (one vertex at the centre).
GRID_PIECES: int = 2
GRID_CELL_COLOR = (180, 180, 180)
GRID_SECTION_COLOR = (110, 110, 110)
#: Width of the grid's lines on the screen [px] (1 px lines break into dots
#: where the page draws below its full resolution, as viser does when slow).
GRID_LINE_PX: float = 1.5
GRID_BACKGROUND = (255, 255, 255)


#: Roughness of the robot's matte surfaces (0 mirror .. 1 chalk).
MATTE_ROUGHNESS: float = 0.7


def matte(meshes: Iterable[trimesh.Trimesh]) -> int:
    """Give single-coloured meshes a matte, non-metallic material (in place);
    the number changed.

    A URDF colour reaches trimesh as :class:`trimesh.visual.ColorVisuals`,
    which its glTF export writes without a material, and a glTF primitive
    without one is fully metallic: it shows nothing but the reflected
    environment map (black without one). Meshes with textures or with more
    than one colour are left as they are."""
    changed = 0
    for mesh in meshes:
        visual = mesh.visual
        if not isinstance(visual, trimesh.visual.ColorVisuals):
            continue
        colors = visual.face_colors
        if len(colors) and not (colors == colors[0]).all():
            continue
        material = trimesh.visual.material.PBRMaterial(
            baseColorFactor=visual.main_color,
            metallicFactor=0.0,
            roughnessFactor=MATTE_ROUGHNESS,
        )
        mesh.visual = trimesh.visual.TextureVisuals(material=material)
        changed += 1
    return changed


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


def at_height(points: FloatArray, height_m: float) -> FloatArray:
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
    history: FloatArray, color: tuple[int, int, int] = TRAIL_COLOR
) -> tuple[NDArray[np.float32], NDArray[np.uint8]]:
    """Foot trails from samples (F, N, 3) [m, oldest first] as a point cloud:
    points (F * N, 3) and RGB colours (F * N, 3), the oldest sample nearest
    :data:`TRAIL_FADE_TO` and the newest exactly ``color``."""
    hist = np.asarray(history, dtype=np.float64)
    if hist.size == 0:  # no samples yet (an empty deque reads as shape (0,))
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8)
    if hist.ndim != 3 or hist.shape[2] != 3:
        raise ValueError(f"trail history: expected shape (F, N, 3), got {hist.shape}")
    samples, legs = hist.shape[:2]
    age = np.linspace(1.0, 0.0, samples) if samples > 1 else np.zeros(1)  # 1 = oldest
    rgb = (1.0 - age)[:, None] * np.asarray(color, float) + age[:, None] * np.asarray(
        TRAIL_FADE_TO, float
    )
    colors = np.repeat(np.rint(rgb).astype(np.uint8), legs, axis=0)
    return hist.reshape(-1, 3).astype(np.float32), colors


def ground_grid(
    half_m: float = GRID_HALF_M,
    cell_m: float = GRID_CELL_M,
    section_m: float = GRID_SECTION_M,
    fade_from_m: float = GRID_FADE_FROM_M,
    pieces: int = GRID_PIECES,
) -> tuple[NDArray[np.float32], NDArray[np.uint8]]:
    """A square ground grid centred on the origin, as line segments.

    Lines every ``cell_m`` [m] (every ``section_m`` darker) across
    [-half_m, half_m]^2 at z = 0, each cut into ``pieces`` equal segments;
    ``half_m`` and ``section_m`` must be whole multiples of ``cell_m``. Each
    vertex fades to :data:`GRID_BACKGROUND` with its distance from the
    grid's centre, from ``fade_from_m`` [m] (none) to ``half_m`` (all), so
    the square's edge is not seen; the colour runs linearly between
    vertices. The lines on the edge itself would be all background and are
    left out. Returns segments (K, 2, 3) and per-vertex RGB colours (K, 2, 3).

    Why lines, and so few pieces: without a GPU, viser's infinite grid shader
    was ~60 ms of a ~180 ms frame, and each line segment costs ~0.1 ms of a
    frame (82 long lines ~+25 ms; cut into 1640 pieces, ~+180 ms).
    """
    if not 0 < cell_m <= section_m <= half_m or not 0 <= fade_from_m < half_m or pieces < 1:
        raise ValueError(
            "ground grid: need 0 < cell <= section <= half, 0 <= fade_from < half and "
            f"pieces >= 1, got cell {cell_m}, section {section_m}, half {half_m}, "
            f"fade_from {fade_from_m}, pieces {pieces}"
        )
    steps, per_section = round(half_m / cell_m), round(section_m / cell_m)
    if not (math.isclose(steps * cell_m, half_m) and math.isclose(per_section * cell_m, section_m)):
        raise ValueError(
            f"ground grid: half ({half_m}) and section ({section_m}) must be whole "
            f"multiples of the cell ({cell_m})"
        )
    index = np.arange(-steps + 1, steps)  # the lines inside the square
    ticks = index * cell_m  # their offsets [m]
    section = (index % per_section) == 0
    cuts = np.linspace(-half_m, half_m, pieces + 1)  # along each line [m]
    offset, start = np.meshgrid(ticks, cuts[:-1], indexing="ij")  # (L, P)
    end = np.broadcast_to(cuts[1:], offset.shape)
    along_y = np.stack([np.stack([offset, start], -1), np.stack([offset, end], -1)], axis=2)
    xy = np.concatenate([along_y.reshape(-1, 2, 2), along_y[..., ::-1].reshape(-1, 2, 2)])
    dark = np.tile(np.repeat(section, pieces), 2)
    base = np.where(dark[:, None, None], GRID_SECTION_COLOR, GRID_CELL_COLOR).astype(float)
    distance = np.hypot(xy[..., 0], xy[..., 1])
    fade = np.clip((distance - fade_from_m) / (half_m - fade_from_m), 0.0, 1.0)[..., None]
    rgb = (1.0 - fade) * base + fade * np.asarray(GRID_BACKGROUND, float)
    segments = np.concatenate([xy, np.zeros((*xy.shape[:2], 1))], axis=-1)
    return segments.astype(np.float32), np.rint(rgb).astype(np.uint8)


def grid_origin(base_xy: FloatArray, section_m: float = GRID_SECTION_M) -> FloatArray:
    """Where the ground grid is centred for a base at ``base_xy`` [m]: the
    nearest multiple of ``section_m`` in x and y. Moved by whole sections,
    the lines stay where they were (only the faint fade and the far edge
    move), so the grid follows the robot as a fixed floor would look."""
    xy = np.asarray(base_xy, dtype=np.float64)[:2]
    return np.array([*(np.round(xy / section_m) * section_m), 0.0])


def support_color(margin_m: float) -> tuple[int, int, int]:
    """Green when the margin is at least SAFE_MARGIN_M [m], else red."""
    return GREEN if np.isfinite(margin_m) and margin_m >= SAFE_MARGIN_M else RED


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def _swatch(rgb: tuple[int, int, int]) -> str:
    """A small square of colour ``rgb`` (HTML)."""
    return (
        '<span style="display:inline-block;width:0.75em;height:0.75em;'
        f'background:{_hex(rgb)};border-radius:2px;margin-right:0.35em"></span>'
    )


def legend_html() -> str:
    """What the 3D view's overlays mean, each after a swatch of its colour."""
    lines = (
        (GREEN, "fill: the support polygon of the grounded feet"),
        (
            RED,
            f"fill: the same, the centre of mass less than {100 * SAFE_MARGIN_M:g} cm inside it",
        ),
        (NEXT_COLOR, "outline: the predicted polygon at the next keyframe"),
        (TARGET_COLOR, "outline: the region the body moves toward"),
        (COM_COLOR, "dot and upright line: the centre of mass, on the ground"),
        (RED, "ball on a foot: a leg the search froze"),
        (TRAIL_COLOR, "dots: the feet's last second (fading)"),
    )
    items = "".join(f"<li>{_swatch(rgb)}{text}</li>" for rgb, text in lines)
    return (
        '<ul style="margin:0 0 0.4em 0;padding-left:0.9em;list-style:none;'
        f'font-size:0.8em;line-height:1.45">{items}</ul>'
    )


__all__ = [
    "COM_COLOR",
    "GREEN",
    "GRID_BACKGROUND",
    "GRID_CELL_COLOR",
    "GRID_CELL_M",
    "GRID_FADE_FROM_M",
    "GRID_HALF_M",
    "GRID_LINE_PX",
    "GRID_PIECES",
    "GRID_SECTION_COLOR",
    "GRID_SECTION_M",
    "NEXT_COLOR",
    "OUTLINE_Z_M",
    "POLYGON_Z_M",
    "RED",
    "SAFE_MARGIN_M",
    "TARGET_COLOR",
    "TRAIL_COLOR",
    "TRAIL_DOT_M",
    "TRAIL_S",
    "at_height",
    "body_to_world",
    "fan_faces",
    "grid_origin",
    "ground_grid",
    "ground_hull",
    "joint_permutation",
    "joint_rotations_wxyz",
    "legend_html",
    "outline_segments",
    "quat_multiply",
    "support_color",
    "trail_cloud",
]
