"""Trust: the generic rank, the arm's reach, the checks of measured points and the findings of a result."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.identification.trust import (
    BAD_ROW,
    FRAME,
    UNITS,
    check_points,
    generic_rank,
    joint_spread,
    reach,
    still_joints,
)
from mdhcal.simulation import in_tracker_frame, sample_poses, simulate_measurements, tracker_transform, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


@pytest.fixture(scope="module")
def measured(table: MdhTable):
    rng = np.random.default_rng(4)
    true = MdhRobot.from_table(true_table(table)[0], OFFSET[0])
    return simulate_measurements(true, sample_poses(table, 30, rng), rng, target_offsets=OFFSET)


def _problem(table: MdhTable, data):
    return build_identification_problem(MdhRobot.from_table(table, OFFSET[0]), data, target_offsets=OFFSET)


def test_reach_bounds_every_point_the_arm_can_reach(table: MdhTable, rng: np.random.Generator) -> None:
    q = rng.uniform(np.maximum(table.lower_limits, -np.pi), np.minimum(table.upper_limits, np.pi), (2000, 6))
    farthest = np.linalg.norm(predict_points(MdhRobot.from_table(table), q, OFFSET), axis=2).max()
    assert farthest <= reach(table, OFFSET) < 1.5 * farthest


def test_the_shipped_arm_reaches_rank_23_of_25_on_spread_poses(table: MdhTable, measured) -> None:
    problem = _problem(table, measured)
    result = identify(problem)
    assert generic_rank(problem) == result.rank == result.generic_rank == 23 and len(problem.parameters) == 25
    assert result.problems() == ()
    # a single pose, repeated, shows one point: three numbers
    copies = replace(measured, q=np.repeat(measured.q[:1], 30, axis=0), points=np.repeat(measured.points[:1], 30, 0))
    assert generic_rank(_problem(table, copies)) == 23  # the reference does not depend on the poses given
    assert identify(_problem(table, copies)).rank == 3


def test_joints_that_barely_move_are_named(table: MdhTable) -> None:
    q = np.zeros((10, 6))
    q[:, 0] = np.linspace(-1.0, 1.0, 10)
    q[:, 3] = np.linspace(0.0, 0.1, 10)  # 5.7 deg of joint 4's 360: under 5 %
    spread = joint_spread(q)
    assert spread == pytest.approx([2.0, 0, 0, 0.1, 0, 0])
    assert still_joints(table, spread) == (2, 3, 4, 5, 6)


def test_good_points_pass_in_either_frame(table: MdhTable, measured) -> None:
    assert check_points(_problem(table, measured)) == ()
    assert check_points(_problem(table, in_tracker_frame(measured, tracker_transform()))) == ()


def test_points_in_another_unit_frame_or_row_are_found(table: MdhTable, measured) -> None:
    (units,) = check_points(_problem(table, replace(measured, points=measured.points * 1e3)))
    assert units.code == UNITS and units.details["ratio"] == pytest.approx(1e3, rel=1e-2)
    (frame,) = check_points(_problem(table, replace(in_tracker_frame(measured, tracker_transform()), frame="base")))
    assert frame.code == FRAME and frame.details["rigid_rms_m"] < 0.01
    points = np.array(measured.points)
    points[4, 0, 0] += 1e6
    (row,) = check_points(_problem(table, replace(measured, points=points)))
    assert row.code == BAD_ROW and row.details["index"] == 4 and row.details["pose"] == measured.pose_ids[4]
