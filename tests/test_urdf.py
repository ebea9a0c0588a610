"""MD-H table -> URDF (yourdfpy): committed file, origins, round trips."""

from __future__ import annotations

import numpy as np
import yourdfpy

from mdhcal import MdhTable
from mdhcal.model.urdf import apply_table, load_urdf, table_to_urdf, urdf_to_string, write_urdf

from .helpers import ROOT, perturbed_table, random_configurations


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
