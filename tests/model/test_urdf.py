"""MD-H table -> URDF (yourdfpy): committed file, origins, round trips."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh.transformations
import yourdfpy

from mdhcal import MdhRobot, MdhTable
from mdhcal.exceptions import ModelError
from mdhcal.model.rotations import rpy_to_matrix, transform_from_xyz_rpy
from mdhcal.model.urdf import apply_table, load_urdf, set_target_offset, table_to_urdf, urdf_to_string, write_urdf
from mdhcal.model.urdf_layout import table_urdf_text

from ..helpers import ROOT, perturbed_table, random_configurations


def test_committed_urdf_is_regenerated_from_the_table(table: MdhTable) -> None:
    committed = (ROOT / "urdf" / "kr210_r2700.urdf").read_text(encoding="utf-8")
    assert committed == urdf_to_string(table_to_urdf(table)), "run scripts/make_urdf.py"


def test_frames_and_names(table: MdhTable) -> None:
    urdf = load_urdf(ROOT / "urdf" / "kr210_r2700.urdf")
    assert set(urdf.link_map) == {"base_link", *(f"link_{i}" for i in range(1, 7)), "flange", "smr"}
    assert urdf.actuated_joint_names == [f"joint_{i}" for i in range(1, 7)]
    for link in table.links:
        limit = urdf.joint_map[link.joint_name].limit
        assert (limit.lower, limit.upper) == (link.q_min, link.q_max)
    assert urdf.link_map["link_2"].inertial.mass == 170.0


def test_joint_origins_hold_the_mdh_transforms_with_beta(table: MdhTable, rng, tmp_path) -> None:
    perturbed = perturbed_table(table, rng, beta_links=(1, 2, 4, 6))
    path = tmp_path / "p.urdf"
    write_urdf(table_to_urdf(perturbed), path)
    urdf = load_urdf(path)  # parsed back from rpy text
    names = [*perturbed.joint_names[1:], "flange_joint"]
    for link, name in zip(perturbed.links, names):
        np.testing.assert_allclose(urdf.joint_map[name].origin, link.transform(0.0), atol=1e-12)


def test_yourdfpy_forward_kinematics_matches_mdh_product(table: MdhTable, rng, tmp_path) -> None:
    perturbed = perturbed_table(table, rng)
    path = tmp_path / "p.urdf"
    write_urdf(table_to_urdf(perturbed, target_offset=(0.06, 0.04, 0.1)), path)
    urdf = yourdfpy.URDF.load(str(path), load_meshes=False)
    for q in random_configurations(perturbed, rng, 50):
        urdf.update_cfg(q)
        expected = perturbed.flange_transform(q)
        np.testing.assert_allclose(urdf.get_transform("flange", "base_link"), expected, atol=1e-9)
        smr = urdf.get_transform("smr", "base_link")[:3, 3]
        np.testing.assert_allclose(smr, expected[:3, :3] @ [0.06, 0.04, 0.1] + expected[:3, 3], atol=1e-9)


def test_apply_table_changes_only_joint_origins(table: MdhTable, rng) -> None:
    nominal = table_to_urdf(table)
    perturbed = perturbed_table(table, rng)
    corrected = apply_table(nominal, perturbed)
    assert [link.name for link in corrected.robot.links] == [link.name for link in nominal.robot.links]
    for before, after in zip(nominal.robot.links, corrected.robot.links):
        assert before == after  # inertias and visuals kept
    for before, after in zip(nominal.robot.joints, corrected.robot.joints):
        assert (before.name, before.type, before.parent, before.child) == (
            after.name,
            after.type,
            after.parent,
            after.child,
        )
        assert before.limit == after.limit
    np.testing.assert_allclose(corrected.joint_map["joint_3"].origin, perturbed.links[1].transform(0.0), atol=1e-15)
    # the URDF it would write from scratch has the same origins
    fresh = table_to_urdf(perturbed)
    for joint in fresh.robot.joints:
        np.testing.assert_allclose(corrected.joint_map[joint.name].origin, joint.origin, atol=1e-15)


def _odd_table(table: MdhTable, rng) -> MdhTable:
    """A perturbed table with a prismatic first joint, a base, and a tool that puts the flange at pitch ~90 deg.

    There the textbook rpy of the flange origin (yourdfpy's) is far off, and the writers must use an accurate one.
    """
    links = list(perturbed_table(table, rng).links)
    links[0] = replace(links[0], joint_type="prismatic", q_min=-0.5, q_max=0.5)
    base = transform_from_xyz_rpy([0.1, -0.2, 0.3], [0.3, -0.2, 0.1])
    flange = transform_from_xyz_rpy([0.01, 0.02, 0.25], [0.4, np.pi / 2 - 1e-15, -0.7])
    tool = np.linalg.inv(links[-1].transform(0.0)) @ flange
    return replace(table, links=tuple(links), base=base, tool=tool)


def test_urdf_text_without_yourdfpy_is_the_yourdfpy_text(table: MdhTable, rng) -> None:
    assert table_urdf_text(table) == urdf_to_string(table_to_urdf(table))
    for candidate in (perturbed_table(table, rng), _odd_table(table, rng)):
        offset = rng.normal(0.0, 0.1, 3)
        assert table_urdf_text(candidate, offset) == urdf_to_string(table_to_urdf(candidate, offset))
        errors = perturbed_table(candidate, rng)  # the nominal's looks, the perturbed origins
        corrected = set_target_offset(apply_table(table_to_urdf(candidate), errors), offset)
        assert table_urdf_text(errors, offset, nominal=candidate) == urdf_to_string(corrected)


def test_urdf_text_near_pitch_90_deg_rebuilds_the_flange(table: MdhTable, rng, tmp_path) -> None:
    odd = _odd_table(table, rng)
    expected = odd.transform_flange_to_link_n()
    textbook = rpy_to_matrix(trimesh.transformations.euler_from_matrix(expected))
    assert np.abs(textbook - expected[:3, :3]).max() > 1e-6  # the case the accurate rpy is for
    path = tmp_path / "odd.urdf"
    path.write_text(table_urdf_text(odd), encoding="utf-8")
    urdf = load_urdf(path)  # parsed back from rpy text
    np.testing.assert_allclose(urdf.joint_map["flange_joint"].origin, expected, atol=1e-12)
    np.testing.assert_allclose(urdf.joint_map[odd.joint_names[0]].origin, odd.transform_frame0_to_base, atol=1e-15)
    assert urdf.joint_map[odd.joint_names[0]].type == "prismatic"


def test_urdf_text_refuses_other_joints_than_the_nominal(table: MdhTable, rng) -> None:
    odd = _odd_table(table, rng)
    with pytest.raises(ModelError, match="differ from the nominal"):
        table_urdf_text(odd, nominal=table)
    renamed = replace(table, links=(replace(table.links[0], joint_name="smr_joint"), *table.links[1:]))
    with pytest.raises(ModelError, match="reserved"):
        table_urdf_text(renamed)


def test_a_continuous_joint_is_written_continuous_and_turns_past_180_deg(table: MdhTable, rng, tmp_path) -> None:
    links = list(perturbed_table(table, rng).links)
    links[0] = replace(links[0], q_min=-np.inf, q_max=np.inf)  # joint_1 without limits
    continuous = replace(table, links=tuple(links))
    text = table_urdf_text(continuous)
    assert text == urdf_to_string(table_to_urdf(continuous))  # lxml and yourdfpy write the same
    path = tmp_path / "continuous.urdf"
    path.write_text(text, encoding="utf-8")
    joint = load_urdf(path).joint_map["joint_1"]
    assert joint.type == "continuous" and (joint.limit.lower, joint.limit.upper) == (None, None)
    assert joint.limit.effort == links[0].effort
    robot = MdhRobot.from_table(continuous)  # one angle per joint, as every other joint
    assert robot.nq == 6
    q = random_configurations(table, rng, 5)
    q[:, 0] = np.radians([182.6, -270.0, 359.0, -181.0, 725.0])
    expected = np.array([continuous.flange_transform(qk) for qk in q])  # the plain numpy product
    np.testing.assert_allclose(robot.flange_poses(q), expected, atol=1e-12)
