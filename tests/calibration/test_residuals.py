"""A calibration's residuals have one home, :meth:`Calibration.residuals`: the evaluation and the update use it."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.evaluation import calibration_residuals, evaluate
from mdhcal.calibration.files import Calibration
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE, gravity_torques
from mdhcal.simulation import in_tracker_frame, sample_poses, simulate_measurements, tracker_transform, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


@pytest.fixture(scope="module")
def loaded_tracker_cell(table: MdhTable):
    """A compliance calibration from tracker-frame data at 0, 105 and 210 kg, and fresh poses of the same cell."""
    rng = np.random.default_rng(11)
    true = MdhRobot.from_table(true_table(table, "table5")[0])
    placement = tracker_transform(distance_m=4.0, yaw_deg=130.0, tilt_deg=2.0)

    def measure(n: int):
        q = sample_poses(table, n, rng)
        payload = np.resize([0.0, 105.0, 210.0], n)
        points = simulate_measurements(
            true, q, rng, target_offsets=OFFSET, payload_kg=payload, compliance=SIMULATOR_COMPLIANCE
        )
        return in_tracker_frame(points, placement)

    data, check = measure(36), measure(12)
    nominal = MdhRobot.from_table(table, OFFSET[0])
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSET, compliance=(2, 3)))
    return Calibration.from_result(result), check


def test_residuals_are_measured_in_base_minus_the_deflected_calibrated_arm(loaded_tracker_cell) -> None:
    calibration, check = loaded_tracker_cell
    assert calibration.moves_joints and calibration.frame == "tracker"
    robot = calibration.corrected_robot()
    tau = gravity_torques(robot, check.q, check.payload_kg, calibration.payload_com)
    dq = np.zeros_like(check.q)
    for joint, c in calibration.compliance.items():
        dq[:, joint - 1] = -c * tau[:, joint - 1]
    transform = calibration.transform_tracker_to_base
    measured = check.points @ transform[:3, :3].T + transform[:3, 3]
    expected = measured - predict_points(robot, check.q + dq, calibration.target_offsets)
    np.testing.assert_allclose(calibration.residuals(check), expected, atol=1e-12)
    assert np.sqrt(np.mean(np.sum(expected**2, axis=2))) < 0.1e-3  # the calibration does hold on fresh poses


def test_evaluation_and_update_use_the_same_residuals(loaded_tracker_cell) -> None:
    calibration, check = loaded_tracker_cell
    own = calibration.residuals(check)
    evaluation = evaluate(check, calibration)
    np.testing.assert_array_equal(evaluation.residuals_after, own.reshape(-1, 3))
    np.testing.assert_array_equal(calibration_residuals(calibration, check), own)
    np.testing.assert_array_equal(
        calibration_residuals(calibration, check, calibrated=False), calibration.residuals(check, calibrated=False)
    )
    # another registration moves every measured point by T' p - T p, and nothing else
    moved = tracker_transform(distance_m=4.001, yaw_deg=130.01, tilt_deg=2.0)
    again = calibration_residuals(calibration, check, transform_tracker_to_base=moved)
    np.testing.assert_array_equal(again, calibration.residuals(check, transform_tracker_to_base=moved))
    transform = calibration.transform_tracker_to_base
    shift = check.points @ (moved[:3, :3] - transform[:3, :3]).T + (moved[:3, 3] - transform[:3, 3])
    np.testing.assert_allclose(again - own, shift, atol=1e-12)
    assert np.abs(shift).max() > 1e-4
