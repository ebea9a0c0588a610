"""Drawing into a meshcat visualizer: the two arms from their URDF visuals, the points and arrows of each pose.

meshcat is imported only inside the functions that need them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ._meshes import arrow_mesh, hex_color, merge_meshes, residual_colors, select_copies, sphere_mesh, translation
from ._scene_arms import intrinsic, local_bounds, meshcat_object

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]

POINTS_PATH = "measured points"  # every pose's points, small and grey
FLOOR_PATH = "floor"  # the grid under the robot
POSES_PATH = "poses"  # one node per pose: its points and error arrows, shown at that pose only
GHOST_RGB = (0.2, 0.45, 1.0)
GHOST_OPACITY = 0.45
GHOST_SHRINK = 0.98  # 2 % thinner than the URDF: hidden inside the corrected arm where the two coincide
ARM_RGB = (1.0, 0.4, 0.0)  # the corrected arm: orange
RIGID_RGB = (0.6, 0.1, 0.8)  # the rigid URDF beside the full model: a translucent purple shell
BEFORE_RGB = (0.1, 0.25, 0.9)
CLOUD_RGB = (0.35, 0.35, 0.35)
CAMERA_FOV_DEG = 50.0
VIEW_DIRECTION = np.array([0.6, -1.0, 0.4])  # from the scene's middle towards the camera, base axes


def meshcat_geometry() -> Any:
    """``meshcat.geometry``, or an ImportError that says how to install meshcat."""
    try:
        import meshcat.geometry
    except ImportError as err:  # a dependency of mdhcal; say how to get it back
        raise ImportError("mdhcal.report.scene needs meshcat: pip install 'meshcat>=0.3.2,<0.4'") from err
    return meshcat.geometry


def draw_arm(
    vis: meshcat.Visualizer,
    visuals: Any,
    placements: Array,
    start: int,
    ghost: bool,
    drawn: Any = None,
    rgb: tuple[float, float, float] = GHOST_RGB,
) -> Array:
    """Draw an arm's visuals at pose ``start``, one node per visual (``<index> <link>``).

    Args:
        vis: Where to draw, e.g. ``vis["corrected"]``.
        visuals: The visual records, (V,).
        placements: Their placements at every pose (P, V, 4, 4) [m].
        start: The pose drawn first (0-based).
        ghost: Draw a translucent ghost, slightly shrunk, so that the opaque orange arm
            hides it where the two coincide; else the opaque orange arm.
        drawn: Which visuals to draw, shape (V,) of bool; default all.
        rgb: The ghost's colour (the nominal arm's blue; :data:`RIGID_RGB` for the rigid URDF).

    Returns:
        The node matrices (placement @ intrinsic) at every pose, shape (P, V, 4, 4).
    """
    g = meshcat_geometry()

    if ghost:
        material = g.MeshPhongMaterial(color=hex_color(rgb), opacity=GHOST_OPACITY, transparent=True, depthWrite=False)
    else:
        material = g.MeshPhongMaterial(color=hex_color(ARM_RGB))
    inner = np.array([_scaled(v, GHOST_SHRINK) if ghost else intrinsic(v) for v in visuals]).reshape(-1, 4, 4)
    matrices = placements @ inner[None]
    for k, visual in enumerate(visuals):
        if drawn is None or drawn[k]:
            node = vis[node_name(k, visual)]
            node.set_object(meshcat_object(visual, material))
            node.set_transform(matrices[start, k])
    return matrices


def node_name(index: int, visual: Any) -> str:
    """The scene-tree name of a visual: its index and link (visual names need not be unique)."""
    return f"{index:03d} {visual.link}"


def draw_points(
    vis: meshcat.Visualizer,
    point_pose: npt.NDArray[np.int64],
    n_poses: int,
    points: Array,
    before: Array | None,
    after: Array | None,
    scale: float,
    size: float,
    start: int,
) -> tuple[float, list[str]]:
    """Every measured point small and grey, and per pose its points and error arrows (shown at that pose only).

    Each pose is one mesh (one meshcat object, which keeps the file small and quick to write): its
    spheres (117 vertices each), then its arrows before (32 vertices each), then its arrows after.

    Returns:
        The residual drawn red [m] (0 if none) and the node of each pose, under ``vis``.
    """
    colors, vmax = np.tile([0.15, 0.15, 0.15], (len(points), 1)), 0.0
    if after is not None:
        norms = np.linalg.norm(points - after, axis=1)
        vmax = float(norms.max(initial=0.0)) or 1e-6
        colors = residual_colors(norms, vmax)
    vis[POINTS_PATH].set_object(_mesh(*sphere_mesh(points, 0.003 * size, np.tile(CLOUD_RGB, (len(points), 1)))))
    meshes = [sphere_mesh(points, 0.008 * size, colors)]  # every point's, then picked per pose
    for predicted, tint in zip((before, after), (np.tile(BEFORE_RGB, (len(points), 1)), colors), strict=True):
        if predicted is not None:
            meshes.append(arrow_mesh(predicted, predicted + scale * (points - predicted), 0.0025 * size, tint))
    paths = []
    for k in range(n_poses):
        node, mine = vis[POSES_PATH][f"{k:04d}"], point_pose == k
        paths.append(f"{POSES_PATH}/{k:04d}")
        if not mine.any():
            continue
        node.set_object(_mesh(*merge_meshes([select_copies(m, len(points), mine) for m in meshes])))
        node.set_property("visible", k == start)
    return vmax, paths


def draw_floor(vis: meshcat.Visualizer, content: Array, floor: float) -> None:
    """A grid at height ``floor`` [m] under the content (K, 3) [m], a quarter wider on each side; round cells.

    Drawn instead of meshcat's 20 m grid, whose lines run behind a near camera (and vanish in software
    rendering).
    """
    g = meshcat_geometry()

    low, high = content[:, :2].min(axis=0), content[:, :2].max(axis=0)
    width = max(float(max(high - low)) * 1.5, 0.5)  # [m]
    step = next((s for s in (0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 5.0) if width / s <= 24), 10.0)
    low = np.floor((low - 0.25 * (high - low).max()) / step) * step
    high = np.ceil((high + 0.25 * (high - low).max()) / step) * step
    xs, ys = np.arange(low[0], high[0] + step / 2, step), np.arange(low[1], high[1] + step / 2, step)
    starts = [[x, ys[0], floor] for x in xs] + [[xs[0], y, floor] for y in ys]
    ends = [[x, ys[-1], floor] for x in xs] + [[xs[-1], y, floor] for y in ys]
    segments = np.stack([starts, ends], axis=1).reshape(-1, 3)  # (2 L, 3): start, end, start, end, ...
    vis[FLOOR_PATH].set_object(
        g.LineSegments(g.PointsGeometry(segments.T.astype(np.float32)), g.LineBasicMaterial(color=0x8A8F99))
    )


def style_view(vis: meshcat.Visualizer, content: Array) -> dict[str, Any]:
    """Light background, the content's middle on the orbit centre, meshcat's own grid hidden.

    Args:
        vis: The visualizer, at its root.
        content: Points to frame [m], shape (K, 3), base frame.

    Returns:
        The camera data of the overlay's script: the content's outermost points around the
        orbit centre (``corners``), the view's unit vectors ``back``, ``right``, ``up``,
        ``fov`` [deg] and ``margin``.
    """
    vis["/Background"].set_property("top_color", [0.98, 0.98, 1.0])
    vis["/Background"].set_property("bottom_color", [0.78, 0.82, 0.88])
    low, high = content.min(axis=0), content.max(axis=0)
    center = 0.5 * (low + high)
    for path in ("/meshcat", "/Axes"):
        vis[path].set_transform(translation(-center))
    vis["/Grid"].set_property("visible", False)  # draw_floor draws the grid
    vis["/Cameras/default"].set_transform(np.eye(4))
    back = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)  # camera z; it looks along -back
    up = np.array([0.0, 0.0, 1.0]) - back[2] * back
    up /= np.linalg.norm(up)
    corners = _outermost(content) - center
    return {
        "corners": np.round(corners, 4).tolist(),
        "back": back.tolist(),
        "right": np.cross(up, back).tolist(),
        "up": up.tolist(),
        "fov": CAMERA_FOV_DEG,
        "margin": 1.25,
    }


def _outermost(points: Array, n: int = 64) -> Array:
    """The points farthest along n directions spread over the sphere (at most n of them), shape (<= n, 3)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = np.pi * (1.0 + 5.0**0.5) * k  # a Fibonacci sphere
    directions = np.column_stack([np.sqrt(1.0 - z**2) * np.cos(phi), np.sqrt(1.0 - z**2) * np.sin(phi), z])
    return points[np.unique(np.argmax(points @ directions.T, axis=0))]


def _scaled(visual: Any, factor: float) -> Array:
    """The visual's intrinsic transform, scaled by ``factor`` about the middle of its bounds (4, 4)."""
    bounds = local_bounds(visual)
    middle = 0.5 * (bounds[0] + bounds[1])
    scaling = np.diag([factor, factor, factor, 1.0])
    return translation(middle) @ scaling @ translation(-middle) @ intrinsic(visual)


def _mesh(vertices: Array, faces: npt.NDArray[np.int64], colors: Array) -> Any:
    g = meshcat_geometry()

    return g.Mesh(g.TriangularMeshGeometry(vertices, faces, colors), g.MeshPhongMaterial(vertexColors=True))
