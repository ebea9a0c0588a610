"""A 6-DoF probe's rotations in the identification: the Jacobian rows against finite differences and Pinocchio,
the identified flange-to-probe rotation, and the gain over positions alone (fast form of the acceptance)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mdhcal import load_robot
from mdhcal.identification.jacobian import predict_points
from mdhcal.identification.orientation import flange_angular_columns
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify
from mdhcal.model import FLANGE_FRAME
from mdhcal.model.rotations import log_so3, rpy_to_matrix
from mdhcal.simulation import in_tracker_frame, simulate_experiment, with_orientations

OFFSET = (0.06, 0.04, 0.10)
PROBE = rpy_to_matrix(np.radians([1.0, -2.0, 30.0]))
TRACKER = np.eye(4)
TRACKER[:3, :3] = rpy_to_matrix([0.01, -0.02, 2.3])
TRACKER[:3, 3] = (3.0, 1.0, 0.2)


@pytest.fixture(scope="module")
def experiment():
    return simulate_experiment(load_robot().table, n_identification=25, n_validation=60, target_offset=OFFSET, seed=2)


@pytest.fixture(scope="module")
def six_dof(experiment):
    data = with_orientations(experiment.identification, experiment.true_robot(), PROBE, 0.002, np.random.default_rng(7))
    return in_tracker_frame(data, TRACKER)


def test_orientation_rows_match_finite_differences(experiment, six_dof) -> None:
    data = six_dof.subset(np.arange(6))
    problem = build_identification_problem(experiment.nominal_robot(), data, compliance=(2, 3))
    assert {"probe_rx", "probe_ry", "probe_rz", "base_rz", "c2"} <= set(problem.parameters.names)
    x = np.random.default_rng(3).normal(0.0, 1e-3, len(problem.parameters))
    x[[problem.parameters.index("c2"), problem.parameters.index("c3")]] = 1e-7
    residual, jac = problem.stacked(x)
    assert len(residual) == 2 * 3 * len(data) == problem.n_equations  # points, then rotations
    numeric = np.zeros_like(jac)
    for k in range(len(x)):
        step = np.zeros_like(x)
        step[k] = 1e-6
        numeric[:, k] = -(problem.stacked(x + step)[0] - problem.stacked(x - step)[0]) / 2e-6  # the model's columns
    rotation_rows = slice(3 * len(data), None)
    scale = np.abs(jac[rotation_rows]).max()
    np.testing.assert_allclose(jac[rotation_rows], numeric[rotation_rows], atol=1e-6 * scale)


def test_rotation_residual_is_the_log_of_model_to_measured(experiment, six_dof) -> None:
    problem = build_identification_problem(experiment.nominal_robot(), six_dof)
    x = np.zeros(len(problem.parameters))
    flange = experiment.nominal_robot().flange_poses(six_dof.q[:1])[0, :3, :3]
    model = flange @ problem.orientation.probe_rotation_start
    measured = problem.transform_tracker_to_base_start[:3, :3] @ six_dof.orientations[0]
    np.testing.assert_allclose(problem.orientation_residuals(x)[0], log_so3(model.T @ measured), atol=1e-15)


def test_joint_axes_are_pinocchios_frame_jacobian(experiment) -> None:
    robot = experiment.nominal_robot()
    q = experiment.identification.q[:4]
    axes = flange_angular_columns(robot.joint_placements(q), robot.table)["theta"]  # (M, n, 3)
    for k in range(len(q)):
        angular = robot.frame_jacobians(q[k : k + 1], FLANGE_FRAME)[0][3:]  # (3, n), world-aligned
        np.testing.assert_allclose(axes[k].T, angular, atol=1e-12)


def test_the_probe_rotation_and_registration_are_identified(experiment, six_dof) -> None:
    result = identify(build_identification_problem(experiment.nominal_robot(), six_dof))
    assert result.probe_rotation is not None
    q = experiment.validation.q  # other poses: the probe's rotation in the tracker, predicted and true
    model = result.corrected_robot(experiment.nominal_robot()).flange_poses(q)[:, :3, :3] @ result.probe_rotation
    model = result.transform_tracker_to_base[:3, :3].T @ model
    true = TRACKER[:3, :3].T @ experiment.true_robot().flange_poses(q)[:, :3, :3] @ PROBE
    miss = np.degrees([np.linalg.norm(log_so3(a.T @ b)) for a, b in zip(model, true)])
    assert np.sqrt(np.mean(miss**2)) < 0.003  # deg: within the noise of one reading (0.002 deg per axis)
    after = np.degrees(np.sqrt(np.nanmean(np.sum(result.orientation_residuals_after**2, axis=1))))
    before = np.degrees(np.sqrt(np.nanmean(np.sum(result.orientation_residuals_before**2, axis=1))))
    assert after < 2 * np.sqrt(3) * 0.002 < before  # deg: the noise (0.002 deg per axis), from far above it


def test_six_dof_lowers_the_validation_error_of_the_same_poses(experiment, six_dof) -> None:
    """The fast form of the acceptance (scripts/bench_sixdof.py prints the 10-seed average and the CRB)."""
    truth = predict_points(experiment.true_robot(), experiment.validation.q, [OFFSET])
    inverse = np.linalg.inv(TRACKER)
    truth = truth @ inverse[:3, :3].T + inverse[:3, 3]
    scores = []
    for data in (replace(six_dof, orientations=None, orientation_sigma=None), six_dof):
        result = identify(build_identification_problem(experiment.nominal_robot(), data))
        model = predict_points(
            result.corrected_robot(experiment.nominal_robot()), experiment.validation.q, result.target_offsets
        )
        back = np.linalg.inv(result.transform_tracker_to_base)
        error = model @ back[:3, :3].T + back[:3, 3] - truth
        scores.append(np.sqrt(np.mean(np.sum(error.reshape(-1, 3) ** 2, axis=1))))
    assert scores[1] < 0.85 * scores[0], scores


def test_rotations_that_do_not_follow_the_flange_are_refused(experiment, six_dof) -> None:
    from mdhcal.exceptions import IdentificationError
    from mdhcal.measurements.orientation import matrix_to_quaternion, quaternion_to_matrix

    scalar_last = matrix_to_quaternion(six_dof.orientations)[:, [1, 2, 3, 0]]  # (x, y, z, w) read as (w, x, y, z)
    wrong = replace(six_dof, orientations=quaternion_to_matrix(scalar_last))
    with pytest.raises(IdentificationError, match=r"do not follow the flange: .* turn by \d+ deg RMS"):
        build_identification_problem(experiment.nominal_robot(), wrong)


def test_a_too_small_sigma_deg_is_named_in_the_warning(experiment, six_dof) -> None:
    tight = replace(six_dof, orientation_sigma=six_dof.orientation_sigma / 10.0)  # 0.0002 deg for 0.002 deg noise
    result = identify(build_identification_problem(experiment.nominal_robot(), tight))
    assert 7.0 < result.rotation_sigma_ratio < 13.0  # about 10: the noise over the stated sigma
    assert any(f"(the rotations alone: {result.rotation_sigma_ratio:.1f} times" in w for w in result.warnings)
