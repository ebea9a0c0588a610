"""Drawing into a meshcat visualizer: the arms from their URDF visuals, points and error arrows, view, legend.

meshcat and matplotlib are imported only inside the functions that need them.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from ..model.urdf import table_to_urdf
from ..units import DEG, MM_PER_M
from ._meshes import RESIDUAL_STOPS, arrow_mesh, box_around, hex_color, residual_colors, sphere_mesh, translation

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]
Faces = npt.NDArray[np.int64]

POINTS_PATH = "measured points"
LEGEND_PATH = "/Cameras/default/rotated/<object>/legend"

GHOST_RGB = (0.45, 0.55, 0.8)
GHOST_OPACITY = 0.3
GHOST_INFLATE = 1.04  # 4 % fatter than the URDF: a rim around the calibrated arm even where the two coincide
BEFORE_RGB = (0.1, 0.25, 0.9)
_CAMERA_FOV_DEG = 50.0
_VIEW_DIRECTION = np.array([0.6, -1.0, 0.4])  # from the scene's middle towards the camera, base axes


def meshcat_geometry() -> Any:
    """``meshcat.geometry``, or an ImportError that says how to install meshcat."""
    try:
        import meshcat.geometry
    except ImportError as err:  # a dependency of mdhcal; say how to get it back
        raise ImportError("mdhcal.report.scene needs meshcat: pip install 'meshcat>=0.3.2,<0.4'") from err
    return meshcat.geometry


def error_paths(scale: float) -> tuple[str, str]:
    """Scene-tree names of the error arrows before and after calibration; they carry the scale."""
    return f"errors before (x{scale:g})", f"errors after (x{scale:g})"


def draw_robot(
    vis: meshcat.Visualizer,
    robot: MdhRobot,
    q: npt.ArrayLike,
    *,
    material: Any = None,
    inflate: float = 1.0,
    over_translucent: bool = False,
) -> Array:
    """Draw an arm's URDF visuals at q, one node ``<link>/<visual>`` per visual.

    Args:
        vis: Where to draw, e.g. ``vis["calibrated"]``.
        robot: The robot; the visuals are those of ``table_to_urdf(robot.table)``.
        q: Joint values [rad], shape (n,).
        material: One meshcat material for every visual, or None for the URDF colours.
        inflate: Factor on every radius and box size (1.0 draws the URDF sizes).
        over_translucent: Draw the arm after translucent objects that write no
            depth (the ghost), so that they show only around it, not over it.

    Returns:
        Lower and upper corners of the box around each visual drawn [m], shape (K, 2, 3).
    """
    g = meshcat_geometry()

    urdf = table_to_urdf(robot.table, robot.target_offset)
    rgba = {m.name: m.color.rgba for m in urdf.robot.materials if m.color is not None}
    boxes = []
    for link in urdf.robot.links:
        if not link.visuals:
            continue
        placement = robot.frame_placement(q, link.name)
        for k, visual in enumerate(link.visuals):
            geometry, intrinsic = _geometry(visual.geometry, inflate)
            mat = material
            if mat is None:
                color = _visual_rgba(visual, rgba)
                mat = g.MeshPhongMaterial(
                    color=hex_color(color), opacity=color[3], transparent=over_translucent or color[3] < 1
                )
            node = vis[link.name][visual.name or f"visual_{k}"]
            node.set_object(geometry, mat)
            node.set_transform(placement @ visual.origin @ intrinsic)
            if over_translucent:  # three.js draws transparent meshes by renderOrder, then by depth
                node["<object>"].set_property("renderOrder", 1)
            boxes.append(box_around(visual.geometry, placement @ visual.origin, inflate))
    return np.array(boxes).reshape(-1, 2, 3)


def draw_points(
    vis: meshcat.Visualizer, points: Array, before: Array | None, after: Array | None, scale: float, size: float
) -> float:
    """Spheres at the measured points and the error arrows; returns the residual drawn red [m] (0 if none)."""
    colors, vmax = np.tile([0.2, 0.2, 0.2], (len(points), 1)), 0.0
    if after is not None:
        norms = np.linalg.norm(points - after, axis=1)
        vmax = float(norms.max(initial=0.0)) or 1e-6
        colors = residual_colors(norms, vmax)
    vis[POINTS_PATH].set_object(_mesh(*sphere_mesh(points, 0.005 * size, colors)))
    tints = (np.tile(BEFORE_RGB, (len(points), 1)), colors)
    for path, predicted, tint in zip(error_paths(scale), (before, after), tints, strict=True):
        if predicted is not None:
            arrows = arrow_mesh(predicted, predicted + scale * (points - predicted), 0.0016 * size, tint)
            vis[path].set_object(_mesh(*arrows))
    return vmax


def _visual_rgba(visual: Any, named: dict[str, Any]) -> tuple[float, float, float, float]:
    """A URDF visual's colour: its own, else that of its named robot material, else light grey."""
    material = visual.material
    if material is not None and material.color is not None:
        return tuple(float(c) for c in material.color.rgba)
    if material is not None and material.name in named:
        return tuple(float(c) for c in named[material.name])
    return (0.7, 0.7, 0.7, 1.0)


def _geometry(geometry: Any, inflate: float) -> tuple[Any, Array]:
    """The meshcat geometry of a URDF cylinder, box or sphere, and its intrinsic transform (4, 4)."""
    g = meshcat_geometry()

    intrinsic = np.eye(4)
    if geometry.cylinder is not None:
        # three.js cylinders run along their y axis, URDF cylinders along z: Rx(+90 deg) turns y into z.
        intrinsic[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
        return g.Cylinder(geometry.cylinder.length, inflate * geometry.cylinder.radius), intrinsic
    if geometry.box is not None:
        return g.Box(inflate * np.asarray(geometry.box.size, dtype=float)), intrinsic
    if geometry.sphere is not None:
        return g.Sphere(inflate * geometry.sphere.radius), intrinsic
    raise ValueError("only cylinder, box and sphere visuals can be drawn, not meshes")


def _mesh(vertices: Array, faces: Faces, colors: Array) -> Any:
    g = meshcat_geometry()

    return g.Mesh(g.TriangularMeshGeometry(vertices, faces, colors), g.MeshPhongMaterial(vertexColors=True))


def style_view(vis: meshcat.Visualizer, content: Array) -> None:
    """Light background; the points ``content`` (K, 3) [m] centred on the orbit centre and framed by the camera."""
    vis["/Background"].set_property("top_color", [0.98, 0.98, 1.0])
    vis["/Background"].set_property("bottom_color", [0.78, 0.82, 0.88])
    center = 0.5 * (content.min(axis=0) + content.max(axis=0))
    shift = translation(-center)
    for path in ("/meshcat", "/Grid", "/Axes"):
        vis[path].set_transform(shift)
    back = _VIEW_DIRECTION / np.linalg.norm(_VIEW_DIRECTION)  # camera z; it looks along -back
    up = np.array([0.0, 0.0, 1.0]) - back[2] * back
    up /= np.linalg.norm(up)
    right = np.cross(up, back)
    # The nearest distance at which every point is inside the view, for an aspect of 4:3 or wider.
    corners = content - center
    tan_half = np.tan(_CAMERA_FOV_DEG * DEG / 2.0) * np.array([4.0 / 3.0, 1.0])
    need = corners @ back + np.max(np.abs(corners @ np.column_stack([right, up])) / tan_half, axis=1)
    eye = 1.15 * float(need.max()) * back  # 15 % margin
    vis["/Cameras/default"].set_transform(np.eye(4))
    camera = vis["/Cameras/default/rotated/<object>"]
    # The "rotated" frame is the base frame turned by Rx(90 deg): base (x, y, z) is (x, z, -y) there.
    camera.set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
    camera.set_property("fov", _CAMERA_FOV_DEG)


def draw_legend(vis: meshcat.Visualizer, scale: float, vmax: float, points: bool, before: bool, after: bool) -> None:
    """The legend image, fixed to the top left of the camera's view (for a view at least as wide as high)."""
    g = meshcat_geometry()

    half = float(np.tan(_CAMERA_FOV_DEG * DEG / 2.0))  # half the view's height at 1 m in front
    width = 0.85 * half  # [m] at 1 m in front of the camera

    class Plane(g.Geometry):  # three.js PlaneGeometry, which meshcat 0.3.2 lacks; in its x-y plane [m]
        def lower(self, object_data: Any) -> dict[str, Any]:
            return {"uuid": self.uuid, "type": "PlaneGeometry", "width": width, "height": width / 2.0}

    texture = g.ImageTexture(g.PngImage(_legend_png(scale, vmax, points, before, after)))
    material = g.MeshBasicMaterial(map=texture, transparent=True, depthTest=False, depthWrite=False)
    node = vis[LEGEND_PATH]
    node.set_object(g.Mesh(Plane(), material))
    node.set_transform(translation([-half + 0.5 * width + 0.02 * half, half - 0.25 * width - 0.02 * half, -1.0]))
    node["<object>"].set_property("renderOrder", 1000)  # drawn over the scene


def _legend_png(scale: float, vmax: float, points: bool, before: bool, after: bool) -> bytes:
    """A 1024 x 512 PNG: what the colours mean, the magnification, the residual colour bar [mm]."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import FancyBboxPatch, Rectangle
    except ImportError as err:  # a dependency of mdhcal; say how to get it back
        raise ImportError("the meshcat legend needs matplotlib: pip install 'matplotlib>=3.8,<4'") from err

    fig = Figure(figsize=(4.0, 2.0), dpi=256)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), xlim=(0, 2), ylim=(0, 1))
    ax.axis("off")
    box = "round,pad=0,rounding_size=0.05"
    ax.add_patch(FancyBboxPatch((0.03, 0.03), 1.94, 0.94, box, fc="w", ec="0.5", alpha=0.9))
    title = f"error arrows \u00d7{scale:g}" if before or after else "calibration"
    ax.text(0.1, 0.85, title, fontsize=11, fontweight="bold", va="center")
    rows = [("nominal model (ghost)", [(*GHOST_RGB, 0.45)]), ("calibrated model", [(1.0, 0.4, 0.0)])]
    rows += [("error before calibration", [BEFORE_RGB])] if before else []
    rows += [("point and error after: residual", list(RESIDUAL_STOPS))] if after else []
    rows += [("measured point", [(0.2, 0.2, 0.2)])] if points and not after else []
    for k, (label, colors) in enumerate(rows):
        y = 0.68 - 0.14 * k
        for j, color in enumerate(colors):
            ax.add_patch(Rectangle((0.1 + 0.14 * j / len(colors), y - 0.04), 0.14 / len(colors), 0.08, fc=color))
        ax.text(0.3, y, label, fontsize=8.5, va="center")
    if vmax > 0.0:
        bar = fig.add_axes((0.6, 0.62, 0.34, 0.07))
        gradient = residual_colors(np.linspace(0.0, vmax, 256), vmax)[None]
        bar.imshow(gradient, aspect="auto", extent=(0.0, vmax * MM_PER_M, 0.0, 1.0))
        bar.set_yticks([])
        bar.tick_params(labelsize=7, length=2, pad=1)
        bar.set_title("residual after [mm]", fontsize=7.5, pad=2)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", transparent=True)
    return buffer.getvalue()
