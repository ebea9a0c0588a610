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

This module builds the scene, serves it (:func:`open_viewer`, on 127.0.0.1
unless told otherwise; the server is :mod:`._meshcat_server`) and exports it
(:func:`write_static_html`, offline: no server, no socket); the drawing
itself is :mod:`._drawing`, its plain-numpy geometry :mod:`._meshes`.
"""

from __future__ import annotations

import contextlib
import io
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
from ._meshcat_server import start_server, stop_server
from ._meshes import box_corners, hex_color, residual_colors

if TYPE_CHECKING:
    import meshcat

Array = npt.NDArray[np.float64]

SCENE_PATH = "calibration"  # everything build_scene draws, under the visualizer's root
NOMINAL_PATH = "nominal (ghost)"
CALIBRATED_PATH = "calibrated"

VIEWER_HOST = "127.0.0.1"  # the live viewer listens on this machine only, unless told otherwise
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

    The scene is built offline, by meshcat's own scene tree and HTML writer:
    no server is started and no socket is opened.

    Args:
        path: The HTML file to write.
        nominal, calibrated, q: As in :func:`build_scene`.
        **scene: ``measured``, ``predicted_before``, ``predicted_after``, ``scale`` of :func:`build_scene`.

    Returns:
        The path written.
    """
    meshcat_geometry()
    import meshcat

    path = Path(path)
    vis = meshcat.Visualizer(window=_OfflineWindow())
    build_scene(vis, nominal, calibrated, q, **scene)
    path.write_text(vis.static_html(), encoding="utf-8")
    return path


def open_viewer(
    nominal: MdhRobot,
    calibrated: MdhRobot,
    q: npt.ArrayLike,
    *,
    host: str = VIEWER_HOST,
    open_browser: bool = False,
    **scene: Any,
) -> meshcat.Visualizer:
    """Start a meshcat server, draw the scene and print the viewer's URL.

    The server listens on ``host`` only (meshcat's own server would listen on
    every interface); it runs until :func:`close_viewer`, the end of this
    process, or this process being killed (it watches its parent).

    Args:
        nominal, calibrated, q, **scene: As in :func:`build_scene`.
        host: The address the viewer listens on; the default is this machine only.
        open_browser: Also open the URL in the default web browser.

    Returns:
        The visualizer, to redraw with :func:`build_scene` or to close.

    Raises:
        OSError: when the server cannot listen on ``host``.
    """
    vis = _start_visualizer(host)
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
    socket = getattr(vis.window, "zmq_socket", None)
    if socket is not None:
        socket.close(linger=0)
    proc = getattr(vis.window, "server_proc", None)
    if proc is not None:
        stop_server(proc)


# --- private helpers ------------------------------------------------------


def _start_visualizer(host: str) -> meshcat.Visualizer:
    meshcat_geometry()
    import meshcat

    proc, zmq_url, _ = start_server(host)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; open_viewer prints ours
            vis = meshcat.Visualizer(zmq_url=zmq_url)
    except BaseException:
        stop_server(proc)
        raise
    vis.window.server_proc = proc
    return vis


class _OfflineWindow:
    """A meshcat window without a server: meshcat's bridge code keeps the scene tree and writes the HTML.

    ``send`` frames each command as meshcat's ``ViewerWindow.send`` does and
    hands it to ``ZMQWebSocketBridge.handle_zmq`` (:class:`_Bridge`), which
    answers into a reply box instead of a socket.
    """

    server_proc = None
    web_url = None

    def __init__(self) -> None:
        self._bridge = _Bridge()

    def send(self, command: Any) -> None:
        import umsgpack

        data = command.lower()
        reply = self._bridge.handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)])
        if reply != b"ok":
            raise RuntimeError(f"meshcat refused a {data['type']} command: {reply!r}")

    def get_scene(self) -> str:
        return self._bridge.handle([b"get_scene"]).decode("utf-8")


class _Bridge:
    """The state ``ZMQWebSocketBridge.handle_zmq`` uses (tree, websocket_pool, zmq_socket), with no sockets."""

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.websocket_pool: set[object] = set()  # no viewer is connected
        self.zmq_socket = self
        self._reply = b""

    def handle(self, frames: list[bytes]) -> bytes:
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        self._reply = b""
        ZMQWebSocketBridge.handle_zmq(self, frames)
        return self._reply

    def send(self, reply: bytes) -> None:  # as zmq_socket
        self._reply = reply

    def forward_to_websockets(self, frames: list[bytes]) -> None:
        """Nothing to forward to."""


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
    "VIEWER_HOST",
    "build_scene",
    "close_viewer",
    "draw_robot",
    "error_paths",
    "error_scale",
    "open_viewer",
    "residual_colors",
    "write_static_html",
]
