"""Joint compliance under gravity and payload: model, identification, compensation."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal import MdhRobot, MdhTable
from mdhcal.calibration.calibration import Calibration
from mdhcal.calibration.compensation import solve_joint_commands
from mdhcal.calibration.files import load_calibration, save_calibration
from mdhcal.identification.problem import build_identification_problem
from mdhcal.identification.result import identify, residuals_in_base
from mdhcal.model.compliance import SIMULATOR_COMPLIANCE, deflection, deflection_function
from mdhcal.simulation import sample_poses, simulate_measurements, true_table

OFFSET = np.array([[0.06, 0.04, 0.1]])


def _rmse(residuals: np.ndarray) -> float:
    flat = residuals.reshape(-1, 3)
    return float(np.sqrt(np.mean(np.sum(flat**2, axis=1))))


@pytest.fixture(scope="module")
def loaded_cell(table: MdhTable):
    true_tab, _, _ = true_table(table, "table5")
    nominal = MdhRobot.from_table(table, OFFSET[0])
    true = MdhRobot.from_table(true_tab, OFFSET[0])
    rng = np.random.default_rng(3)

    def data(n: int, prefix: str):
        q = sample_poses(table, 2 * n, rng)
        payload = np.r_[np.zeros(n), np.full(n, 210.0)]
        return simulate_measurements(
            true, q, rng, target_offsets=OFFSET, payload_kg=payload, compliance=SIMULATOR_COMPLIANCE, pose_prefix=prefix
        )

    return nominal, true, data(50, "I"), data(50, "V")


def test_deflection_is_c_times_gravity_torque_and_realistic(loaded_cell) -> None:
    _, true, _, validation = loaded_cell
    q = validation.q
    dq = deflection(true, q, SIMULATOR_COMPLIANCE, validation.payload_kg)
    tau = true.gravity_torques(q, validation.payload_kg, "flange")
    np.testing.assert_allclose(dq[:, 1], -5e-8 * tau[:, 1])  # a sag: against the holding torque
    np.testing.assert_allclose(dq[:, [0, 3, 4, 5]], 0.0)
    moved = np.linalg.norm(true.measured_points(q + dq) - true.measured_points(q), axis=1) * 1e3
    assert 0.05 < moved.min() and 1.0 < moved.max() < 3.0  # a tenth of a mm to about 2 mm


def test_geometry_alone_cannot_explain_the_deflection_but_compliance_does(loaded_cell) -> None:
    nominal, _, data, validation = loaded_cell
    rigid = identify(build_identification_problem(nominal, data, target_offsets=OFFSET))
    elastic = identify(build_identification_problem(nominal, data, target_offsets=OFFSET, compliance=(2, 3)))
    noise_floor = np.sqrt(3) * 1e-5
    for payload in (0.0, 210.0):
        part = validation.subset(validation.payload_kg == payload)
        stiff = _rmse(residuals_in_base(rigid.corrected_robot(nominal), part, rigid.target_offsets))
        bent = _rmse(
            residuals_in_base(
                elastic.corrected_robot(nominal),
                part,
                elastic.target_offsets,
                joint_parameters=(elastic.parameters, elastic.values),
            )
        )
        assert stiff > 5 * noise_floor  # several times the noise floor (about 0.3 and 0.56 mm measured)
        assert bent < 0.03e-3
    for joint, truth in SIMULATOR_COMPLIANCE.items():
        assert elastic.compliance[joint] == pytest.approx(truth, rel=0.05)
    assert elastic.parameters.parameters[elastic.parameters.index("c2")].display_unit == "urad/(kN m)"


def test_compensation_with_compliance_reaches_a_210_kg_target(loaded_cell, table: MdhTable, tmp_path) -> None:
    nominal, true, data, _ = loaded_cell
    result = identify(build_identification_problem(nominal, data, target_offsets=OFFSET, compliance=(2, 3)))
    calibration = load_calibration(save_calibration(Calibration.from_result(result), tmp_path / "c.yaml"))
    assert calibration.compliance == pytest.approx(result.compliance)
    calibrated = calibration.corrected_robot()
    q_targets = sample_poses(table, 30, np.random.default_rng(8))
    hook = deflection_function(calibrated, calibration.compliance, payload_kg=210.0)
    commands = solve_joint_commands(nominal, calibrated, q_targets, deflection=hook)
    ok = commands.ok
    assert ok.sum() >= 25
    promise = nominal.measured_points(q_targets[ok])
    q_true = commands.q_commands[ok]
    reached = true.measured_points(q_true + deflection(true, q_true, SIMULATOR_COMPLIANCE, 210.0))
    assert np.linalg.norm(reached - promise, axis=1).max() < 0.05e-3
    # without compliance in the compensation, the 210 kg target misses by about a millimetre
    rigid = solve_joint_commands(nominal, calibrated, q_targets[ok])
    q_rigid = rigid.q_commands
    missed = true.measured_points(q_rigid + deflection(true, q_rigid, SIMULATOR_COMPLIANCE, 210.0))
    assert np.linalg.norm(missed - promise, axis=1).mean() > 0.3e-3


def test_the_arm_sags_under_gravity(loaded_cell) -> None:
    _, true, _, _ = loaded_cell
    q = np.radians([[0.0, 60.0, -60.0, 0.0, 30.0, 0.0]])  # reaching forward
    dq = deflection(true, q, SIMULATOR_COMPLIANCE, 210.0)
    drop = (true.measured_points(q + dq) - true.measured_points(q))[0]
    assert drop[2] < -1.0e-3 and abs(drop[1]) < 1e-6  # down by more than a mm, not sideways
