"""The static scene in headless Chromium: from its pixels, robot in frame, legend and pose control inside;
from its script, the pose control moves the arms.

The shipped arm and TIAGo (its own meshes) at 800x600 and at 600x900. The
colours are the scene's own and distinctive: the orange corrected arm, the
magenta legend border, the teal pose-control border.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal.report import scene as viz
from mdhcal.report._drawing import ARM_RGB
from mdhcal.report._scene_overlay import LEGEND_BORDER, POSE_BORDER
from mdhcal.units import MM_PER_M

from ..chromium import page_value, screenshot
from .scene_data import kr210_scene, tiago_scene

SIZES = ((800, 600), (600, 900))


def _rgb(css: str) -> np.ndarray:
    return np.array([int(css[k : k + 2], 16) for k in (1, 3, 5)])


def _near(rgb: np.ndarray, color: np.ndarray, tolerance: int) -> np.ndarray:
    return np.abs(rgb - color).max(axis=-1) <= tolerance


def _closed_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    """The bounding box (top, bottom, left, right) of mask's pixels, asserted to be a closed rectangle border."""
    rows = np.flatnonzero(mask.sum(axis=1) >= 40)  # the long horizontal runs: the top and bottom sides
    cols = np.flatnonzero(mask.sum(axis=0) >= 20)  # the long vertical runs: the left and right sides
    assert rows.size and cols.size, "no box of that colour"
    top, bottom, left, right = rows.min(), rows.max(), cols.min(), cols.max()
    # every side of the box is (almost) all border colour: a closed box, not a stray pixel or a clipped edge
    for side in (
        mask[top, left : right + 1],
        mask[bottom, left : right + 1],
        mask[top : bottom + 1, left],
        mask[top : bottom + 1, right],
    ):
        assert side.mean() > 0.8, side.mean()
    return int(top), int(bottom), int(left), int(right)


def _check(rgb: np.ndarray, min_arm_fraction: float) -> dict:
    height, width = rgb.shape[:2]
    legend = _closed_box(_near(rgb, _rgb(LEGEND_BORDER), 40))
    pose = _closed_box(_near(rgb, _rgb(POSE_BORDER), 40))
    for top, bottom, left, right in (legend, pose):  # wholly inside, not touching an edge
        assert top >= 3 and left >= 3 and bottom <= height - 4 and right <= width - 4, (top, bottom, left, right)
    assert legend[1] < pose[0], "the legend overlaps the pose control"
    # the pose control holds its slider and buttons, in the teal
    inside = _near(rgb[pose[0] + 4 : pose[1] - 3, pose[2] + 4 : pose[3] - 3], _rgb(POSE_BORDER), 40)
    assert inside.mean() > 0.03, inside.mean()
    # the corrected arm: orange pixels, away from the overlay, inside the central region, of a real size
    orange = _near(rgb, np.round(np.array(ARM_RGB) * 255), 90) & (rgb[..., 0] > 150) & (rgb[..., 2] < 90)
    for top, bottom, left, right in (legend, pose):
        orange[top : bottom + 1, left : right + 1] = False
    assert orange.mean() > min_arm_fraction, orange.mean()
    rows, cols = np.nonzero(orange)
    assert rows.min() > 0.03 * height and rows.max() < 0.97 * height, (rows.min(), rows.max())
    assert cols.min() > 0.03 * width and cols.max() < 0.97 * width, (cols.min(), cols.max())
    middle = np.array([np.median(rows) / height, np.median(cols) / width])
    assert np.all((middle > 0.2) & (middle < 0.8)), middle
    return {"legend": legend, "pose": pose, "orange": orange}


@pytest.fixture(scope="module")
def kr210_page(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("scene-pixels")
    kr210, _ = kr210_scene(work, magnify=1.0)
    return viz.write_static_html(work / "kr210.html", kr210)


@pytest.fixture(scope="module")
def tiago_page(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("tiago")
    tiago, _ = tiago_scene(work)
    return viz.write_static_html(work / "tiago.html", tiago)


# 800x600 in the README's command; 600x900 (the same page, narrow) is slow: .ci/run runs it after
KR210_SIZES = (SIZES[0], pytest.param(SIZES[1], marks=pytest.mark.slow))


@pytest.mark.parametrize("size", KR210_SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_kr210_scene_fits_the_window(kr210_page: Path, size: tuple[int, int], tmp_path: Path) -> None:
    rgb = screenshot(kr210_page, *size, tmp_path)
    found = _check(rgb, min_arm_fraction=0.004)
    # the nominal ghost, translucent blue, shows where the two arms differ (5 mm, 1 deg errors)
    blue = (rgb[..., 2] > 200) & (rgb[..., 2] - rgb[..., 0] > 70) & (rgb[..., 1] > 120)
    for top, bottom, left, right in (found["legend"], found["pose"]):
        blue[top : bottom + 1, left : right + 1] = False
    assert blue.sum() > 150, blue.sum()


@pytest.mark.slow  # over 10 s (chromium on TIAGo's meshes): .ci/run runs it after the README's command
@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_tiago_scene_fits_the_window(tiago_page: Path, size: tuple[int, int], tmp_path: Path) -> None:
    rgb = screenshot(tiago_page, *size, tmp_path, budget_ms=8000)
    found = _check(rgb, min_arm_fraction=0.03)  # TIAGo's meshes: base, torso, head, arm
    rows, cols = np.nonzero(found["orange"])
    assert rows.max() - rows.min() > 0.3 * size[1]  # a robot as tall as a third of the window at least


@pytest.mark.slow  # chromium, several screenshots (about 7 s): .ci/run runs it after the README's command
def test_the_pose_control_moves_the_arms_and_shows_the_pose(tmp_path: Path) -> None:
    scene, parts = kr210_scene(tmp_path)
    page = viz.write_static_html(tmp_path / "kr210.html", scene)
    k = next(i for i, v in enumerate(scene.corrected.visuals) if v.link == "link_4")
    path = f"/meshcat/{viz.SCENE_PATH}/corrected/{k:03d} link_4"
    body = (
        'document.getElementById("mdhcal-next").click(); document.getElementById("mdhcal-next").click();'
        f" var node = viewer.scene_tree.find({json.dumps(path.split('/')[1:])}).object; node.updateMatrix();"
        " var shown = [];"
        f' viewer.scene_tree.find(["meshcat", "{viz.SCENE_PATH}", "{viz.POSES_PATH}"]).object.children'
        ".forEach(function (c) { if (c.visible) { shown.push(c.name); } });"
        ' return {slider: document.getElementById("mdhcal-pose-slider").value,'
        " matrix: Array.from(node.matrix.elements),"
        ' text: document.getElementById("mdhcal-pose-text").textContent, shown: shown.length};'
    )
    value = page_value(page, 800, 600, tmp_path, body)
    now = scene.start + 2
    assert value["slider"] == str(now)
    assert value["text"].startswith(f"pose {now + 1} / 12: {scene.pose_ids[now]}")
    before = np.linalg.norm(parts["measured"][now] - parts["predicted_before"][now]) * MM_PER_M
    assert f"error before {before:.2f} mm" in value["text"]
    # link_4's cylinder where the corrected URDF puts it at that pose (its cylinder turned from y to z)
    y_to_z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    expected = scene.corrected.placements[now, k] @ y_to_z
    np.testing.assert_allclose(np.array(value["matrix"]).reshape(4, 4).T, expected, atol=1e-5)
    assert value["shown"] == 1  # that pose's points and arrows only
