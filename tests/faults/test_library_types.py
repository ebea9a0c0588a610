"""Class E: the library's jobs given the wrong kind of object (a path where loaded data belong, a table
where a RobotModel belongs, ``gravity="2,3"``): an MdhcalError that names what was expected, never an
AttributeError or TypeError from deep inside."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import InputError, OptionsError
from mdhcal.workflow._inputs import check_poses
from mdhcal.workflow.calibrating import CalibrationOptions


@pytest.fixture(scope="module")
def loaded(data: Path, calibrated: Path):
    robot = mdhcal.load_robot()
    return robot, mdhcal.load_measurements(data, robot), mdhcal.load_calibration(calibrated / "calibration.yaml")


def test_calibrate_refuses_a_table_and_a_path(loaded, data: Path) -> None:
    robot, measurements, _ = loaded
    with pytest.raises(InputError, match=r"expected a RobotModel \(mdhcal.load_robot\), got MdhTable"):
        mdhcal.calibrate(robot.table, measurements)
    with pytest.raises(InputError, match=r"expected a MeasurementSet \(mdhcal.load_measurements\), got the path"):
        mdhcal.calibrate(robot, str(data))


def test_calibrate_names_an_unknown_option(loaded) -> None:
    robot, measurements, _ = loaded
    with pytest.raises(InputError, match="CalibrationOptions has no option gravty"):
        mdhcal.calibrate(robot, measurements, gravty=(2, 3))


@pytest.mark.parametrize("joints", ["2,3", 2.0, [2, "3"], True, None])
def test_joint_numbers_that_are_not_integers_are_an_options_error(joints) -> None:
    with pytest.raises(OptionsError, match="option 'gravity': expected 1-based joint numbers"):
        CalibrationOptions(gravity=joints)


def test_joint_numbers_take_one_integer_or_numpy_integers() -> None:
    assert CalibrationOptions(gravity=2).gravity == (2,)
    assert CalibrationOptions(compliance=np.array([2, 3])).compliance == (2, 3)


def test_loaders_and_jobs_refuse_a_path_for_loaded_data(loaded, data: Path, calibrated: Path) -> None:
    robot, measurements, calibration = loaded
    with pytest.raises(InputError, match="expected a RobotModel .* or an MdhTable, got str"):
        mdhcal.load_measurements(data, "robot.urdf")
    with pytest.raises(InputError, match="expected a MeasurementSet .*got the path"):
        mdhcal.validate(calibration, str(data))
    with pytest.raises(InputError, match="field 'urdf': expected the URDF file's path, got int"):
        mdhcal.validate(calibration, measurements, urdf=5)
    with pytest.raises(InputError, match=r"expected Targets \(mdhcal.load_targets\), got the path"):
        mdhcal.compensate(calibration, str(data))
    target = calibrated.parent / "never.urdf"
    with pytest.raises(InputError, match=r"expected a Calibration \(mdhcal.load_calibration\), got str"):
        mdhcal.export_urdf(str(calibrated / "calibration.yaml"), target)
    with pytest.raises(InputError, match="field 'payload_kg': a payload must be a number of kg, got '5'"):
        mdhcal.export_urdf(calibration, target, payload_kg="5")
    assert not target.exists()


def test_view_refuses_a_path_for_its_data(loaded, data: Path) -> None:
    _, _, calibration = loaded
    with pytest.raises(InputError, match="expected a MeasurementSet .*got the path"):
        mdhcal.view(calibration, str(data))


@pytest.mark.parametrize("n_poses", ["x", -3, 0, 2.5, True])
def test_simulate_and_plan_need_a_whole_number_of_poses(loaded, n_poses) -> None:
    robot = loaded[0]
    for job in (mdhcal.simulate, mdhcal.plan_poses):
        with pytest.raises(OptionsError, match=r"option 'n_poses': expected a whole number of poses >= 1"):
            job(robot, n_poses)


def test_calibrate_and_update_refuse_a_pose_of_no_sphere_seen(loaded, data: Path, calibrated: Path) -> None:
    """A set built in Python may hold a pose whose x, y, z are all NaN (the reader refuses the row); calibrate
    refused it as 'residuals 2282 times the measurement sigma', with RuntimeWarnings, and update wrote an update."""
    robot = mdhcal.load_robot()
    fit, _ = mdhcal.load_measurements(data, robot).split()
    points = np.array(fit.points)
    points[3] = np.nan
    blind = mdhcal.MeasurementSet(q=fit.q, points=points, sigma=fit.sigma, pose_ids=fit.pose_ids)
    previous = mdhcal.load_calibration(calibrated / "calibration.yaml")
    for job in (lambda: mdhcal.calibrate(robot, blind), lambda: mdhcal.update(previous, blind)):
        with pytest.raises(InputError, match=f"pose '{fit.pose_ids[3]}' has no sphere seen") as caught:
            job()
        assert caught.value.field == "points"


def test_calibrate_and_update_refuse_joints_in_degrees_given_as_radians(loaded, data: Path, calibrated: Path) -> None:
    """A set built in Python with q in degrees: the fit blamed a pose as 'a bad row, 1.906 m off'. A joint
    value more than a turn past its limits cannot be the arm's: refused, naming the pose, joint and value."""
    robot = mdhcal.load_robot()
    fit, _ = mdhcal.load_measurements(data, robot).split()
    degrees = np.degrees(fit.q)
    link, j = next((link, j) for j, link in enumerate(robot.table.links) if np.abs(degrees[:, j]).max() > 0)
    # the first pose whose value in degrees lies more than a turn past joint j's limits
    k = int(np.flatnonzero((degrees[:, j] > link.q_max + 2 * np.pi) | (degrees[:, j] < link.q_min - 2 * np.pi))[0])
    wrong = mdhcal.MeasurementSet(q=degrees, points=fit.points, sigma=fit.sigma, pose_ids=fit.pose_ids)
    previous = mdhcal.load_calibration(calibrated / "calibration.yaml")
    expected = f"pose '{fit.pose_ids[k]}': {link.joint_name or 'joint 1'} = {degrees[k, j]:g} rad is more than a turn"
    for job in (lambda: mdhcal.calibrate(robot, wrong), lambda: mdhcal.update(previous, wrong)):
        with pytest.raises(InputError, match=re.escape(expected)) as caught:
            job()
        assert caught.value.field == "q"
    inside = np.array(fit.q)
    inside[0, j] = link.q_max + 0.5  # past the limit by less than a turn: a reading margin, not a unit
    assert check_poses(dataclasses.replace(fit, q=inside), robot.table).q[0, j] == link.q_max + 0.5


def test_a_library_save_over_a_foreign_file_names_the_keyword(loaded, tmp_path: Path) -> None:
    """The library's refusal said 'or force'; in Python the way is the keyword force=True."""
    _, measurements, calibration = loaded
    program = tmp_path / "program.csv"
    program.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nT1,10,20,-30,40,50,60\n", encoding="utf-8")
    targets = mdhcal.load_targets(program, mdhcal.load_robot())
    mine = tmp_path / "mine.csv"
    mine.write_text("my notes\n", encoding="utf-8")
    commands = mdhcal.compensate(calibration, targets)
    with pytest.raises(mdhcal.MdhcalError, match=r"not written by mdhcal compensate; .*or force=True\)"):
        commands.save(mine)
    assert mine.read_text(encoding="utf-8") == "my notes\n"
    commands.save(mine, force=True)
    assert mine.read_text(encoding="utf-8").startswith("pose,")
