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

from ..helpers import run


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


def test_an_untrusted_result_is_not_accepted_by_a_truthy_string(loaded, data: Path) -> None:
    """accept_untrusted="no" (or "False") is truthy: it wrote a rank-3 calibration of one pose repeated."""
    robot, measurements, _ = loaded
    fit, _ = measurements.split()
    same = mdhcal.MeasurementSet(q=np.tile(fit.q[:1], (30, 1)), points=np.tile(fit.points[:1], (30, 1, 1)))
    with pytest.raises(mdhcal.UntrustedResult):
        mdhcal.calibrate(robot, same)
    for given in ("no", "False", 0, None):
        with pytest.raises(OptionsError, match=r"option 'accept_untrusted': expected True or False, got"):
            mdhcal.calibrate(robot, same, accept_untrusted=given)
    assert mdhcal.calibrate(robot, same, accept_untrusted=np.bool_(True)).untrusted


@pytest.mark.parametrize(
    ("option", "value", "expected"),
    [
        ("frame", "world", "'world' is none of None, base, tracker"),
        ("target_offsets", [0.06, 0.04], r"expected sphere offsets \[m\] of shape \(S, 3\), got \[0.06, 0.04\]"),
        ("target_offsets", "60,40,100", "expected sphere offsets"),
        ("payload_com", "0,0,0.1", r"expected a centre of mass \[m\] of shape \(3,\), got '0,0,0.1'"),
        ("folds", 2.5, "expected a whole number, got 2.5"),
        ("seed", "a", "expected a whole number, got 'a'"),
        ("identify_targets", "yes", "expected True or False, got 'yes'"),
    ],
)
def test_calibrate_options_of_the_wrong_kind_name_the_option(loaded, option: str, value, expected: str) -> None:
    """These were a raw ValueError or TypeError from numpy (frame, target_offsets, payload_com, seed), or taken
    as something else (folds=2.5 ran 2 folds, identify_targets="yes" was truthy)."""
    robot, measurements, _ = loaded
    extra = {"select": "cv"} if option in ("folds", "seed") else {}
    extra |= {"gravity": (2, 3)} if option == "payload_com" else {}
    with pytest.raises(OptionsError, match=f"option '{option}': {expected}"):
        mdhcal.calibrate(robot, measurements, **{option: value}, **extra)


@pytest.mark.parametrize("bound", [float("nan"), 0.0, -1.0, "5"])
def test_compensate_refuses_a_bound_that_is_not_a_positive_number(loaded, bound, tmp_path: Path) -> None:
    """max_correction=nan let every correction pass (NaN compares false), 0 and -1 refused every row, "5" was
    a numpy DTypePromotionError; the command line refuses all four as usage errors."""
    _, _, calibration = loaded
    program = tmp_path / "program.csv"
    program.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nT2,0,80,-90,0,0,0\n", encoding="utf-8")
    targets = mdhcal.load_targets(program, mdhcal.load_robot())
    assert mdhcal.compensate(calibration, targets).n_ok == 0  # the wrist singularity: refused by the default
    for name in ("max_correction", "max_prismatic_correction"):
        with pytest.raises(OptionsError, match=f"option '{name}': expected a"):
            mdhcal.compensate(calibration, targets, **{name: bound})


@pytest.mark.parametrize("given", [123, None, b"data.csv", ["data.csv"]])
def test_a_path_argument_of_the_wrong_type_names_the_argument(loaded, given, calibrated: Path, tmp_path: Path) -> None:
    """pathlib's 'expected str, bytes or os.PathLike object, not int' came out of every loader and writer."""
    robot, measurements, calibration = loaded
    fit, held_out = measurements.split()
    program = tmp_path / "program.csv"
    program.write_text("pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\nT1,10,20,-30,40,50,60\n", encoding="utf-8")
    commands = mdhcal.compensate(calibration, mdhcal.load_targets(program, robot))
    run = mdhcal.calibrate(robot, measurements)
    jobs = {
        "path": [
            lambda: mdhcal.load_measurements(given, robot),
            lambda: mdhcal.load_targets(given, robot),
            lambda: commands.save(given),
        ],
        "folder": [lambda: run.save(given)],
        "html": [],
    }
    if given is not None:  # load_robot(None) is the shipped arm, view(html=None) draws no file
        jobs["path"].append(lambda: mdhcal.load_robot(given))
        jobs["html"].append(lambda: mdhcal.view(calibration, held_out, html=given))
    for name, calls in jobs.items():
        for call in calls:
            with pytest.raises(InputError, match=r"expected a path \(a str or pathlib.Path\), got") as caught:
                call()
            assert caught.value.field == name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["program.csv"]


def test_view_takes_a_row_number_as_an_int_and_refuses_a_factor_not_above_zero(loaded) -> None:
    """pose=3 was an AttributeError ('int' object has no attribute 'isdigit'); magnify=-1 drew the error
    mirrored and magnify=nan said 'at most 100 m (K <= nan)'; the command line refuses both factors."""
    _, measurements, calibration = loaded
    assert mdhcal.view(calibration, measurements, pose=3).start == 2
    assert mdhcal.view(calibration, measurements, pose=np.int64(3)).start == 2
    with pytest.raises(OptionsError, match=rf"option 'pose': no pose '{len(measurements) + 1}' in"):
        mdhcal.view(calibration, measurements, pose=len(measurements) + 1)
    with pytest.raises(OptionsError, match=r"option 'pose': expected a pose id or a 1-based row number, got 2.5"):
        mdhcal.view(calibration, measurements, pose=2.5)
    for factor, expected in [(-1.0, "expected a factor > 0, got -1"), (0.0, "expected a factor > 0, got 0")]:
        with pytest.raises(OptionsError, match=f"option 'magnify': {expected}"):
            mdhcal.view(calibration, measurements, magnify=factor)
    with pytest.raises(OptionsError, match=r"option 'magnify': expected a number \(not NaN\), got nan"):
        mdhcal.view(calibration, measurements, magnify=float("nan"))


@pytest.mark.parametrize("params", ["", " , ", []])
def test_an_empty_parameter_list_is_refused_not_the_default(loaded, params, data: Path, tmp_path: Path) -> None:
    """params=[] (or --params "" from an unset shell variable) identified the default 25 parameters silently."""
    robot, measurements, _ = loaded
    with pytest.raises(OptionsError, match="option 'params': .* selects no parameter"):
        mdhcal.calibrate(robot, measurements, params=params)
    if isinstance(params, str):
        code, _, err = run("identify", "--data", data, "--out", tmp_path / "calib", "--params", params, "-q")
        assert code == 2 and "argument --params:" in err and "selects no parameter" in err
        assert not (tmp_path / "calib").exists()


def test_update_names_a_missing_calibration_or_data(loaded) -> None:
    """update(None, data) was pathlib's TypeError, update(calibration, None) an AttributeError in check_fit."""
    _, measurements, calibration = loaded
    with pytest.raises(InputError, match=r"expected a path \(a str or pathlib.Path\), got None") as caught:
        mdhcal.update(None, measurements)
    assert caught.value.field == "calibration"
    with pytest.raises(InputError, match=r"expected a MeasurementSet \(mdhcal.load_measurements\), got NoneType"):
        mdhcal.update(calibration, None)


@pytest.mark.parametrize(
    ("option", "value", "expected"),
    [
        ("payloads_kg", "0,210", r"expected payloads \[kg\], got '0,210'"),
        ("payloads_kg", [float("nan")], r"expected payloads >= 0 kg, got \[nan\]"),
        ("transform_tracker_to_base", np.eye(3), "expected a 4x4 rigid transform"),
        ("transform_tracker_to_base", 2.0 * np.eye(4), "expected a 4x4 rigid transform"),
        ("target_offsets", "60,40,100", r"expected sphere offsets \[m\] of shape \(S, 3\)"),
        ("compliance", {9: 1e-7}, r"expected joints 1..6 and compliances >= 0 rad/\(N m\), got 9: 1e-07"),
        ("compliance", {2: float("nan")}, r"expected joints 1..6 and compliances >= 0 rad/\(N m\), got 2: nan"),
    ],
)
def test_simulate_options_of_the_wrong_kind_name_the_option(loaded, option: str, value, expected: str) -> None:
    """Raw TypeError ('<=' between str and float), IndexError (a (3, 3) transform, joint 9) or ValueError from
    numpy; twice the identity as the tracker pose and a NaN compliance simulated nonsense silently."""
    robot = loaded[0]
    with pytest.raises(OptionsError, match=f"option '{option}': {expected}"):
        mdhcal.simulate(robot, 5, **{option: value})


def test_simulate_refuses_a_nan_error_of_a_mapping(loaded) -> None:
    """errors={'dd2': nan} simulated every point NaN (a file's NaN is refused on reading)."""
    with pytest.raises(mdhcal.MdhcalError, match="field 'dd2': expected a finite number"):
        mdhcal.simulate(loaded[0], 5, errors={"dd2": float("nan")})


def test_sensitivity_and_plan_name_text_given_for_numbers(loaded) -> None:
    """sensitivity(target_offsets='a') was numpy's ValueError; plan_poses(tracker_position='1,2,3') said
    'cannot plan 5 poses: could not convert string to float' without naming the option."""
    robot = loaded[0]
    with pytest.raises(OptionsError, match=r"option 'target_offsets': the sphere offsets must be numbers"):
        mdhcal.sensitivity(robot, target_offsets="a")
    with pytest.raises(OptionsError, match=r"option 'tracker_position': expected a position \[m\] of shape \(3,\)"):
        mdhcal.plan_poses(robot, 5, pool_size=50, tracker_position="1,2,3")
