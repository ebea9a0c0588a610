"""Test harness: meshcat scenes of the shipped arm (generated URDFs) and of TIAGo (its own URDF and meshes).

Both draw a nominal URDF file and a corrected one (random MD-H errors of
``tests.helpers.perturbed_table``) through :func:`mdhcal.model.visuals.load_visuals`,
at a set of poses, with points predicted by :class:`mdhcal.MdhRobot` (plain FK,
independent of the scene): measured = corrected + noise.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhRobot, load_default_table
from mdhcal.model.packages import find_package_dirs, installed_robot_dirs
from mdhcal.model.urdf_layout import BASE_LINK, table_urdf_text
from mdhcal.model.visuals import load_visuals
from mdhcal.report.scene import Scene, SceneArm

from .. import tiago as tiago_data
from ..helpers import perturbed_table

KR210_OFFSET = (0.0, 0.0, 0.1)  # [m] the measured point on the flange


def kr210_urdfs(work: Path, seed: int = 7) -> tuple[MdhRobot, MdhRobot, Path, Path]:
    """Nominal and corrected robots of the shipped arm and their generated URDF files in ``work``."""
    table = load_default_table()
    nominal = MdhRobot.from_table(table, KR210_OFFSET)
    corrected = nominal.with_table(perturbed_table(table, np.random.default_rng(seed)))
    files = work / "nominal.urdf", work / "corrected.urdf"
    files[0].write_text(table_urdf_text(table, KR210_OFFSET), encoding="utf-8")
    files[1].write_text(table_urdf_text(corrected.table, KR210_OFFSET, nominal=table), encoding="utf-8")
    return nominal, corrected, *files


def kr210_poses(n: int = 12, seed: int = 7) -> np.ndarray:
    """n joint configurations in front of the arm [rad], shape (n, 6)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(np.radians([-60, -30, -20, -90, -60, -90]), np.radians([60, 40, 40, 90, 60, 90]), (n, 6))


def kr210_scene(work: Path, n: int = 12, start: int = 3, magnify: float = 1.0) -> tuple[Scene, dict]:
    """The scene of the shipped arm at n poses, and what it was made of (robots, files, q, points)."""
    nominal, corrected, nominal_file, corrected_file = kr210_urdfs(work)
    qs = kr210_poses(n)
    arms = [load_visuals(f, nominal.table.joint_names, BASE_LINK) for f in (nominal_file, corrected_file)]
    measured = corrected.measured_points(qs) + np.random.default_rng(1).normal(0.0, 2e-4, (n, 3))
    parts = {
        "nominal": nominal,
        "corrected": corrected,
        "q": qs,
        "visuals": arms,
        "measured": measured,
        "predicted_before": nominal.measured_points(qs),
        "predicted_after": corrected.measured_points(qs),
    }
    placements = [arm.placements(qs) for arm in arms]
    if magnify != 1.0:
        from mdhcal.model.visuals import magnified_placements

        placements[1] = magnified_placements(placements[0], placements[1], magnify)
    scene = Scene(
        title=nominal.table.name,
        nominal=SceneArm(arms[0].visuals, placements[0]),
        corrected=SceneArm(arms[1].visuals, placements[1]),
        pose_ids=tuple(f"P{k + 1:03d}" for k in range(n)),
        point_pose=np.arange(n),
        measured=measured,
        predicted_before=parts["predicted_before"],
        predicted_after=parts["predicted_after"],
        start=start,
        magnify=magnify,
    )
    return scene, parts


def tiago_package_dir(work: Path) -> Path:
    """A package folder with ``pmb2_description/meshes``: example-robot-data's TIAGo base meshes (skips without)."""
    robots = [d for d in installed_robot_dirs() if (d / "tiago_description" / "meshes" / "pmb2").is_dir()]
    if not robots:
        pytest.skip("example-robot-data (TIAGo's meshes) is not installed")
    folder = work / "packages"
    (folder / "pmb2_description").mkdir(parents=True, exist_ok=True)
    link = folder / "pmb2_description" / "meshes"
    if not link.exists():
        link.symlink_to(robots[0] / "tiago_description" / "meshes" / "pmb2", target_is_directory=True)
    return folder


def tiago_scene(work: Path, n: int = 12) -> tuple[Scene, dict]:
    """TIAGo's URDF (nominal) and a corrected copy at n poses of the 11-30 set, with its own meshes."""
    if not tiago_data.available():
        pytest.skip(f"TIAGo data not found in {tiago_data.DATA}")
    from mdhcal.model.urdf_correction import corrected_urdf_xml

    extraction, nominal, train, _ = tiago_data.load(work)
    corrected = nominal.with_table(perturbed_table(nominal.table, np.random.default_rng(3), beta_links=()))
    corrected_file = work / "tiago_corrected.urdf"
    corrected_file.write_text(corrected_urdf_xml(tiago_data.DATA / tiago_data.URDF, extraction, corrected.table))
    packages = find_package_dirs([tiago_package_dir(work)], {})
    names, base = nominal.table.joint_names, tiago_data.BASE_FRAME
    arms = [
        load_visuals(tiago_data.DATA / tiago_data.URDF, names, base, packages),
        load_visuals(corrected_file, names, base, packages, mesh_dir=tiago_data.DATA),
    ]
    qs = train.q[:n]
    measured = corrected.measured_points(qs) + np.random.default_rng(2).normal(0.0, 5e-4, (n, 3))
    scene = Scene(
        title="TIAGo",
        nominal=SceneArm(arms[0].visuals, arms[0].placements(qs)),
        corrected=SceneArm(arms[1].visuals, arms[1].placements(qs)),
        pose_ids=train.pose_ids[:n],
        point_pose=np.arange(n),
        measured=measured,
        predicted_before=nominal.measured_points(qs),
        predicted_after=corrected.measured_points(qs),
        start=2,
        notes=arms[1].notes,
    )
    return scene, {"visuals": arms, "q": qs}


class Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[dict] = []

    def send(self, command: object) -> None:
        self.commands.append(command.lower())

    def last(self, kind: str, path: str) -> dict:
        found = [c for c in self.commands if c["type"] == kind and c["path"] == path]
        assert found, f"no {kind} at {path}"
        return found[-1]

    def paths(self, kind: str, prefix: str) -> set[str]:
        return {c["path"] for c in self.commands if c["type"] == kind and c["path"].startswith(prefix)}

    def transform(self, path: str) -> np.ndarray:
        return np.array(self.last("set_transform", path)["matrix"]).reshape(4, 4).T  # meshcat sends column-major


def overlay_data(overlay: str) -> dict:
    """The scene data (poses, errors, camera) that the overlay page carries as JSON."""
    found = re.search(r'<script type="application/json" id="mdhcal-scene-data">(.*?)</script>', overlay, re.S)
    assert found
    return json.loads(found.group(1).replace("<\\/", "</"))
