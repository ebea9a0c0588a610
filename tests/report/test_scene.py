"""meshcat scenes: the URDF files' visuals at every pose, points and errors per pose, the overlay, the files.

The arms' placements are checked against :class:`mdhcal.MdhRobot`'s forward
kinematics (independent of the visuals' Pinocchio model); meshes against the
bytes of the file; the overlay's pose data against plain numpy norms.
"""

from __future__ import annotations

import base64
import re
import struct
import sys
import urllib.request
from pathlib import Path

import meshcat
import numpy as np
import pytest
import umsgpack
import yourdfpy

from mdhcal.model.urdf_layout import BASE_LINK
from mdhcal.model.visuals import load_visuals
from mdhcal.report import scene as viz
from mdhcal.report._scene_overlay import OVERLAY_MARK
from mdhcal.units import MM_PER_M

from .scene_data import Recorder, kr210_scene, overlay_data

SCENE = f"/meshcat/{viz.SCENE_PATH}"


def _array(packed: dict) -> np.ndarray:
    """A numpy array from meshcat's packed (column-major, item-size rows) form."""
    data = np.frombuffer(packed["array"].data, dtype=np.float32 if packed["type"] == "Float32Array" else np.uint32)
    return data.reshape(-1, packed["itemSize"])


@pytest.fixture(scope="module")
def kr210(tmp_path_factory) -> tuple[viz.Scene, dict]:
    return kr210_scene(tmp_path_factory.mktemp("kr210"))


def _draw(scene: viz.Scene, **options) -> tuple[Recorder, float, str]:
    recorder = Recorder()
    scale, overlay = viz.build_scene(meshcat.Visualizer(window=recorder), scene, **options)
    return recorder, scale, overlay


def _node(scene: viz.Scene, arm: str, index: int) -> str:
    visual = getattr(scene, arm).visuals[index]
    return f"{SCENE}/{arm}/{index:03d} {visual.link}"


def _length_a(scene: viz.Scene) -> int:
    """The index of link_2's cylinder along a_2 (the URDF's 'length_a' of link_2)."""
    return next(k for k, v in enumerate(scene.corrected.visuals) if v.link == "link_2" and v.size[1] > 1.0)


def test_error_scale_is_round_and_draws_the_largest_error_at_most_0_3_m() -> None:
    assert viz.error_scale([[1e-3, 0.0, 0.0]]) == pytest.approx(300.0)
    assert viz.error_scale([[0.0, 7e-3, 0.0], [1e-3, 0.0, 0.0]]) == pytest.approx(30.0)  # 0.21 m drawn
    assert viz.error_scale([[0.0, 0.0, 0.04]]) == pytest.approx(5.0)  # 7.5 would be 0.3 m; 5 is round
    assert viz.error_scale(np.zeros((3, 3))) == 1.0


def test_residual_colors_run_green_yellow_red() -> None:
    colors = viz.residual_colors([0.0, 0.5e-3, 1e-3, 5e-3], vmax=1e-3)
    np.testing.assert_allclose(colors, [[0.0, 0.65, 0.25], [0.95, 0.8, 0.1], [0.85, 0.1, 0.1], [0.85, 0.1, 0.1]])


def test_corrected_arm_is_the_corrected_urdf_at_its_fk_at_the_start_pose_and_every_pose(kr210) -> None:
    scene, parts = kr210
    recorder, _, overlay = _draw(scene)
    robot, k = parts["corrected"], _length_a(scene)
    q = parts["q"][scene.start]
    # link_2's a cylinder at the corrected FK frame of link_2 (MdhRobot), at its origin in the corrected
    # URDF file (read by yourdfpy); meshcat cylinders run along their local y axis, URDF ones along z.
    origin = yourdfpy.URDF.load(str(parts["visuals"][1].source)).link_map["link_2"].visuals[1].origin
    y_to_z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    drawn = recorder.transform(_node(scene, "corrected", k))
    np.testing.assert_allclose(drawn, robot.frame_placement(q, "link_2") @ origin @ y_to_z, atol=1e-9)
    geometry = recorder.last("set_object", _node(scene, "corrected", k))["object"]["geometries"][0]
    assert geometry["height"] == pytest.approx(scene.corrected.visuals[k].size[1])
    material = recorder.last("set_object", _node(scene, "corrected", k))["object"]["materials"][0]
    assert material["color"] == 0xFF6600 and material.get("transparent") is not True  # opaque orange
    # the overlay moves it to every other pose: its matrix there starts and ends where FK says
    data = overlay_data(overlay)
    corrected = next(a for a in data["arms"] if a["paths"][0].startswith(f"{SCENE}/corrected/"))
    v = corrected["paths"].index(_node(scene, "corrected", k))
    for p in (0, len(parts["q"]) - 1):
        matrix = np.array(corrected["matrices"][p][v]).reshape(4, 4).T
        np.testing.assert_allclose(matrix, robot.frame_placement(parts["q"][p], "link_2") @ origin @ y_to_z, atol=2e-6)
    assert _node(scene, "corrected", 0) not in corrected["paths"]  # the base does not move: not sent per pose


def test_nominal_ghost_is_translucent_shrunk_and_at_the_nominal_fk(kr210) -> None:
    scene, parts = kr210
    recorder, _, _ = _draw(scene)
    flange = next(k for k, v in enumerate(scene.nominal.visuals) if v.link == "flange")
    ghost = recorder.last("set_object", _node(scene, "nominal", flange))["object"]
    assert ghost["materials"][0]["opacity"] == pytest.approx(viz.GHOST_OPACITY)
    assert ghost["materials"][0]["transparent"] is True and ghost["materials"][0]["depthWrite"] is False
    # the plate sits 10 mm behind the flange, along the flange z axis; 2 % thinner than the URDF's
    nominal = parts["nominal"]
    placement = nominal.frame_placement(parts["q"][scene.start], "flange")
    drawn = recorder.transform(_node(scene, "nominal", flange))
    np.testing.assert_allclose(drawn[:3, 3], placement[:3, 3] - 0.01 * placement[:3, 2], atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(drawn[:3, 1]), 0.98, atol=1e-12)
    assert ghost["geometries"][0]["radiusTop"] == pytest.approx(scene.nominal.visuals[flange].size[0])
    # the base is the same in both arms at every pose: no ghost inside it
    assert _node(scene, "nominal", 0) not in recorder.paths("set_object", f"{SCENE}/nominal/")
    corrected_flange = parts["corrected"].frame_placement(parts["q"][scene.start], "flange")[:3, 3]
    assert np.linalg.norm(corrected_flange - placement[:3, 3]) > 5e-3  # two different arms are drawn


def test_each_pose_has_its_points_arrows_and_errors_in_mm(kr210) -> None:
    scene, parts = kr210
    recorder, scale, overlay = _draw(scene)
    before = parts["measured"] - parts["predicted_before"]
    assert scale == viz.error_scale(before)
    data = overlay_data(overlay)
    assert data["start"] == scene.start and [p["id"] for p in data["poses"]] == list(scene.pose_ids)
    for k, pose in enumerate(data["poses"]):
        np.testing.assert_allclose(pose["before_mm"], [np.linalg.norm(before[k]) * MM_PER_M], atol=1e-3)
        after = np.linalg.norm(parts["measured"][k] - parts["predicted_after"][k]) * MM_PER_M
        np.testing.assert_allclose(pose["after_mm"], [after], atol=1e-3)
    k = 5
    node = f"{SCENE}/{viz.POSES_PATH}/{k:04d}"
    assert data["point_paths"][k] == node
    # one mesh per pose: its sphere (117 vertices), its arrow before, its arrow after (32 vertices each)
    attributes = recorder.last("set_object", node)["object"]["geometries"][0]["data"]["attributes"]
    vertices = _array(attributes["position"])
    assert vertices.shape == (117 + 2 * 32, 3)
    middle = 0.5 * (vertices[:117].min(axis=0) + vertices[:117].max(axis=0))
    np.testing.assert_allclose(middle, parts["measured"][k], atol=1e-5)  # a sphere around the point
    for at, predicted in ((117, "predicted_before"), (117 + 32, "predicted_after")):
        start = parts[predicted][k]
        np.testing.assert_allclose(vertices[at + 30], start + scale * (parts["measured"][k] - start), atol=1e-5)
        np.testing.assert_allclose(vertices[at + 31], start, atol=1e-5)
    visible = {
        c["path"]: c["value"]
        for c in recorder.commands
        if c["type"] == "set_property"
        and c["property"] == "visible"
        and c["path"].startswith(f"{SCENE}/{viz.POSES_PATH}/")
    }
    assert [path for path, shown in visible.items() if shown] == [data["point_paths"][scene.start]]
    # the colour of each pose's points: its residual after, the largest red
    residual = np.linalg.norm(parts["measured"] - parts["predicted_after"], axis=1)
    worst = f"{SCENE}/{viz.POSES_PATH}/{int(np.argmax(residual)):04d}"
    colors = _array(recorder.last("set_object", worst)["object"]["geometries"][0]["data"]["attributes"]["color"])
    np.testing.assert_allclose(colors[0], [0.85, 0.1, 0.1], atol=1e-6)


def test_legend_says_what_is_magnified_and_lists_the_notes(kr210) -> None:
    scene, _ = kr210
    from dataclasses import replace

    _, scale, overlay = _draw(replace(scene, magnify=20.0, notes=("link_6: mesh a.ply not found: drawn as a box",)))
    assert f"error before calibration \u00d7{scale:g}" in overlay
    assert "difference from the nominal \u00d720" in overlay
    assert "<summary>1 note (details)</summary>" in overlay and "a.ply not found" in overlay
    _, _, overlay = _draw(scene)
    assert "corrected URDF (true to scale)" in overlay and "<details" not in overlay


def test_a_mesh_is_embedded_as_its_bytes_with_its_scale(tmp_path: Path) -> None:
    triangles = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 0], [0, 1, 0], [0, 0, 1]]], dtype=np.float32)
    stl = b"\0" * 80 + struct.pack("<I", len(triangles))
    stl += b"".join(struct.pack("<3f", 0, 0, 1) + t.tobytes() + b"\0\0" for t in triangles)
    (tmp_path / "part.stl").write_bytes(stl)
    (tmp_path / "one.urdf").write_text(
        '<robot name="one"><link name="base_link"><visual><origin xyz="0.1 0 0"/><geometry>'
        '<mesh filename="part.stl" scale="0.5 0.5 2"/></geometry></visual></link><link name="link_1"/>'
        '<joint name="j1" type="revolute"><parent link="base_link"/><child link="link_1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
    )
    visuals = load_visuals(tmp_path / "one.urdf", ("j1",), BASE_LINK)
    placements = visuals.placements(np.zeros(1))[None]
    arm = viz.SceneArm(visuals.visuals, placements)
    scene = viz.Scene("one", arm, arm, ("home",), np.zeros(0, dtype=np.int64))
    recorder, _, _ = _draw(scene)
    command = recorder.last("set_object", f"{SCENE}/corrected/000 base_link")["object"]
    geometry = command["geometries"][0]
    assert geometry["type"] == "_meshfile" and geometry["format"] == "stl"
    assert bytes(geometry["data"].data) == stl
    drawn = recorder.transform(f"{SCENE}/corrected/000 base_link")
    np.testing.assert_allclose(drawn, np.diag([0.5, 0.5, 2.0, 1.0]) + np.array([[0, 0, 0, 0.1]] + [[0] * 4] * 3))


def test_bad_input_is_refused(kr210) -> None:
    scene, _ = kr210
    from dataclasses import replace

    with pytest.raises(ValueError, match=r"predicted_after has shape \(3, 3\), measured has \(12, 3\)"):
        _draw(replace(scene, predicted_after=np.zeros((3, 3))))
    with pytest.raises(ValueError, match="predicted_before needs the measured points"):
        _draw(replace(scene, measured=None, predicted_after=None))
    with pytest.raises(ValueError, match=r"nominal placements have shape \(3, 14, 4, 4\), expected \(12, V, 4, 4\)"):
        _draw(replace(scene, nominal=viz.SceneArm(scene.nominal.visuals, scene.nominal.placements[:3])))
    with pytest.raises(ValueError, match="start pose 12 is not one of the 12 poses"):
        _draw(replace(scene, start=12))
    with pytest.raises(ValueError, match="scale must be positive"):
        _draw(scene, scale=0.0)


def test_a_missing_meshcat_says_how_to_install_it(kr210, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "meshcat.geometry", None)  # import meshcat.geometry raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'meshcat>=0\.3\.2,<0\.4'"):
        viz.build_scene(meshcat.Visualizer(window=Recorder()), kr210[0])


def test_open_viewer_serves_the_page_with_its_overlay_on_this_machine_only(kr210, capsys) -> None:
    vis = viz.open_viewer(kr210[0])
    try:
        url = capsys.readouterr().out
        assert re.fullmatch(r"meshcat viewer: http://127\.0\.0\.1:\d+/static/\n", url)
        with urllib.request.urlopen(url.split(": ", 1)[1].strip(), timeout=10) as response:  # noqa: S310 (local)
            page = response.read().decode("utf-8")
        assert OVERLAY_MARK in page and 'id="mdhcal-pose-slider"' in page and "main.min.js" in page
        assert page.index(OVERLAY_MARK) < page.rindex("</body>")
    finally:
        viz.close_viewer(vis)
    assert vis.window.server_proc.poll() is not None
    assert not vis.window.overlay_file.exists()


def _commands_in(html: str) -> list[dict]:
    return [
        umsgpack.unpackb(base64.b64decode(b))
        for b in re.findall(r"data:application/octet-binary;base64,([^\"]+)", html)
    ]


def test_static_html_is_self_contained_with_the_overlay(kr210, tmp_path: Path, monkeypatch) -> None:
    def no_server(*args: object, **kwargs: object) -> None:
        raise AssertionError("write_static_html started a server")

    monkeypatch.setattr(viz, "start_server", no_server)
    path = viz.write_static_html(tmp_path / "scene.html", kr210[0])
    html = path.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc\s*=|<link\b|<img\b|<iframe\b", html, re.IGNORECASE)
    # Only XML namespace names, and the viewer's websocket default, used by viewer.connect(), never called here.
    urls = set(re.findall(r"(?:https?|wss?)://[^\s\"'<>)]*", html))
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}`"}, urls
    assert "viewer.connect" not in html
    paths = {c["path"] for c in _commands_in(html)}
    assert {f"{SCENE}/{viz.POSES_PATH}/{k:04d}" for k in range(12)} <= paths
    assert html.index(OVERLAY_MARK) > html.index("new MeshCat.Viewer")  # after the scene is built
    assert len(overlay_data(html)["poses"]) == 12
