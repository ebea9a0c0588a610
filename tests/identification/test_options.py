"""IdentificationOptions: one frozen type for the problem, and the joint checks where the problem is built."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mdhcal import MdhRobot, load_default_table
from mdhcal.exceptions import OptionsError
from mdhcal.identification import IdentificationOptions, build_identification_problem
from mdhcal.simulation import sample_poses, simulate_measurements

OFFSET = np.array([[0.060, 0.040, 0.100]])  # [m]


@pytest.fixture(scope="module")
def arm():
    table = load_default_table()
    robot = MdhRobot.from_table(table, OFFSET[0])
    rng = np.random.default_rng(8)
    data = simulate_measurements(robot, sample_poses(table, 12, rng), rng, payload_kg=np.array([0.0, 210.0] * 6))
    return robot, data


def test_the_options_type_and_the_keywords_build_the_same_problem(arm) -> None:
    robot, data = arm
    options = IdentificationOptions(target_offsets=OFFSET, gravity=(2, 3), scale=(1,))
    by_type = build_identification_problem(robot, data, None, options)
    by_keywords = build_identification_problem(robot, data, target_offsets=OFFSET, gravity=(2, 3), scale=(1,))
    assert by_type.parameters.names == by_keywords.parameters.names
    assert {"g2_pm", "g3_pm", "s1"} <= set(by_type.parameters.names)
    np.testing.assert_array_equal(by_type.joint_terms, by_keywords.joint_terms)
    assert options.rigid().gravity == () and options.but(frame="base").gravity == (2, 3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.gravity = (2,)


def test_joint_options_are_checked_against_the_model(arm) -> None:
    robot, data = arm
    with pytest.raises(OptionsError, match="joint 9 does not exist"):
        build_identification_problem(robot, data, gravity=(9,))
    with pytest.raises(OptionsError, match="joint 3 is also in compliance"):
        build_identification_problem(robot, data, gravity=(2, 3), compliance=(3,))
    links = list(robot.table.links)
    links[2] = dataclasses.replace(links[2], joint_type="prismatic", q_min=-0.5, q_max=0.5)
    sliding = MdhRobot.from_table(dataclasses.replace(robot.table, links=tuple(links)), OFFSET[0])
    with pytest.raises(OptionsError, match="joint 3 .* is prismatic") as caught:
        build_identification_problem(sliding, data, gravity=(2, 3))
    assert caught.value.option == "gravity"
    with pytest.raises(OptionsError, match="joint 1 carries no gravity torque in any pose"):
        build_identification_problem(robot, data, gravity=(1, 2))
