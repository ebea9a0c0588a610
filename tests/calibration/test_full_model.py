"""The full model of a calibration (geometry, compliance, gravity, scale) in every prediction and joint command.

The expected values come from a plain numpy MD-H product of the nominal table plus the errors, with the
joint deflection ``dq = -sum x_k dV_k/dq + s q`` computed from potential energies by central finite
differences, and from Pinocchio on the URDF of the corrected table: never from the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

import mdhcal
from mdhcal.calibration.calibration import Calibration
from mdhcal.exceptions import CompensationError, InputError, PayloadRequiredError
from mdhcal.model.urdf import FLANGE_FRAME
from mdhcal.model.urdf_layout import table_urdf_text
from mdhcal.resources import load_default_table

from .full_model_data import OFFSET, expected_dq, frames, full_model_calibration


@pytest.fixture(scope="module")
def calibration() -> Calibration:
    return full_model_calibration()


@pytest.fixture(scope="module")
def poses() -> np.ndarray:
    table = load_default_table()
    rng = np.random.default_rng(7)
    low, high = np.maximum(table.lower_limits, -2.0), np.minimum(table.upper_limits, 2.0)
    return rng.uniform(0.6 * low, 0.6 * high, (8, table.n_joints))


def test_joint_deflection_matches_finite_differences_of_the_potential(calibration, poses) -> None:
    payload = np.array([0.0, 210.0] * 4)
    dq = calibration.joint_deflection(poses, payload_kg=payload)
    expected = np.array([expected_dq(calibration, q, m) for q, m in zip(poses, payload, strict=True)])
    assert np.abs(expected).max() > 1e-4  # the deflection is large enough to matter (0.006 deg and more)
    np.testing.assert_allclose(dq, expected, rtol=0, atol=1e-10)
    np.testing.assert_allclose(calibration.joint_deflection(poses[3], payload_kg=210.0), expected[3], atol=1e-10)


def test_flange_pose_and_points_are_the_corrected_chain_at_the_deflected_joints(calibration, poses) -> None:
    for m in (0.0, 105.0):
        poses_full = calibration.flange_pose(poses, payload_kg=m)
        points = calibration.target_points(poses, payload_kg=m)
        for k, q in enumerate(poses):
            flange = frames(calibration, q + expected_dq(calibration, q, m))[1]
            np.testing.assert_allclose(poses_full[k], flange, atol=1e-9)
            np.testing.assert_allclose(points[k, 0], flange[:3, :3] @ OFFSET + flange[:3, 3], atol=1e-9)
            rigid = frames(calibration, q)[1]
            assert np.linalg.norm(poses_full[k][:3, 3] - rigid[:3, 3]) > 2e-5  # the deflection is not dropped
    assert calibration.flange_pose(poses[0], payload_kg=0.0).shape == (4, 4)


def test_pinocchio_on_the_corrected_urdf_at_q_plus_dq_gives_the_flange_pose(calibration, poses, tmp_path) -> None:
    pin = pytest.importorskip("pinocchio")
    table = calibration.nominal_table
    urdf = tmp_path / "physical.urdf"
    urdf.write_text(table_urdf_text(calibration.corrected_table, OFFSET, nominal=table), encoding="utf-8")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(FLANGE_FRAME)
    assert model.nq == table.n_joints
    for q in poses:
        dq = calibration.joint_deflection(q, payload_kg=210.0)
        pin.framesForwardKinematics(model, data, q + dq)
        np.testing.assert_allclose(data.oMf[frame].homogeneous, calibration.flange_pose(q, payload_kg=210.0), atol=1e-9)


def test_a_prediction_that_needs_the_payload_says_so(calibration, poses) -> None:
    assert set(calibration.payload_parameters) == {"c2", "c3", "g2_pm", "g3_pmz"}
    for call in (calibration.joint_deflection, calibration.flange_pose, calibration.target_points):
        with pytest.raises(PayloadRequiredError, match=r"depends on the payload \(c2, c3, g2_pm, g3_pmz\)"):
            call(poses)
    with pytest.raises(PayloadRequiredError, match="payload_kg"):
        mdhcal.corrected_joint_commands(calibration, poses)
    bad = poses.copy()
    bad[2, 1] = np.nan
    with pytest.raises(CompensationError, match="not finite in row 2"):
        mdhcal.corrected_joint_commands(calibration, bad, payload_kg=0.0)
    with pytest.raises(InputError, match="payload >= 0 kg"):
        calibration.flange_pose(poses, payload_kg=-1.0)
    with pytest.raises(InputError, match="one per pose"):
        calibration.flange_pose(poses, payload_kg=[0.0, 1.0])


def test_without_payload_terms_no_payload_is_needed(poses) -> None:
    geometric = full_model_calibration(deflection=False)
    assert geometric.payload_parameters == ()
    np.testing.assert_array_equal(geometric.joint_deflection(poses), np.zeros_like(poses))
    for q in poses:
        np.testing.assert_allclose(geometric.flange_pose(q), frames(geometric, q)[1], atol=1e-9)


def test_corrected_joint_commands_use_the_full_model_at_each_payload(calibration, poses) -> None:
    payload = np.array([0.0, 210.0, 105.0, 210.0, 0.0, 105.0, 0.0, 210.0])
    result = mdhcal.corrected_joint_commands(calibration, poses, payload_kg=payload)
    assert result.ok.all()
    nominal = full_model_calibration(deflection=False)
    nominal = Calibration(
        nominal.nominal_table, nominal.parameters, np.zeros(len(nominal.values)), nominal.std, nominal.status, OFFSET
    )
    for k, (q_nom, q_cmd) in enumerate(zip(poses, result.q_commands, strict=True)):
        target = frames(nominal, q_nom)[1]
        reached = frames(calibration, q_cmd + expected_dq(calibration, q_cmd, payload[k]))[1]
        np.testing.assert_allclose(reached[:3, 3], target[:3, 3], atol=2e-7)
        np.testing.assert_allclose(reached[:3, :3], target[:3, :3], atol=2e-7)
    rigid = mdhcal.corrected_joint_commands(calibration, poses, payload_kg=0.0)
    assert np.abs(rigid.q_commands[1] - result.q_commands[1]).max() > 1e-5  # the payload changes the command
