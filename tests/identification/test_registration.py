"""The real measurement model: tracker frame, unknown sphere offsets, outliers, honest uncertainty."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.files import load_calibration, save_calibration
from mdhcal.calibration.prediction import predicted_rmse
from mdhcal.identification.problem import build_identification_problem, rigid_fit
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.model.mdh import link_transform
from mdhcal.simulation import (
    corrupt,
    hide_cells,
    in_tracker_frame,
    sample_poses,
    simulate_measurements,
    tracker_transform,
    true_table,
)

from ..helpers import assert_same_to_the_bit

OFFSET = np.array([[0.06, 0.04, 0.1]])
SPHERES = np.array([[0.1, 0.0, 0.05], [-0.05, 0.09, 0.06], [-0.05, -0.09, 0.04]])


def _rmse(residuals: np.ndarray) -> float:
    flat = residuals.reshape(-1, 3)
    flat = flat[np.all(np.isfinite(flat), axis=1)]
    return float(np.sqrt(np.mean(np.sum(flat**2, axis=1))))


@pytest.fixture(scope="module")
def cell(table: MdhTable):
    true, params, values = true_table(table, "table5")
    rng = np.random.default_rng(11)
    q_id, q_val = sample_poses(table, 50, rng), sample_poses(table, 50, rng)
    return MdhRobot.from_table(table), MdhRobot.from_table(true), params, values, q_id, q_val, rng


def test_rigid_fit_recovers_any_placement(rng) -> None:
    points = rng.uniform(-1, 1, (30, 3))
    transform = tracker_transform(distance_m=5.0, yaw_deg=-170.0, tilt_deg=4.0)
    moved = points @ transform[:3, :3].T + transform[:3, 3]
    np.testing.assert_allclose(rigid_fit(points, moved), transform, atol=1e-12)


def test_tracker_frame_four_metres_away(cell, tmp_path) -> None:
    nominal, true, params, values, q_id, q_val, rng = cell
    transform_tracker_to_base = tracker_transform(distance_m=4.0, yaw_deg=130.0, tilt_deg=2.0)
    data = in_tracker_frame(simulate_measurements(true, q_id, rng, target_offsets=OFFSET), transform_tracker_to_base)
    check = in_tracker_frame(simulate_measurements(true, q_val, rng, target_offsets=OFFSET), transform_tracker_to_base)
    assert data.frame == "tracker"
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSET))
    calibrated = result.corrected_robot(nominal)
    assert (
        _rmse(residuals_in_base(calibrated, check, result.target_offsets, result.transform_tracker_to_base)) < 0.03e-3
    )
    # base_tz trades with dd1 and base_rz with dtheta1: the kinematic ones are held,
    # so the identified transform is the truth seen through the true link 1 offsets.
    assert {"dd1", "dtheta1"} <= set(result.held)
    assert any({"dd1", "base_tz"} <= set(d.names) for d in result.unidentifiable)
    true_link1 = link_transform(values[params.index("dtheta1")], values[params.index("dd1")], 0.0, 0.0)
    gauge_truth = np.linalg.inv(true_link1) @ transform_tracker_to_base
    error = np.linalg.inv(gauge_truth) @ result.transform_tracker_to_base
    assert np.linalg.norm(error[:3, 3]) < 0.05e-3
    assert np.degrees(np.linalg.norm(pin.log3(error[:3, :3]))) < 0.001
    # the calibration file holds the transform, and validates the same way
    made = Calibration.from_result(result)
    calibration = load_calibration(save_calibration(made, tmp_path / "calibration.yaml"))
    assert_same_to_the_bit(calibration, made)
    np.testing.assert_allclose(calibration.transform_tracker_to_base, result.transform_tracker_to_base, atol=1e-12)
    np.testing.assert_allclose(
        calibration.residuals(check),
        residuals_in_base(calibrated, check, result.target_offsets, result.transform_tracker_to_base),
        atol=1e-9,
    )
    assert calibration.frame == "tracker" and calibration.registration.xyz_std[0] > 0
    np.testing.assert_allclose(
        np.concatenate([calibration.registration.xyz_std, calibration.registration.rpy_std]),
        result.transform_tracker_to_base_std(),
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        calibration.registration.rpy, pin.rpy.matrixToRpy(gauge_truth[:3, :3]), atol=np.radians(1e-3)
    )
    assert all(0 < s < 0.05e-3 for s in result.transform_tracker_to_base_std()[:3])  # [m]


def test_three_spheres_with_unknown_offsets_and_empty_cells(cell, table: MdhTable) -> None:
    nominal, true, params, values, q_id, q_val, rng = cell
    data = hide_cells(simulate_measurements(true, q_id, rng, target_offsets=SPHERES), 0.1, rng)
    check = hide_cells(simulate_measurements(true, q_val, rng, target_offsets=SPHERES), 0.1, rng)
    assert np.isnan(data.points).any()
    result = identify(build_identification_problem(nominal, data))
    assert result.target_offsets.shape == (3, 3)
    # the last link's errors and the offsets are one rigid tool: the link-6 errors are held,
    # so the offsets are those of the true spheres in the nominal flange frame
    assert {"dtheta6", "dd6", "da6", "dalpha6"} <= set(result.held)
    last_true, last_nominal = true.table.links[-1].transform(0.0), table.links[-1].transform(0.0)
    gauge = np.linalg.inv(last_nominal) @ last_true
    expected = SPHERES @ gauge[:3, :3].T + gauge[:3, 3]
    assert np.abs(result.target_offsets - expected).max() < 0.05e-3
    assert np.all(result.target_offsets_std() > 0)
    calibrated = result.corrected_robot(nominal)
    assert _rmse(residuals_in_base(calibrated, check, result.target_offsets)) < 0.03e-3


def test_outliers_are_flagged_and_the_robust_loss_ignores_them(cell) -> None:
    nominal, true, _, _, q_id, q_val, rng = cell
    robot = nominal.with_target_offset(OFFSET[0])
    clean = simulate_measurements(true, q_id, rng, target_offsets=OFFSET)
    check = simulate_measurements(true, q_val, rng, target_offsets=OFFSET)
    bad_rows = [4, 17, 33]
    dirty = corrupt(clean, bad_rows, rng, 1.0, 3.0)

    def validation(result) -> float:
        return _rmse(residuals_in_base(result.corrected_robot(nominal), check, result.target_offsets))

    reference = validation(identify(build_identification_problem(robot, clean)))
    plain = identify(build_identification_problem(robot, dirty))
    robust = identify(build_identification_problem(robot, dirty), loss="huber")
    assert validation(robust) < 1.25 * reference
    # honest uncertainty also with outliers in the fit: the robust scale, not |r_w|^2
    assert abs(predicted_rmse(robust, nominal, check) - validation(robust)) < 0.3 * validation(robust)
    assert validation(plain) > 3 * reference  # least squares is dragged by 3 bad poses
    expected = {clean.pose_ids[i] for i in bad_rows}
    assert {pose for pose, _ in robust.outliers} == expected
    assert all(1.0e-3 < residual < 3.5e-3 for _, residual in robust.outliers)  # [m]
    assert robust.outliers[0][1] > 1.0e-3  # [m]
    assert identify(build_identification_problem(robot, dirty), loss="cauchy").outliers
    assert identify(build_identification_problem(robot, clean)).outliers == ()


def test_predicted_validation_rmse_is_honest(cell) -> None:
    nominal, true, _, _, q_id, q_val, rng = cell
    for offsets in (OFFSET, SPHERES):
        data = simulate_measurements(true, q_id, rng, target_offsets=offsets)
        check = simulate_measurements(true, q_val, rng, target_offsets=offsets)
        result = identify(
            build_identification_problem(
                nominal.with_target_offset(offsets[0]), data, target_offsets=offsets if len(offsets) == 1 else None
            )
        )
        measured = _rmse(residuals_in_base(result.corrected_robot(nominal), check, result.target_offsets))
        predicted = predicted_rmse(result, nominal, check)
        assert abs(predicted - measured) < 0.3 * measured
