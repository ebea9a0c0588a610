"""Meshcat scenes of a calibration: the nominal ghost, the calibrated arm, the errors.

:func:`build_scene` draws into a meshcat ``Visualizer``; under ``calibration``
its scene tree holds

- ``nominal (ghost)``: the nominal arm at q, translucent grey-blue;
- ``calibrated``: the calibrated arm at q, in its URDF colours;
- ``measured points``: a sphere per pose, coloured by its residual after
  calibration (green small, red large);
- ``errors before (xS)``, ``errors after (xS)``: measured - predicted, drawn as
  arrows from the predicted point, magnified S times;
- a legend fixed to the camera: the colours, S, and the residual colour bar.

The arms are drawn from the URDF visuals of :func:`mdhcal.model.urdf.table_to_urdf`
(cylinders and boxes) at the link frames of Pinocchio's FK, in the base frame,
in metres. meshcat 0.3.2 always orbits the world origin, so the scene under
``/meshcat`` (and the grid and axes with it) is shifted to put the middle of
the arm and the points there. meshcat is imported only where it is needed.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..model.robot import MdhRobot
from ..model.urdf import table_to_urdf

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]
Faces = npt.NDArray[np.int64]

SCENE_PATH = "calibration"  # everything build_scene draws, under the visualizer's root
NOMINAL_PATH = "nominal (ghost)"
CALIBRATED_PATH = "calibrated"
POINTS_PATH = "measured points"
LEGEND_PATH = "/Cameras/default/rotated/<object>/legend"

DEFAULT_ERROR_LENGTH = 0.3  # [m] drawn length of the largest error before calibration
GHOST_RGB = (0.45, 0.55, 0.8)
GHOST_OPACITY = 0.3
GHOST_INFLATE = 1.04  # 4 % fatter than the URDF: a rim around the calibrated arm even where the two coincide
BEFORE_RGB = (0.1, 0.25, 0.9)
_CAMERA_FOV_DEG = 50.0
_VIEW_DIRECTION = np.array([0.6, -1.0, 0.4])  # from the scene's middle towards the camera, base axes
_STOPS = np.array([[0.0, 0.65, 0.25], [0.95, 0.8, 0.1], [0.85, 0.1, 0.1]])  # green, yellow, red


def error_scale(errors: npt.ArrayLike, length: float = DEFAULT_ERROR_LENGTH) -> float:
    """A round magnification (1, 2, 3 or 5 x 10^k) that draws the largest error at most ``length`` long.

    Args:
        errors: Error vectors [m], shape (M, 3).
        length: Drawn length of the largest error [m].

    Returns:
        The scale factor; 1.0 when there is no non-zero error.
    """
    largest = float(np.max(np.linalg.norm(np.asarray(errors, dtype=float).reshape(-1, 3), axis=1), initial=0.0))
    if largest == 0.0:
        return 1.0
    raw = length / largest
    decade = 10.0 ** np.floor(np.log10(raw))
    return float(max(m for m in (1.0, 2.0, 3.0, 5.0, 10.0) if m * decade <= raw * (1.0 + 1e-9)) * decade)


def residual_colors(norms: npt.ArrayLike, vmax: float) -> Array:
    """Colours of residual norms: green at 0, yellow at vmax / 2, red at vmax and above.

    Args:
        norms: Residual norms [m], shape (M,).
        vmax: The norm drawn red [m], > 0.

    Returns:
        RGB in [0, 1], shape (M, 3).
    """
    t = 2.0 * np.clip(np.asarray(norms, dtype=float).reshape(-1) / vmax, 0.0, 1.0)
    low = np.minimum(t.astype(int), 1)
    frac = (t - low)[:, None]
    return (1.0 - frac) * _STOPS[low] + frac * _STOPS[low + 1]


def error_paths(scale: float) -> tuple[str, str]:
    """Scene-tree names of the error arrows before and after calibration; they carry the scale."""
    return f"errors before (x{scale:g})", f"errors after (x{scale:g})"


def build_scene(
    vis: meshcat.Visualizer,
    nominal: MdhRobot,
    calibrated: MdhRobot,
    q: npt.ArrayLike,
    *,
    measured: npt.ArrayLike | None = None,
    predicted_before: npt.ArrayLike | None = None,
    predicted_after: npt.ArrayLike | None = None,
    scale: float | None = None,
) -> float:
    """Draw a calibration into a meshcat visualizer, replacing an earlier one.

    Args:
        vis: The visualizer, at its root path.
        nominal: The nominal robot, drawn as a ghost.
        calibrated: The calibrated robot, drawn in its URDF colours.
        q: Joint values of both arms [rad], shape (n,).
        measured: Measured points in the base frame [m], shape (M, 3).
        predicted_before: The same points by the nominal model [m], shape (M, 3).
        predicted_after: The same points by the calibrated model [m], shape (M, 3).
        scale: Magnification of the error arrows; by default :func:`error_scale`
            of the errors before calibration (after, if there are none before).

    Returns:
        The scale used.
    """
    g = _meshcat_geometry()

    q = np.asarray(q, dtype=float)
    if q.shape != (nominal.nq,) or calibrated.nq != nominal.nq:
        raise ValueError(f"expected q of shape ({nominal.nq},) for both robots, got {q.shape}")
    points, before, after = _check_points(measured, predicted_before, predicted_after)
    if scale is None:
        errors = [points - p for p in (before, after) if p is not None]
        scale = error_scale(errors[0]) if errors else 1.0
    if not scale > 0.0:
        raise ValueError(f"scale must be positive, got {scale}")
    vis[SCENE_PATH].delete()
    vis[LEGEND_PATH].delete()
    scene = vis[SCENE_PATH]
    ghost = g.MeshPhongMaterial(color=_hex(GHOST_RGB), opacity=GHOST_OPACITY, depthWrite=False)
    boxes = [
        draw_robot(scene[NOMINAL_PATH], nominal, q, material=ghost, inflate=GHOST_INFLATE),
        draw_robot(scene[CALIBRATED_PATH], calibrated, q, over_translucent=True),
    ]
    content = _corners(*boxes) if points is None else np.concatenate([_corners(*boxes), points])  # (K, 3) [m]
    size = float(np.linalg.norm(content.max(axis=0) - content.min(axis=0)))  # [m], sets the marker sizes
    vmax = 0.0
    if points is not None:
        vmax = _draw_points(scene, points, before, after, scale, size)
    _style(vis, content)
    _legend(vis, scale, vmax, points is not None, before is not None, after is not None)
    return float(scale)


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
    g = _meshcat_geometry()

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
                    color=_hex(color), opacity=color[3], transparent=over_translucent or color[3] < 1
                )
            node = vis[link.name][visual.name or f"visual_{k}"]
            node.set_object(geometry, mat)
            node.set_transform(placement @ visual.origin @ intrinsic)
            if over_translucent:  # three.js draws transparent meshes by renderOrder, then by depth
                node["<object>"].set_property("renderOrder", 1)
            boxes.append(_box_around(visual.geometry, placement @ visual.origin, inflate))
    return np.array(boxes).reshape(-1, 2, 3)


def write_static_html(
    path: str | Path, nominal: MdhRobot, calibrated: MdhRobot, q: npt.ArrayLike, **scene: Any
) -> Path:
    """Write the scene of :func:`build_scene` as one self-contained HTML file (no network needed).

    A meshcat server on 127.0.0.1 holds the scene while it is exported and is
    stopped before this returns.

    Args:
        path: The HTML file to write.
        nominal, calibrated, q: As in :func:`build_scene`.
        **scene: ``measured``, ``predicted_before``, ``predicted_after``, ``scale`` of :func:`build_scene`.

    Returns:
        The path written.
    """
    path = Path(path)
    with _local_visualizer() as vis:
        build_scene(vis, nominal, calibrated, q, **scene)
        html = vis.static_html()
    path.write_text(html, encoding="utf-8")
    return path


def open_viewer(
    nominal: MdhRobot, calibrated: MdhRobot, q: npt.ArrayLike, *, open_browser: bool = False, **scene: Any
) -> meshcat.Visualizer:
    """Start a meshcat server, draw the scene and print the viewer's URL.

    The server runs until :func:`close_viewer` or the end of the process.

    Args:
        nominal, calibrated, q, **scene: As in :func:`build_scene`.
        open_browser: Also open the URL in the default web browser.

    Returns:
        The visualizer, to redraw with :func:`build_scene` or to close.
    """
    vis = _start_visualizer()
    try:
        build_scene(vis, nominal, calibrated, q, **scene)
    except BaseException:
        close_viewer(vis)
        raise
    print(f"meshcat viewer: {vis.url()}", flush=True)
    if open_browser:
        vis.open()
    return vis


def close_viewer(vis: meshcat.Visualizer) -> None:
    """Close the visualizer's socket and stop the meshcat server it started."""
    vis.window.zmq_socket.close(linger=0)
    proc = getattr(vis.window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)


# --- private helpers ------------------------------------------------------


def _meshcat_geometry() -> Any:
    """``meshcat.geometry``, or an ImportError that says how to install meshcat."""
    try:
        import meshcat.geometry
    except ImportError as err:  # a dependency of mdhcal; say how to get it back
        raise ImportError("mdhcal.report.scene needs meshcat: pip install 'meshcat>=0.3.2,<0.4'") from err
    return meshcat.geometry


def _start_visualizer() -> meshcat.Visualizer:
    _meshcat_geometry()
    import meshcat

    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; open_viewer prints ours
        return meshcat.Visualizer()


@contextlib.contextmanager
def _local_visualizer() -> Iterator[meshcat.Visualizer]:
    vis = _start_visualizer()
    try:
        yield vis
    finally:
        close_viewer(vis)


def _check_points(*arrays: npt.ArrayLike | None) -> tuple[Array | None, ...]:
    """measured, predicted_before, predicted_after as shape (M, 3); predictions need the measured points."""
    names = ("measured", "predicted_before", "predicted_after")
    out = tuple(None if a is None else np.asarray(a, dtype=float) for a in arrays)
    for name, array in zip(names, out, strict=True):
        if array is not None and (array.ndim != 2 or array.shape[1] != 3):
            raise ValueError(f"{name} must have shape (M, 3), got {array.shape}")
        if array is not None and name != "measured":
            if out[0] is None:
                raise ValueError(f"{name} needs the measured points")
            if array.shape != out[0].shape:
                raise ValueError(f"{name} has shape {array.shape}, measured has {out[0].shape}")
    return out


def _draw_points(
    vis: meshcat.Visualizer, points: Array, before: Array | None, after: Array | None, scale: float, size: float
) -> float:
    """Spheres at the measured points and the error arrows; returns the residual drawn red [m] (0 if none)."""
    colors, vmax = np.tile([0.2, 0.2, 0.2], (len(points), 1)), 0.0
    if after is not None:
        norms = np.linalg.norm(points - after, axis=1)
        vmax = float(norms.max(initial=0.0)) or 1e-6
        colors = residual_colors(norms, vmax)
    vis[POINTS_PATH].set_object(_mesh(*_sphere_mesh(points, 0.005 * size, colors)))
    tints = (np.tile(BEFORE_RGB, (len(points), 1)), colors)
    for path, predicted, tint in zip(error_paths(scale), (before, after), tints, strict=True):
        if predicted is not None:
            arrows = _arrow_mesh(predicted, predicted + scale * (points - predicted), 0.0016 * size, tint)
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


def _hex(rgb: Any) -> int:
    r, g, b = (int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _geometry(geometry: Any, inflate: float) -> tuple[Any, Array]:
    """The meshcat geometry of a URDF cylinder, box or sphere, and its intrinsic transform (4, 4)."""
    g = _meshcat_geometry()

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
    g = _meshcat_geometry()

    return g.Mesh(g.TriangularMeshGeometry(vertices, faces, colors), g.MeshPhongMaterial(vertexColors=True))


def _sphere_mesh(centers: Array, radius: float, colors: Array) -> tuple[Array, Faces, Array]:
    """One mesh of M spheres: vertices (K, 3) [m], faces (F, 3), vertex colours (K, 3)."""
    lat, lon = np.meshgrid(np.linspace(0.0, np.pi, 9), np.linspace(0.0, 2.0 * np.pi, 13), indexing="ij")
    unit = np.stack([np.sin(lat) * np.cos(lon), np.sin(lat) * np.sin(lon), np.cos(lat)], axis=-1).reshape(-1, 3)
    a = (np.arange(8)[:, None] * 13 + np.arange(12)[None, :]).ravel()
    template = np.concatenate([np.stack([a, a + 13, a + 1], 1), np.stack([a + 1, a + 13, a + 14], 1)])
    return _tile(centers[:, None, :] + radius * unit[None], template, colors)


def _arrow_mesh(starts: Array, ends: Array, radius: float, colors: Array) -> tuple[Array, Faces, Array]:
    """One mesh of M arrows (shaft of ``radius`` [m] and cone) from ``starts`` to ``ends`` [m], shape (M, 3)."""
    length = np.linalg.norm(ends - starts, axis=1, keepdims=True)
    unit = np.where(length > 1e-12, (ends - starts) / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])
    neck = ends - np.minimum(0.5 * length, 8.0 * radius) * unit
    helper = np.where(np.abs(unit[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(helper, unit)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    angle = np.linspace(0.0, 2.0 * np.pi, 10, endpoint=False)[None, :, None]
    ring = np.cos(angle) * e1[:, None] + np.sin(angle) * np.cross(unit, e1)[:, None]  # (M, 10, 3)
    rings = [starts[:, None] + radius * ring, neck[:, None] + radius * ring, neck[:, None] + 2.5 * radius * ring]
    vertices = np.concatenate([*rings, ends[:, None], starts[:, None]], axis=1)  # (M, 32, 3)
    k = np.arange(10)
    n = (k + 1) % 10
    template = np.concatenate(
        [np.stack([r + k, r + n, r + 10 + k], 1) for r in (0, 10)]
        + [np.stack([r + n, r + 10 + n, r + 10 + k], 1) for r in (0, 10)]
        + [np.stack([20 + k, 20 + n, np.full(10, 30)], 1), np.stack([n, k, np.full(10, 31)], 1)]
    )
    return _tile(vertices, template, colors)


def _tile(vertices: Array, template: Faces, colors: Array) -> tuple[Array, Faces, Array]:
    """Merge M copies: vertices (M, V, 3), the faces of one copy (F, 3), one colour per copy (M, 3)."""
    m, v = vertices.shape[:2]
    faces = (template[None] + v * np.arange(m)[:, None, None]).reshape(-1, 3)
    return vertices.reshape(-1, 3), faces, np.repeat(colors, v, axis=0)


def _corners(*boxes: Array) -> Array:
    """Every corner of boxes given by their lower and upper corners (K, 2, 3), shape (8 K, 3) [m]."""
    pick = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T  # (8, 3) of 0 / 1
    return np.concatenate([b[:, pick, [0, 1, 2]].reshape(-1, 3) for b in boxes])


def _box_around(geometry: Any, placement: Array, inflate: float) -> Array:
    """Lower and upper corner of the axis-aligned box around a URDF cylinder, box or sphere [m], shape (2, 3).

    Args:
        geometry: The URDF geometry.
        placement: Its placement in the base (4, 4); URDF cylinders run along its z axis.
        inflate: Factor on radii and box sizes.
    """
    rotation = placement[:3, :3]
    if geometry.cylinder is not None:
        axis, radius = rotation[:, 2], inflate * geometry.cylinder.radius
        half = np.abs(axis) * geometry.cylinder.length / 2.0 + radius * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
    elif geometry.box is not None:
        half = np.abs(rotation) @ (inflate * np.asarray(geometry.box.size, dtype=float) / 2.0)
    else:
        half = np.full(3, inflate * geometry.sphere.radius)
    return np.array([placement[:3, 3] - half, placement[:3, 3] + half])


def _style(vis: meshcat.Visualizer, content: Array) -> None:
    """Light background; the points ``content`` (K, 3) [m] centred on the orbit centre and framed by the camera."""
    vis["/Background"].set_property("top_color", [0.98, 0.98, 1.0])
    vis["/Background"].set_property("bottom_color", [0.78, 0.82, 0.88])
    center = 0.5 * (content.min(axis=0) + content.max(axis=0))
    shift = _translation(-center)
    for path in ("/meshcat", "/Grid", "/Axes"):
        vis[path].set_transform(shift)
    back = _VIEW_DIRECTION / np.linalg.norm(_VIEW_DIRECTION)  # camera z; it looks along -back
    up = np.array([0.0, 0.0, 1.0]) - back[2] * back
    up /= np.linalg.norm(up)
    right = np.cross(up, back)
    # The nearest distance at which every point is inside the view, for an aspect of 4:3 or wider.
    corners = content - center
    tan_half = np.tan(np.radians(_CAMERA_FOV_DEG) / 2.0) * np.array([4.0 / 3.0, 1.0])
    need = corners @ back + np.max(np.abs(corners @ np.column_stack([right, up])) / tan_half, axis=1)
    eye = 1.15 * float(need.max()) * back  # 15 % margin
    vis["/Cameras/default"].set_transform(np.eye(4))
    camera = vis["/Cameras/default/rotated/<object>"]
    # The "rotated" frame is the base frame turned by Rx(90 deg): base (x, y, z) is (x, z, -y) there.
    camera.set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
    camera.set_property("fov", _CAMERA_FOV_DEG)


def _legend(vis: meshcat.Visualizer, scale: float, vmax: float, points: bool, before: bool, after: bool) -> None:
    """The legend image, fixed to the top left of the camera's view (for a view at least as wide as high)."""
    g = _meshcat_geometry()

    half = float(np.tan(np.radians(_CAMERA_FOV_DEG) / 2.0))  # half the view's height at 1 m in front
    width = 0.85 * half  # [m] at 1 m in front of the camera

    class Plane(g.Geometry):  # three.js PlaneGeometry, which meshcat 0.3.2 lacks; in its x-y plane [m]
        def lower(self, object_data: Any) -> dict[str, Any]:
            return {"uuid": self.uuid, "type": "PlaneGeometry", "width": width, "height": width / 2.0}

    texture = g.ImageTexture(g.PngImage(_legend_png(scale, vmax, points, before, after)))
    material = g.MeshBasicMaterial(map=texture, transparent=True, depthTest=False, depthWrite=False)
    node = vis[LEGEND_PATH]
    node.set_object(g.Mesh(Plane(), material))
    node.set_transform(_translation([-half + 0.5 * width + 0.02 * half, half - 0.25 * width - 0.02 * half, -1.0]))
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
    rows += [("point and error after: residual", list(_STOPS))] if after else []
    rows += [("measured point", [(0.2, 0.2, 0.2)])] if points and not after else []
    for k, (label, colors) in enumerate(rows):
        y = 0.68 - 0.14 * k
        for j, color in enumerate(colors):
            ax.add_patch(Rectangle((0.1 + 0.14 * j / len(colors), y - 0.04), 0.14 / len(colors), 0.08, fc=color))
        ax.text(0.3, y, label, fontsize=8.5, va="center")
    if vmax > 0.0:
        bar = fig.add_axes((0.6, 0.62, 0.34, 0.07))
        gradient = residual_colors(np.linspace(0.0, vmax, 256), vmax)[None]
        bar.imshow(gradient, aspect="auto", extent=(0.0, vmax * 1e3, 0.0, 1.0))
        bar.set_yticks([])
        bar.tick_params(labelsize=7, length=2, pad=1)
        bar.set_title("residual after [mm]", fontsize=7.5, pad=2)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", transparent=True)
    return buffer.getvalue()


def _translation(offset: Any) -> Array:
    transform = np.eye(4)
    transform[:3, 3] = offset
    return transform
