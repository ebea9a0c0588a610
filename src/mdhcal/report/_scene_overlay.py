"""The HTML overlay of the meshcat scene: the legend, the pose control, and the script that steps the poses.

The overlay is plain HTML, CSS and JavaScript appended to meshcat's page (the
static file, or the live page our server serves). It is sized in CSS with
``position: fixed``, so it fits any window; its script

- moves every visual of both arms to the chosen pose (``viewer.handle_command``
  with the placements of every pose, embedded as JSON),
- shows only that pose's measured points and error arrows,
- writes the pose id and its errors (mm) into the pose control,
- fits the camera to the scene for the window's aspect, at load and on resize.

Nothing here imports meshcat (the drawing module imports it lazily). The colours
are distinctive, so that pixel tests can find them.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..units import MM_PER_M
from ._drawing import ARM_RGB, BEFORE_RGB, CLOUD_RGB, GHOST_OPACITY, GHOST_RGB, RIGID_RGB
from ._meshes import RESIDUAL_STOPS

LEGEND_BORDER = "#b0179c"  # magenta: the legend box
POSE_BORDER = "#0a8f8f"  # teal: the pose control
OVERLAY_MARK = "<!-- mdhcal scene overlay -->"

_STYLE = f"""
<style>
#mdhcal-legend, #mdhcal-pose {{ position: fixed; box-sizing: border-box; z-index: 10;
  background: rgba(255,255,255,0.94); font: 13px/1.35 system-ui, -apple-system, "Segoe UI", sans-serif;
  color: #1a1a1a; border-radius: 6px; }}
#mdhcal-legend {{ top: 10px; left: 10px; width: min(280px, calc(100vw - 20px)); max-height: calc(100vh - 120px);
  overflow: auto; padding: 8px 10px; border: 3px solid {LEGEND_BORDER}; }}
#mdhcal-legend h1 {{ font-size: 14px; margin: 0 0 4px 0; }}
#mdhcal-legend .row {{ display: flex; align-items: center; gap: 8px; margin: 2px 0; }}
#mdhcal-legend .swatch {{ flex: none; width: 26px; height: 12px; border-radius: 2px; }}
#mdhcal-legend .note {{ font-size: 11px; color: #555; margin-top: 4px; }}
#mdhcal-untrusted {{ margin: 2px 0 6px 0; padding: 4px 6px; background: #fdecea; border-left: 5px solid #c62828;
  overflow-wrap: anywhere; }}
#mdhcal-legend .note ul {{ margin: 2px 0 0 0; padding-left: 16px; overflow-wrap: anywhere; }}
#mdhcal-pose {{ bottom: 10px; left: 50%; transform: translateX(-50%); width: min(560px, calc(100vw - 20px));
  padding: 6px 10px; border: 3px solid {POSE_BORDER}; }}
#mdhcal-pose .controls {{ display: flex; align-items: center; gap: 6px; }}
#mdhcal-pose input[type=range] {{ flex: 1; min-width: 0; accent-color: {POSE_BORDER}; }}
#mdhcal-pose button {{ flex: none; background: {POSE_BORDER}; color: #fff; border: 0; border-radius: 4px;
  padding: 3px 10px; font-size: 13px; cursor: pointer; }}
#mdhcal-pose-text {{ margin-top: 3px; overflow-wrap: anywhere; }}
#mdhcal-legend h1, #mdhcal-legend span, #mdhcal-legend div {{ overflow-wrap: anywhere; }}
</style>
"""

_SCRIPT = """
<script>
(function () {
  var data = JSON.parse(document.getElementById("mdhcal-scene-data").textContent);
  var slider = document.getElementById("mdhcal-pose-slider");
  var text = document.getElementById("mdhcal-pose-text");
  function fmt(values) { return values.map(function (v) { return v.toFixed(2); }).join(", ") + " mm"; }
  function show(k) {
    k = Math.max(0, Math.min(data.poses.length - 1, k));
    slider.value = k;
    data.arms.forEach(function (arm) {
      arm.paths.forEach(function (path, v) {
        viewer.handle_command({type: "set_transform", path: path, matrix: new Float32Array(arm.matrices[k][v])});
      });
    });
    data.point_paths.forEach(function (path, j) {
      viewer.handle_command({type: "set_property", path: path, property: "visible", value: j === k});
    });
    var pose = data.poses[k], id = pose.id.length > 80 ? pose.id.slice(0, 79) + "\\u2026" : pose.id;
    var head = "pose " + (k + 1) + " / " + data.poses.length + ": ", tail = "";
    if (pose.before_mm.length) { tail += " \\u00b7 error before " + fmt(pose.before_mm); }
    if (pose.after_mm.length) { tail += " \\u00b7 after " + fmt(pose.after_mm); }
    text.textContent = head + id + tail;  // a long id cut, whole in the tooltip
    text.title = head + pose.id + tail;
  }
  function fit() {
    var c = data.camera, aspect = Math.max(window.innerWidth, 1) / Math.max(window.innerHeight, 1);
    var tanV = Math.tan(c.fov * Math.PI / 360), tanH = tanV * aspect, need = 0;
    c.corners.forEach(function (p) {
      var dot = function (a) { return p[0] * a[0] + p[1] * a[1] + p[2] * a[2]; };
      need = Math.max(need, dot(c.back) + Math.max(Math.abs(dot(c.right)) / tanH, Math.abs(dot(c.up)) / tanV));
    });
    var e = c.back.map(function (x) { return c.margin * need * x; });
    // meshcat's "rotated" camera frame is the world turned by Rx(90 deg): (x, y, z) is (x, z, -y) there
    viewer.handle_command({type: "set_property", path: "/Cameras/default/rotated/<object>", property: "position",
                           value: [e[0], e[2], -e[1]]});
    viewer.handle_command({type: "set_property", path: "/Cameras/default/rotated/<object>", property: "fov",
                           value: c.fov});
  }
  slider.addEventListener("input", function () { show(parseInt(slider.value, 10)); });
  document.getElementById("mdhcal-prev").addEventListener("click", function () { show(+slider.value - 1); });
  document.getElementById("mdhcal-next").addEventListener("click", function () { show(+slider.value + 1); });
  document.addEventListener("keydown", function (e) {
    if (e.key === "ArrowLeft" || e.key === "PageUp") { show(+slider.value - 1); }
    if (e.key === "ArrowRight" || e.key === "PageDown") { show(+slider.value + 1); }
  });
  window.addEventListener("resize", fit);
  fit();
  show(data.start);
  // the live viewer receives the scene over its websocket after this script ran: apply the pose again
  window.setTimeout(function () { show(+slider.value); }, 1500);
})();
</script>
"""


def overlay_html(data: dict[str, Any], legend: str) -> str:
    """The overlay to append to meshcat's page.

    Args:
        data: What the script needs (JSON): ``poses`` (per pose ``id``, ``before_mm``,
            ``after_mm``), ``start`` (0-based), ``arms`` (per arm ``paths`` of its moving
            visuals and ``matrices``, shape (P, V, 16), column-major), ``point_paths``
            (one node per pose), ``camera`` (``corners`` (K, 3) [m] around the orbit
            centre, ``back``, ``right``, ``up`` unit vectors, ``fov`` [deg], ``margin``).
        legend: The legend's inner HTML (see :func:`legend_html`).

    Returns:
        The HTML, marked with :data:`OVERLAY_MARK`.
    """
    count = len(data["poses"])
    payload = script_json(data)
    control = (
        '<div id="mdhcal-pose"><div class="controls">'
        '<button id="mdhcal-prev" title="previous pose (left arrow)">&#9664;</button>'
        f'<input id="mdhcal-pose-slider" type="range" min="0" max="{count - 1}" step="1" value="{data["start"]}"'
        ' aria-label="pose">'
        '<button id="mdhcal-next" title="next pose (right arrow)">&#9654;</button></div>'
        '<div id="mdhcal-pose-text"></div></div>'
    )
    return (
        f'{OVERLAY_MARK}\n{_STYLE}<div id="mdhcal-legend">{legend}</div>\n{control}\n'
        f'<script type="application/json" id="mdhcal-scene-data">{payload}</script>\n{_SCRIPT}'
    )


def script_json(data: Any) -> str:
    """``data`` as JSON safe inside ``<script>``: no ``<``, ``>`` or ``&`` (so no ``</script>``, ``<!--`` or
    ``<script>`` can end or change the script's parsing state), nor the line separators U+2028, U+2029."""
    text = json.dumps(data, separators=(",", ":"))
    for char, escaped in (
        ("<", "\\u003c"),
        (">", "\\u003e"),
        ("&", "\\u0026"),
        ("\u2028", "\\u2028"),
        ("\u2029", "\\u2029"),
    ):
        text = text.replace(char, escaped)
    return text


def legend_html(
    title: str, rows: list[tuple[str, str]], lines: list[str], notes: list[str], untrusted: Sequence[str] = ()
) -> str:
    """The legend's inner HTML.

    Args:
        title: Its heading (the robot's name).
        rows: (CSS background of the swatch, label) per row.
        lines: Plain lines under the rows (the magnifications).
        notes: Remarks (a primitive drawn for a missing mesh): a count, unfolded on a click.
        untrusted: Why the calibration is not trustworthy (written anyway): a red box under the heading.
    """
    parts = [f"<h1>{html.escape(title)}</h1>"]
    if untrusted:
        reasons = "; ".join(html.escape(reason.removeprefix("not trustworthy: ")) for reason in untrusted)
        parts.append(f'<div id="mdhcal-untrusted"><b>Not trustworthy</b> (written on request): {reasons}</div>')
    for background, label in rows:
        parts.append(
            f'<div class="row"><span class="swatch" style="background:{background}"></span>'
            f"<span>{html.escape(label)}</span></div>"
        )
    parts += [f"<div>{html.escape(line)}</div>" for line in lines]
    if notes:
        items = "".join(f"<li>{html.escape(n)}</li>" for n in notes)
        count = f"{len(notes)} note{'s' if len(notes) > 1 else ''}"
        parts.append(f'<details class="note"><summary>{count} (details)</summary><ul>{items}</ul></details>')
    return "".join(parts)


# The static page is one file: its scripts and styles are inline, its meshes and textures data: or blob: URIs.
# Nothing else may load, so no URL a mesh or a name carries is ever fetched.
STATIC_POLICY = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; media-src data: blob:; font-src data:; connect-src data: blob:; worker-src blob:; "
    "form-action 'none'; base-uri 'none'"
)


def insert_overlay(page: str, overlay: str) -> str:
    """meshcat's page with the overlay just before its ``</body>`` and :data:`STATIC_POLICY` first in its head."""
    at = page.rfind("</body>")
    if at < 0:
        raise ValueError("the meshcat page has no </body>")
    page = page[:at] + overlay + page[at:]
    head = page.find("<head>")
    if head < 0:
        raise ValueError("the meshcat page has no <head>")
    policy = f'<meta http-equiv="Content-Security-Policy" content="{STATIC_POLICY}">'
    return page[: head + 6] + policy + page[head + 6 :]


def pose_rows(pose_ids: Sequence[str], point_pose: Any, points: Any, before: Any, after: Any) -> list[dict[str, Any]]:
    """Per pose: its id and the norms of its errors before and after [mm], one per point of that pose.

    Args:
        pose_ids: (P,) ids.
        point_pose: The pose (0-based) of each point, shape (K,).
        points: Measured points [m], shape (K, 3), or None.
        before, after: Predicted points [m], shape (K, 3), or None.
    """
    rows = []
    for k, pose_id in enumerate(pose_ids):
        mine = np.asarray(point_pose) == k
        row: dict[str, Any] = {"id": pose_id, "before_mm": [], "after_mm": []}
        for key, predicted in (("before_mm", before), ("after_mm", after)):
            if points is not None and predicted is not None:
                norms = np.linalg.norm(points[mine] - predicted[mine], axis=1) * MM_PER_M
                row[key] = np.round(norms, 3).tolist()
        rows.append(row)
    return rows


def scene_legend(
    title: str,
    magnify: float,
    scale: float,
    vmax: float,
    shown: tuple[bool, bool, bool],
    notes: Sequence[str],
    rigid: bool = False,
    untrusted: Sequence[str] = (),
) -> str:
    """The legend of the scene: what each colour is, the magnifications, the residual range [mm], the notes.

    Args:
        title: Its heading.
        magnify: The factor on the corrected arm's difference from the nominal.
        scale: The factor on the error arrows.
        vmax: The residual drawn red [m].
        shown: Whether errors before, errors after and measured points are drawn.
        notes: Remarks (stand-ins for missing meshes).
        rigid: Whether the corrected arm is the full model (deflection included), with the rigid
            ``corrected.urdf`` as a layer of its own.
        untrusted: Why the calibration is not trustworthy (written anyway); ().
    """

    def css(rgb: Any, alpha: float = 1.0) -> str:
        r, g, b = (int(round(255 * c)) for c in rgb[:3])
        return f"rgba({r},{g},{b},{alpha:g})"

    difference = " (true to scale)" if magnify == 1.0 else f", its difference from the nominal \u00d7{magnify:g}"
    rows = [
        (css(GHOST_RGB, GHOST_OPACITY + 0.2), "nominal URDF (ghost)"),
        (css(ARM_RGB), f"corrected URDF{difference}"),
    ]
    if rigid:
        rows[1] = (css(ARM_RGB), f"corrected: full model at each pose's payload, deflection included{difference}")
        rows.append((css(RIGID_RGB, GHOST_OPACITY + 0.2), "rigid URDF (corrected.urdf), what a URDF-only tool draws"))
    before, after, points = shown
    if before:
        rows.append((css(BEFORE_RGB), f"error before calibration \u00d7{scale:g}"))
    if after:
        gradient = ",".join(css(c) for c in RESIDUAL_STOPS)
        label = f"point, error after \u00d7{scale:g}: residual 0\u2013{vmax * MM_PER_M:.2f} mm"
        rows.append((f"linear-gradient(90deg,{gradient})", label))
    if points:
        rows.append((css(CLOUD_RGB), "measured points of every pose"))
    return legend_html(title, rows, [], list(notes), untrusted)
