"""Meshcat scenes of a calibration: the nominal and the corrected URDF, pose by pose, with the errors.

:func:`build_scene` draws a :class:`Scene` into a meshcat ``Visualizer``; under
``calibration`` its scene tree holds

- ``nominal``: the nominal URDF's visuals, a translucent blue ghost;
- ``corrected``: the corrected arm, orange: the corrected URDF's visuals, or, for a calibration
  whose joints deflect (compliance, gravity, scale), the full model at each pose's payload (the
  corrected chain at the deflected joints, :func:`._scene_arms.full_model_placements`);
- ``rigid URDF``: for such a calibration, ``corrected.urdf`` at the commanded joints, a translucent
  purple shell (what a tool that reads only the URDF draws), a layer of its own in the legend;
- ``measured points``: every pose's points, small and grey;
- ``poses/<k>``: pose k's points, coloured by their residual after calibration
  (green small, red large), and its ``errors before`` / ``errors after``:
  measured - predicted as arrows from the predicted point, magnified S times;
  shown at pose k only.

The arms are the URDF files' own visuals (meshes embedded, or the primitive that
stood in for a missing mesh), placed by :mod:`mdhcal.model.visuals` at every
pose, in the chain's base frame [m]. An HTML overlay (:mod:`._scene_overlay`)
carries the legend, the pose control (a slider, buttons, the arrow keys; the
pose id and its errors in mm) and the camera fit for the window's aspect.
meshcat 0.3.2 always orbits the world origin, so the scene under ``/meshcat``
(and the axes with it) is shifted to put the middle of the arms and the points
there; the grid lies at the height of the lowest fixed geometry.

This module serves the scene (:func:`open_viewer`, on 127.0.0.1 unless told
otherwise; the server, :mod:`._meshcat_server`, serves the page with the
overlay) and exports it (:func:`write_static_html`, offline: no server, no
socket, no network fetch in the page). meshcat is imported only where needed.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ._drawing import (
    ARM_RGB,
    BEFORE_RGB,
    GHOST_OPACITY,
    GHOST_RGB,
    POINTS_PATH,
    POSES_PATH,
    RIGID_RGB,
    draw_arm,
    draw_floor,
    draw_points,
    meshcat_geometry,
    node_name,
    style_view,
)
from ._meshcat_server import start_server, stop_server
from ._meshes import residual_colors
from ._scene_arms import column_major, local_bounds, world_corners
from ._scene_overlay import insert_overlay, overlay_html, pose_rows, scene_legend
from ._scene_window import OfflineWindow

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]

SCENE_PATH = "calibration"  # everything build_scene draws, under the visualizer's root
NOMINAL_PATH = "nominal"
CORRECTED_PATH = "corrected"
RIGID_PATH = "rigid URDF"

VIEWER_HOST = "127.0.0.1"  # the live viewer listens on this machine only, unless told otherwise
DEFAULT_ERROR_LENGTH = 0.3  # [m] drawn length of the largest error before calibration


@dataclass(frozen=True, eq=False)
class SceneArm:
    """One arm of the scene.

    Attributes:
        visuals: Its visual records (:class:`mdhcal.model.visuals.Visual`), (V,).
        placements: Their placements at every pose, base frame [m], shape (P, V, 4, 4).
    """

    visuals: tuple[Any, ...]
    placements: Array


@dataclass(frozen=True, eq=False)
class Scene:
    """What :func:`build_scene` draws.

    Attributes:
        title: The legend's heading (the robot).
        nominal, corrected: The two arms, at the same P poses.
        rigid: The rigid URDF drawn beside a corrected arm that is the full model, or None.
        pose_ids: Pose ids, (P,).
        point_pose: The pose (0-based) of each point, shape (K,).
        measured: Measured points, base frame [m], shape (K, 3), or None.
        predicted_before, predicted_after: The same points by the nominal and the corrected model [m], or None.
        start: The pose shown first (0-based).
        magnify: The factor the corrected arm's difference from the nominal is drawn with (1: true).
        notes: Remarks shown in the legend (a primitive drawn for a missing mesh).
        untrusted: Why the calibration drawn is not trustworthy (written anyway), shown at the legend's top; ().
    """

    title: str
    nominal: SceneArm
    corrected: SceneArm
    pose_ids: tuple[str, ...]
    point_pose: npt.NDArray[np.int64]
    measured: Array | None = None
    predicted_before: Array | None = None
    predicted_after: Array | None = None
    start: int = 0
    magnify: float = 1.0
    notes: tuple[str, ...] = ()
    rigid: SceneArm | None = None
    untrusted: tuple[str, ...] = ()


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


def build_scene(vis: meshcat.Visualizer, scene: Scene, *, scale: float | None = None) -> tuple[float, str]:
    """Draw a scene into a meshcat visualizer, replacing an earlier one.

    Args:
        vis: The visualizer, at its root path.
        scene: What to draw.
        scale: Magnification of the error arrows; by default :func:`error_scale`
            of the errors before calibration (after, if there are none before).

    Returns:
        The scale used, and the HTML overlay to put into the page (legend, pose control, script).

    Raises:
        ValueError: on inconsistent shapes.
    """
    meshcat_geometry()
    points, before, after = _check(scene)
    if scale is None:
        errors = [points - p for p in (before, after) if p is not None]
        scale = error_scale(errors[0]) if errors else 1.0
    if not scale > 0.0:
        raise ValueError(f"scale must be positive, got {scale}")
    vis[SCENE_PATH].delete()
    root = vis[SCENE_PATH]
    arms, apart = [], _apart(scene)
    layers = [(NOMINAL_PATH, scene.nominal, apart, GHOST_RGB), (CORRECTED_PATH, scene.corrected, None, None)]
    if scene.rigid is not None:
        layers.append((RIGID_PATH, scene.rigid, _apart(scene, scene.rigid), RIGID_RGB))
    for path, arm, drawn, ghost in layers:  # no ghost where it would lie inside the arm at every pose
        matrices = draw_arm(
            root[path], arm.visuals, arm.placements, scene.start, ghost is not None, drawn, ghost or ARM_RGB
        )
        arms.append(_moving(f"/meshcat/{SCENE_PATH}/{path}", arm.visuals, matrices, drawn))
    content, floor = _content(scene, points)
    draw_floor(root, content, floor)
    size = float(np.linalg.norm(content.max(axis=0) - content.min(axis=0)))  # [m], sets the marker sizes
    vmax, paths = 0.0, []
    if points is not None:
        vmax, paths = draw_points(
            root, scene.point_pose, len(scene.pose_ids), points, before, after, scale, size, scene.start
        )
    data = {
        "poses": pose_rows(scene.pose_ids, scene.point_pose, points, before, after),
        "start": scene.start,
        "arms": arms,
        "point_paths": [f"/meshcat/{SCENE_PATH}/{p}" for p in paths],
        "camera": style_view(vis, content),
    }
    legend = scene_legend(
        scene.title,
        scene.magnify,
        scale,
        vmax,
        (before is not None, after is not None, points is not None),
        scene.notes,
        rigid=scene.rigid is not None,
        untrusted=scene.untrusted,
    )
    return float(scale), overlay_html(data, legend)


def write_static_html(path: str | Path, scene: Scene, *, scale: float | None = None) -> Path:
    """Write the scene as one self-contained HTML file (no network needed).

    The scene is built offline, by meshcat's own scene tree and HTML writer:
    no server is started and no socket is opened.

    Returns:
        The path written.
    """
    meshcat_geometry()
    import meshcat

    path = Path(path)
    vis = meshcat.Visualizer(window=OfflineWindow())
    _, overlay = build_scene(vis, scene, scale=scale)
    path.write_text(insert_overlay(vis.static_html(), overlay), encoding="utf-8")
    return path


def open_viewer(
    scene: Scene, *, host: str = VIEWER_HOST, open_browser: bool = False, scale: float | None = None
) -> meshcat.Visualizer:
    """Start a meshcat server, draw the scene and print the viewer's URL.

    The server listens on ``host`` only (meshcat's own server would listen on
    every interface) and serves the page with the scene's overlay; it runs
    until :func:`close_viewer`, the end of this process, or this process being
    killed (it watches its parent).

    Args:
        scene, scale: As in :func:`build_scene`.
        host: The address the viewer listens on; the default is this machine only.
        open_browser: Also open the URL in the default web browser.

    Returns:
        The visualizer, to close with :func:`close_viewer`.

    Raises:
        OSError: when the server cannot listen on ``host``.
    """
    handle, name = tempfile.mkstemp(prefix="mdhcal-scene-", suffix=".html")
    overlay_file = Path(name)
    with open(handle, "w", encoding="utf-8"):
        pass  # the server serves meshcat's page alone until the overlay is written
    try:
        vis = _start_visualizer(host, overlay_file)
    except BaseException:
        overlay_file.unlink(missing_ok=True)
        raise
    vis.window.overlay_file = overlay_file
    try:
        _, overlay = build_scene(vis, scene, scale=scale)
        overlay_file.write_text(overlay, encoding="utf-8")
    except BaseException:
        close_viewer(vis)
        raise
    print(f"meshcat viewer: {vis.url()}", flush=True)
    if open_browser:
        vis.open()
    return vis


def close_viewer(vis: meshcat.Visualizer) -> None:
    """Close the visualizer's socket, stop the meshcat server it started, remove its overlay file."""
    socket = getattr(vis.window, "zmq_socket", None)
    if socket is not None:
        socket.close(linger=0)
    proc = getattr(vis.window, "server_proc", None)
    if proc is not None:
        stop_server(proc)
    overlay_file = getattr(vis.window, "overlay_file", None)
    if overlay_file is not None:
        overlay_file.unlink(missing_ok=True)


# --- private helpers ------------------------------------------------------


def _start_visualizer(host: str, overlay_file: Path) -> meshcat.Visualizer:
    meshcat_geometry()
    import meshcat

    proc, zmq_url, _ = start_server(host, overlay=overlay_file)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; open_viewer prints ours
            vis = meshcat.Visualizer(zmq_url=zmq_url)
    except BaseException:
        stop_server(proc)
        raise
    vis.window.server_proc = proc
    return vis


def _apart(scene: Scene, other: SceneArm | None = None) -> npt.NDArray[np.bool_] | None:
    """Per visual, whether ``other`` (default the nominal arm) and the corrected one differ at some pose.

    None if their numbers of visuals differ.
    """
    nominal, corrected = (other or scene.nominal).placements, scene.corrected.placements
    if nominal.shape != corrected.shape:
        return None
    return np.abs(nominal - corrected).reshape(*nominal.shape[:2], 16).max(axis=(0, 2), initial=0.0) > 1e-9


def _moving(prefix: str, visuals: tuple[Any, ...], matrices: Array, drawn: Any) -> dict[str, list]:
    """The overlay's data of one arm: the drawn visuals that move between poses, their matrices (P, V', 16)."""
    moving = [
        k
        for k in range(len(visuals))
        if (drawn is None or drawn[k]) and np.ptp(matrices[:, k], axis=0).max(initial=0.0) > 1e-12
    ]
    return {
        "paths": [f"{prefix}/{node_name(k, visuals[k])}" for k in moving],
        "matrices": column_major(matrices[:, moving]),
    }


def _content(scene: Scene, points: Array | None) -> tuple[Array, float]:
    """Corners of every visual at every pose and the points (K, 3) [m]; the grid's height [m].

    The grid lies at the bottom of the visuals that do not move (the base), or at 0 if all move.
    """
    parts, floor = [], None
    for arm in (scene.nominal, scene.corrected, *((scene.rigid,) if scene.rigid is not None else ())):
        if not arm.visuals:
            continue
        bounds = np.array([local_bounds(v) for v in arm.visuals])  # (V, 2, 3)
        corners = world_corners(bounds, arm.placements)  # (P, V, 8, 3)
        parts.append(corners.reshape(-1, 3))
        fixed = np.ptp(arm.placements, axis=0).reshape(len(arm.visuals), -1).max(axis=1) <= 1e-12
        if fixed.any():
            low = float(corners[0, fixed, :, 2].min())
            floor = low if floor is None else min(floor, low)
    if points is not None:
        parts.append(points)
    if not parts:
        raise ValueError("nothing to draw: no visuals and no points")
    return np.concatenate(parts), 0.0 if floor is None else floor


def _check(scene: Scene) -> tuple[Array | None, Array | None, Array | None]:
    """measured, predicted_before, predicted_after as shape (K, 3); the arms' and points' poses agree."""
    n_poses = len(scene.pose_ids)
    arms = [("nominal", scene.nominal), ("corrected", scene.corrected), ("rigid", scene.rigid)]
    for name, arm in (a for a in arms if a[1] is not None):
        if arm.placements.shape != (n_poses, len(arm.visuals), 4, 4):
            raise ValueError(f"{name} placements have shape {arm.placements.shape}, expected ({n_poses}, V, 4, 4)")
    if not 0 <= scene.start < max(n_poses, 1):
        raise ValueError(f"start pose {scene.start} is not one of the {n_poses} poses")
    names = ("measured", "predicted_before", "predicted_after")
    out = tuple(
        None if a is None else np.asarray(a, dtype=float)
        for a in (scene.measured, scene.predicted_before, scene.predicted_after)
    )
    for name, array in zip(names, out, strict=True):
        if array is not None and (array.ndim != 2 or array.shape[1] != 3):
            raise ValueError(f"{name} must have shape (K, 3), got {array.shape}")
        if array is not None and name != "measured":
            if out[0] is None:
                raise ValueError(f"{name} needs the measured points")
            if array.shape != out[0].shape:
                raise ValueError(f"{name} has shape {array.shape}, measured has {out[0].shape}")
    if out[0] is not None and scene.point_pose.shape != (len(out[0]),):
        raise ValueError(f"point_pose has shape {scene.point_pose.shape}, measured has {out[0].shape}")
    return out


__all__ = [
    "BEFORE_RGB",
    "CORRECTED_PATH",
    "DEFAULT_ERROR_LENGTH",
    "GHOST_OPACITY",
    "GHOST_RGB",
    "NOMINAL_PATH",
    "POINTS_PATH",
    "POSES_PATH",
    "RIGID_PATH",
    "SCENE_PATH",
    "VIEWER_HOST",
    "Scene",
    "SceneArm",
    "build_scene",
    "close_viewer",
    "error_scale",
    "open_viewer",
    "residual_colors",
    "write_static_html",
]
