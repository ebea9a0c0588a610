"""A calibration with the thermal group: its file, its URDF at a temperature, its compensation on the true arm."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.calibration import Calibration, compensate_poses, corrected_joint_commands
from mdhcal.calibration.cartesian import CartesianOptions
from mdhcal.calibration.files import calibration_from_data, calibration_to_dict, load_calibration, save_calibration
from mdhcal.calibration.temperature import at_temperature
from mdhcal.exceptions import InputError
from mdhcal.identification import (
    ParameterSet,
    ThermalModel,
    build_identification_problem,
    identify,
    select_parameters,
    thermal_parameters,
)
from mdhcal.measurements import MeasurementSet
from mdhcal.model.robot import MdhRobot
from mdhcal.resources import load_default_table
from mdhcal.simulation import true_table
from tests.helpers import random_configurations

OFFSET = np.array([0.06, 0.04, 0.1])


class Cell:
    """A true arm (MD-H errors and a thermal drift) and a calibration identified on noise-free data of it."""

    def __init__(self) -> None:
        rng = np.random.default_rng(21)
        self.table = load_default_table()
        true, _, _ = true_table(self.table)
        self.true_robot = MdhRobot.from_table(true, OFFSET)
        parameters = thermal_parameters(self.table)
        values = [rng.uniform(-20e-6, 20e-6) if p.kind == "theta" else rng.uniform(8e-6, 15e-6) for p in parameters]
        self.truth = ThermalModel(parameters, np.array(values), 20.0, self.table)
        q = random_configurations(self.table, rng, 100)
        temperatures = rng.uniform(18.0, 24.0, size=100)
        data = MeasurementSet(q=q, points=self.points(q, temperatures), temperature_c=temperatures)
        columns = select_parameters("kinematic,thermal", self.table, ParameterSet.kinematic(self.table))
        nominal = MdhRobot.from_table(self.table, OFFSET)
        result = identify(build_identification_problem(nominal, data, columns, target_offsets=OFFSET[None]))
        self.calibration = Calibration.from_result(result)

    def flanges(self, q, temperature_c):
        return self.truth.flange_poses(self.true_robot, np.atleast_2d(q), temperature_c)

    def points(self, q, temperature_c):
        flange = self.flanges(q, temperature_c)
        return flange[:, :3, 3] + flange[:, :3, :3] @ OFFSET


@pytest.fixture(scope="module")
def cell() -> Cell:
    return Cell()


def test_the_file_keeps_the_drift_and_its_reference(cell, tmp_path):
    path = save_calibration(cell.calibration, tmp_path / "calibration.yaml")
    text = path.read_text()
    assert "thermal:" in text and "unit: ppm/K" in text and "unit: urad/K" in text
    back = load_calibration(path)
    assert back.reference_temperature_c == cell.calibration.reference_temperature_c
    np.testing.assert_array_equal(back.values, cell.calibration.values)
    data = calibration_to_dict(cell.calibration)
    del data["thermal"]
    with pytest.raises(InputError, match="reference_temperature_c") as err:
        calibration_from_data(data, None)
    assert err.value.field == "thermal"


def test_the_urdf_at_a_temperature_is_the_full_model_there(cell):
    q = random_configurations(cell.table, np.random.default_rng(4), 5)
    rigid = at_temperature(cell.calibration, 32.0)
    assert rigid.thermal is None
    for row in q:
        np.testing.assert_allclose(
            rigid.corrected_table.flange_transform(row),
            cell.calibration.flange_pose(row, temperature_c=32.0),
            atol=1e-12,
        )


def test_joint_commands_at_32_c_land_the_true_arm_on_the_program(cell):
    q = random_configurations(cell.table, np.random.default_rng(8), 30)
    result = corrected_joint_commands(cell.calibration, q, temperature_c=np.full(len(q), 32.0))
    ok = result.ok
    assert ok.sum() >= 28
    nominal = MdhRobot.from_table(cell.table).flange_poses(q[ok])
    reached = cell.flanges(result.q_commands[ok], 32.0)
    assert np.abs(reached[:, :3, 3] - nominal[:, :3, 3]).max() < 2e-5  # 0.02 mm
    at_reference = corrected_joint_commands(cell.calibration, q)
    missed = cell.flanges(at_reference.q_commands[ok], 32.0)[:, :3, 3] - nominal[:, :3, 3]
    assert np.linalg.norm(missed, axis=1).max() > 5e-5  # the drift the temperature makes up for


def test_cartesian_poses_at_32_c_land_the_true_arm_on_the_program(cell):
    q = random_configurations(cell.table, np.random.default_rng(9), 20)
    programmed = MdhRobot.from_table(cell.table).flange_poses(q)
    result = compensate_poses(cell.calibration, programmed, q_guess=q, options=CartesianOptions(), temperature_c=32.0)
    ok = result.ok
    assert ok.sum() >= 18
    reached = cell.flanges(result.q[ok], 32.0)  # the nominal controller solves the sent pose back to q
    assert np.abs(reached[:, :3, 3] - programmed[ok, :3, 3]).max() < 2e-5
