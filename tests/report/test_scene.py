"""meshcat scenes: geometry of the drawn arm and errors, a self-contained HTML file, a real Chromium render."""

from __future__ import annotations

import base64
import re
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import meshcat
import numpy as np
import pytest
import umsgpack

from mdhcal import MdhRobot, load_default_table
from mdhcal.model.urdf import table_to_urdf
from mdhcal.report import scene as viz

from ..helpers import perturbed_table

Q = np.radians([20.0, -20.0, 20.0, 0.0, 30.0, 0.0])
ARM_ORANGE = np.array([255, 102, 0])
SCENE = f"/meshcat/{viz.SCENE_PATH}"


class _Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[dict] = []

    def send(self, command: object) -> None:
        self.commands.append(command.lower())

    def last(self, kind: str, path: str) -> dict:
        found = [c for c in self.commands if c["type"] == kind and c["path"] == path]
        assert found, f"no {kind} at {path}"
        return found[-1]

    def transform(self, path: str) -> np.ndarray:
        return np.array(self.last("set_transform", path)["matrix"]).reshape(4, 4).T  # meshcat sends column-major


def _array(packed: dict) -> np.ndarray:
    """A numpy array from meshcat's packed (column-major, item-size rows) form."""
    data = np.frombuffer(packed["array"].data, dtype=np.float32 if packed["type"] == "Float32Array" else np.uint32)
    return data.reshape(-1, packed["itemSize"])


@pytest.fixture(scope="module")
def calibration() -> dict:
    """Nominal and 'calibrated' (perturbed) robots, 12 poses in front of the arm, points before and after."""
    table = load_default_table()
    rng = np.random.default_rng(7)
    nominal = MdhRobot.from_table(table, (0.0, 0.0, 0.1))
    calibrated = nominal.with_table(perturbed_table(table, rng))
    qs = rng.uniform(np.radians([-60, -30, -20, -90, -60, -90]), np.radians([60, 40, 40, 90, 60, 90]), (12, 6))
    measured = calibrated.measured_points(qs) + rng.normal(0.0, 2e-4, (12, 3))
    return {
        "nominal": nominal,
        "calibrated": calibrated,
        "measured": measured,
        "predicted_before": nominal.measured_points(qs),
        "predicted_after": calibrated.measured_points(qs),
    }


def _scene(calibration: dict, **overrides: object) -> tuple[_Recorder, float]:
    recorder = _Recorder()
    args = {k: calibration[k] for k in ("measured", "predicted_before", "predicted_after")} | overrides
    scale = viz.build_scene(
        meshcat.Visualizer(window=recorder), calibration["nominal"], calibration["calibrated"], Q, **args
    )
    return recorder, scale


def test_error_scale_is_round_and_draws_the_largest_error_at_most_0_3_m() -> None:
    assert viz.error_scale([[1e-3, 0.0, 0.0]]) == pytest.approx(300.0)
    assert viz.error_scale([[0.0, 7e-3, 0.0], [1e-3, 0.0, 0.0]]) == pytest.approx(30.0)  # 0.21 m drawn
    assert viz.error_scale([[0.0, 0.0, 0.04]]) == pytest.approx(5.0)  # 7.5 would be 0.3 m; 5 is round
    assert viz.error_scale(np.zeros((3, 3))) == 1.0
    assert viz.error_paths(300.0) == ("errors before (x300)", "errors after (x300)")


def test_residual_colors_run_green_yellow_red() -> None:
    colors = viz.residual_colors([0.0, 0.5e-3, 1e-3, 5e-3], vmax=1e-3)
    np.testing.assert_allclose(colors, [[0.0, 0.65, 0.25], [0.95, 0.8, 0.1], [0.85, 0.1, 0.1], [0.85, 0.1, 0.1]])


def test_calibrated_arm_is_drawn_at_its_fk_frames_in_urdf_colours(calibration: dict) -> None:
    recorder, _ = _scene(calibration)
    robot = calibration["calibrated"]
    # link_2's "a" cylinder runs from (0, 0, d_2) in the link_2 frame to the link_3 frame (the origin of
    # joint 3); meshcat cylinders run along their local y axis.
    drawn = recorder.transform(f"{SCENE}/calibrated/link_2/length_a")
    length = recorder.last("set_object", f"{SCENE}/calibrated/link_2/length_a")["object"]["geometries"][0]["height"]
    link_2 = robot.frame_placement(Q, "link_2")
    start = link_2[:3, 3] + robot.table.links[1].d * link_2[:3, 2]
    end = robot.frame_placement(Q, "link_3")[:3, 3]
    np.testing.assert_allclose(drawn[:3, 3] - 0.5 * length * drawn[:3, 1], start, atol=1e-9)
    np.testing.assert_allclose(drawn[:3, 3] + 0.5 * length * drawn[:3, 1], end, atol=1e-9)
    assert length == pytest.approx(robot.table.links[1].a)
    materials = {
        c["path"].split("/")[-1]: c["object"]["materials"][0]
        for c in recorder.commands
        if c["type"] == "set_object" and c["path"].startswith(f"{SCENE}/calibrated/link_2/")
    }
    assert materials["length_a"]["color"] == 0xFF6600  # arm orange (1.0, 0.4, 0.0)
    assert materials["housing"]["color"] == 0x404040  # joint dark grey (0.25, 0.25, 0.25)
    assert recorder.last("set_property", f"{SCENE}/calibrated/link_2/length_a/<object>")["value"] == 1


def test_nominal_arm_is_a_translucent_ghost_at_its_own_fk(calibration: dict) -> None:
    recorder, _ = _scene(calibration)
    nominal = calibration["nominal"]
    ghost = recorder.last("set_object", f"{SCENE}/nominal (ghost)/flange/plate")["object"]
    assert ghost["materials"][0]["opacity"] == pytest.approx(0.3)
    assert ghost["materials"][0]["transparent"] is True
    assert ghost["materials"][0]["depthWrite"] is False
    plate = table_to_urdf(nominal.table).link_map["flange"].visuals[0].geometry.cylinder
    assert ghost["geometries"][0]["radiusTop"] == pytest.approx(viz.GHOST_INFLATE * plate.radius)
    # the plate sits 10 mm behind the flange, along the flange z axis
    flange = nominal.frame_placement(Q, "flange")
    drawn = recorder.transform(f"{SCENE}/nominal (ghost)/flange/plate")
    np.testing.assert_allclose(drawn[:3, 3], flange[:3, 3] - 0.01 * flange[:3, 2], atol=1e-9)
    np.testing.assert_allclose(np.abs(drawn[:3, 1] @ flange[:3, 2]), 1.0, atol=1e-12)
    calibrated_flange = calibration["calibrated"].frame_placement(Q, "flange")[:3, 3]
    assert np.linalg.norm(calibrated_flange - flange[:3, 3]) > 5e-3  # two different arms are drawn


def test_error_arrows_end_at_the_magnified_error_and_the_path_shows_the_scale(calibration: dict) -> None:
    recorder, scale = _scene(calibration)
    before = calibration["measured"] - calibration["predicted_before"]
    assert scale == viz.error_scale(before)
    largest = scale * np.linalg.norm(before, axis=1).max()
    assert 0.15 < largest <= 0.3
    name_before, name_after = viz.error_paths(scale)
    for name, predicted in ((name_before, "predicted_before"), (name_after, "predicted_after")):
        geometry = recorder.last("set_object", f"{SCENE}/{name}")["object"]["geometries"][0]
        vertices = _array(geometry["data"]["attributes"]["position"]).reshape(12, 32, 3)
        start = calibration[predicted]
        tip = start + scale * (calibration["measured"] - start)
        np.testing.assert_allclose(vertices[:, 30], tip, atol=1e-5)  # float32 in meshcat
        np.testing.assert_allclose(vertices[:, 31], start, atol=1e-5)
    points = recorder.last("set_object", f"{SCENE}/measured points")["object"]["geometries"][0]["data"]["attributes"]
    colors = _array(points["color"]).reshape(12, -1, 3)[:, 0]
    residual = np.linalg.norm(calibration["measured"] - calibration["predicted_after"], axis=1)
    np.testing.assert_allclose(colors[np.argmax(residual)], [0.85, 0.1, 0.1], atol=1e-6)  # largest is red
    assert colors[np.argmin(residual)][1] > colors[np.argmin(residual)][0]  # smallest is greener than red


def test_an_explicit_scale_and_bad_input(calibration: dict) -> None:
    recorder, scale = _scene(calibration, scale=1000.0)
    assert scale == 1000.0
    recorder.last("set_object", f"{SCENE}/errors before (x1000)")
    viz.build_scene(meshcat.Visualizer(window=recorder), calibration["nominal"], calibration["calibrated"], Q)
    redraw = max(i for i, c in enumerate(recorder.commands) if c == {"type": "delete", "path": SCENE})
    assert not any(c["path"].startswith(f"{SCENE}/errors") for c in recorder.commands[redraw:])  # old arrows gone
    with pytest.raises(ValueError, match=r"predicted_after has shape \(3, 3\), measured has \(12, 3\)"):
        _scene(calibration, predicted_after=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="predicted_before needs the measured points"):
        _scene(calibration, measured=None, predicted_after=None)
    with pytest.raises(ValueError, match=r"expected q of shape \(6,\)"):
        viz.build_scene(meshcat.Visualizer(window=_Recorder()), calibration["nominal"], calibration["nominal"], Q[:5])


def test_a_missing_meshcat_says_how_to_install_it(calibration: dict, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "meshcat.geometry", None)  # import meshcat.geometry raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'meshcat>=0\.3\.2,<0\.4'"):
        viz.build_scene(meshcat.Visualizer(window=_Recorder()), calibration["nominal"], calibration["calibrated"], Q)


def test_open_viewer_prints_a_local_url_and_close_viewer_stops_the_server(calibration: dict, capsys) -> None:
    vis = viz.open_viewer(calibration["nominal"], calibration["calibrated"], Q)
    try:
        assert re.fullmatch(r"meshcat viewer: http://127\.0\.0\.1:\d+/static/\n", capsys.readouterr().out)
    finally:
        viz.close_viewer(vis)
    assert vis.window.server_proc.poll() is not None


def _commands_in(html: str) -> list[dict]:
    return [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r"data:application/octet-binary;base64,([^\"]+)", html)
    ]


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def test_static_html_is_self_contained_and_renders_the_arm_in_chromium(
    calibration: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_server(*args: object, **kwargs: object) -> None:
        raise AssertionError("write_static_html started a server")

    monkeypatch.setattr(viz, "start_server", no_server)
    args = {k: calibration[k] for k in ("measured", "predicted_before", "predicted_after")}
    path = viz.write_static_html(tmp_path / "scene.html", calibration["nominal"], calibration["calibrated"], Q, **args)
    html = path.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc\s*=|<link\b|<img\b|<iframe\b", html, re.IGNORECASE)
    # Only XML namespace names, and the viewer's websocket default, used by viewer.connect(), never called here.
    urls = set(re.findall(r"(?:https?|wss?)://[^\s\"'<>)]*", html))
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}`"}, urls
    assert "viewer.connect" not in html
    paths = {c["path"] for c in _commands_in(html)}
    scale = viz.error_scale(calibration["measured"] - calibration["predicted_before"])
    assert {f"{SCENE}/{name}" for name in viz.error_paths(scale)} <= paths
    assert viz.LEGEND_PATH in paths

    chromium = _chromium()
    if chromium is None:
        pytest.skip("chromium is not installed (.ci/run installs the Debian packages chromium and chromium-driver)")
    png = tmp_path / "scene.png"
    command = [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--proxy-server=127.0.0.1:9",  # a dead proxy: any network fetch would fail
        f"--user-data-dir={tmp_path / 'profile'}",
        "--virtual-time-budget=5000",
        "--window-size=800,600",
        f"--screenshot={png}",
        path.as_uri(),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=120, check=False)
    assert png.is_file(), result.stderr[-2000:]
    rgb = np.round(matplotlib.image.imread(png)[..., :3] * 255).astype(int)
    assert rgb.shape == (600, 800, 3)
    assert rgb.std() > 20.0  # not a blank canvas
    orange = np.abs(rgb - ARM_ORANGE).max(axis=-1) <= 40
    assert orange.sum() > 800, orange.sum()  # the calibrated arm, in the URDF's orange
    blue = np.abs(rgb - np.round(np.array(viz.BEFORE_RGB) * 255)).max(axis=-1) <= 60
    assert blue.sum() > 30, blue.sum()  # the error arrows before calibration
    legend = rgb[20:120, 120:340]
    assert (legend.min(axis=-1) > 235).mean() > 0.5  # the white legend box in the top left ...
    assert (legend.max(axis=-1) < 80).sum() > 50  # ... with dark text on it
