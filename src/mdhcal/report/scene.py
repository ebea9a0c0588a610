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

This module builds the scene, serves it (:func:`open_viewer`) and exports it
(:func:`write_static_html`); the drawing itself is :mod:`._drawing`, its plain-numpy
geometry :mod:`._meshes`.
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
from ._drawing import (
    BEFORE_RGB,
    GHOST_INFLATE,
    GHOST_OPACITY,
    GHOST_RGB,
    LEGEND_PATH,
    POINTS_PATH,
    draw_legend,
    draw_points,
    draw_robot,
    error_paths,
    meshcat_geometry,
    style_view,
)
from ._meshes import box_corners, hex_color, residual_colors

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]

SCENE_PATH = "calibration"  # everything build_scene draws, under the visualizer's root
NOMINAL_PATH = "nominal (ghost)"
CALIBRATED_PATH = "calibrated"

DEFAULT_ERROR_LENGTH = 0.3  # [m] drawn length of the largest error before calibration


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
    g = meshcat_geometry()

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
    ghost = g.MeshPhongMaterial(color=hex_color(GHOST_RGB), opacity=GHOST_OPACITY, depthWrite=False)
    boxes = [
        draw_robot(scene[NOMINAL_PATH], nominal, q, material=ghost, inflate=GHOST_INFLATE),
        draw_robot(scene[CALIBRATED_PATH], calibrated, q, over_translucent=True),
    ]
    content = box_corners(*boxes) if points is None else np.concatenate([box_corners(*boxes), points])  # (K, 3) [m]
    size = float(np.linalg.norm(content.max(axis=0) - content.min(axis=0)))  # [m], sets the marker sizes
    vmax = 0.0
    if points is not None:
        vmax = draw_points(scene, points, before, after, scale, size)
    style_view(vis, content)
    draw_legend(vis, scale, vmax, points is not None, before is not None, after is not None)
    return float(scale)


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


def _start_visualizer() -> meshcat.Visualizer:
    meshcat_geometry()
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


__all__ = [
    "BEFORE_RGB",
    "CALIBRATED_PATH",
    "DEFAULT_ERROR_LENGTH",
    "GHOST_INFLATE",
    "GHOST_OPACITY",
    "GHOST_RGB",
    "LEGEND_PATH",
    "NOMINAL_PATH",
    "POINTS_PATH",
    "SCENE_PATH",
    "build_scene",
    "close_viewer",
    "draw_robot",
    "error_paths",
    "error_scale",
    "open_viewer",
    "residual_colors",
    "write_static_html",
]
