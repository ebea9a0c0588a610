"""Any robot: the UR10 and the Panda of example-robot-data drawn from their URDF files with their own meshes."""

from __future__ import annotations

import meshcat
import numpy as np
import pytest

from mdhcal import MdhRobot
from mdhcal.model.extract import extract_mdh
from mdhcal.model.packages import find_package_dirs, installed_robot_dirs
from mdhcal.model.visuals import load_visuals
from mdhcal.report import scene as viz

from .scene_data import Recorder, overlay_data

ROBOTS = {
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_hand"),
}


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_robot_is_drawn_with_its_own_meshes_and_the_floor_under_its_base(name: str) -> None:
    robots = [d for d in installed_robot_dirs() if (d / ROBOTS[name][0]).is_file()]
    if not robots:
        pytest.skip("example-robot-data is not installed")
    path, base, tip = robots[0] / ROBOTS[name][0], *ROBOTS[name][1:]
    table = extract_mdh(path, base, tip).table
    qs = np.random.default_rng(0).uniform(
        np.maximum(table.lower_limits, -2), np.minimum(table.upper_limits, 2), (5, table.n_joints)
    )
    visuals = load_visuals(path, table.joint_names, base, find_package_dirs([], {}))
    assert visuals.notes == () and {v.kind for v in visuals.visuals} == {"mesh"}
    arm = viz.SceneArm(visuals.visuals, visuals.placements(qs))
    points = MdhRobot.from_table(table).measured_points(qs)
    scene = viz.Scene(name, arm, arm, tuple(f"P{k}" for k in range(5)), np.arange(5), points, points + 1e-3)
    recorder = Recorder()
    _, overlay = viz.build_scene(meshcat.Visualizer(window=recorder), scene)
    for k, visual in enumerate(visuals.visuals):
        command = recorder.last("set_object", f"/meshcat/{viz.SCENE_PATH}/corrected/{k:03d} {visual.link}")
        geometry = command["object"]["geometries"][0]
        assert geometry["type"] == "_meshfile" and geometry["format"] == visual.mesh_path.suffix[1:].lower()
    # the floor: a grid at the bottom of the fixed visuals (the base, which stands at z >= 0 here)
    floor = recorder.last("set_object", f"/meshcat/{viz.SCENE_PATH}/floor")["object"]["geometries"][0]
    heights = np.frombuffer(floor["data"]["attributes"]["position"]["array"].data, np.float32).reshape(-1, 3)[:, 2]
    assert np.ptp(heights) == 0.0 and -0.05 < heights[0] <= 0.01
    # the camera frames the arm at every pose and the points
    corners = np.array(overlay_data(overlay)["camera"]["corners"])
    span = corners.max(axis=0) - corners.min(axis=0)
    assert np.all(span >= np.ptp(points, axis=0) - 1e-9)
