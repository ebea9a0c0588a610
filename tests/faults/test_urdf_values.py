"""Class C: every numeric URDF value (limits, origins, inertias, masses, geometry) checked and refused with the
file, the line, the element and the value; never replaced by a default, never an internal error."""

from __future__ import annotations

from pathlib import Path

import pytest

from mdhcal.exceptions import InputError, ModelError
from mdhcal.model.extract import extract_mdh
from mdhcal.model.robot import Robot
from mdhcal.model.urdf import load_urdf
from mdhcal.resources import default_model_path

from ..helpers import one_error_line, run

URDF = default_model_path().with_name("kr210_r2700.urdf")
J2_LIMIT = 'lower="-0.8726646259971648" upper="1.4835298641951802"'


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = URDF.read_text(encoding="utf-8")
    assert text.count(old) >= 1, old
    path = tmp_path / "robot.urdf"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return path


def _line_of(path: Path, fragment: str) -> int:
    return next(i for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if fragment in line)


CASES = [
    (J2_LIMIT, 'lower="nan" upper="1.4835298641951802"', "joint 'joint_2': limit lower=\"nan\" is not a finite number"),
    (J2_LIMIT, 'lower="-inf" upper="1.4835298641951802"', "joint 'joint_2': limit lower=\"-inf\" is not a finite"),
    (J2_LIMIT, 'lower="1.6" upper="1.4835298641951802"', 'limit lower="1.6" is above upper="1.4835298641951802"'),
    (
        'effort="15000.0" velocity="1.76',
        'effort="-1" velocity="1.76',
        "joint 'joint_2': limit effort=\"-1\" is negative",
    ),
    ('<mass value="170.0"/>', '<mass value="nan"/>', "link 'link_2' inertial: mass value=\"nan\" is not a finite"),
    ('<mass value="170.0"/>', '<mass value="-170"/>', "link 'link_2' inertial: mass value=\"-170\" is negative"),
    ('ixx="19.7"', 'ixx="-19.7"', "link 'link_2' inertial: inertia ixx=\"-19.7\" is negative"),
    ('iyy="1.9"', 'iyy="1e400"', 'inertia iyy="1e400" is not a finite number'),
    ('<origin xyz="0.0 -0.5750000000000001 0.0"', '<origin xyz="0.0 nan 0.0"', "link 'link_2' inertial: origin xyz"),
    (
        'radius="0.12" length="0.18"',
        'radius="0.12" length="inf"',
        'cylinder length="inf" is not a number, finite and not negative',
    ),
    ('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 0 0"/>', 'axis xyz="0 0 0" is zero'),
]
# Finite, but beyond any robot: 1e300 overflowed the kinematics (Pinocchio's parser printed its own errors and the
# data were blamed for their units); a limit of 1e300 was refused after the fit, as a field of no file.
HUGE = [
    (
        '<origin xyz="0.041 0.0 0.0"',
        '<origin xyz="1e300 0.0 0.0"',
        "joint 'joint_4': origin xyz=\"1e300 0.0 0.0\" is beyond +-100 m",
    ),
    ('<origin xyz="0.041 0.0 0.0"', '<origin xyz="0.0 -100.5 0.0"', 'origin xyz="0.0 -100.5 0.0" is beyond +-100 m'),
    (
        '<origin xyz="0.041 0.0 0.0" rpy="-1.5707963267948966',
        '<origin xyz="0.041 0.0 0.0" rpy="63',
        "joint 'joint_4': origin rpy=\"63 -0.0 0.0\" is beyond",
    ),
    (
        J2_LIMIT,
        'lower="-1e300" upper="1.4835298641951802"',
        "joint 'joint_2': limit lower=\"-1e300\" is beyond +-62.8319 rad",
    ),
    ('<origin xyz="0.0 -0.5750000000000001 0.0"', '<origin xyz="0.0 -1e200 0.0"', "link 'link_2' inertial: origin xyz"),
]
CASES += HUGE


@pytest.mark.parametrize(("old", "new", "fragment"), CASES)
def test_a_bad_value_is_refused_with_file_line_element_and_value(tmp_path, old, new, fragment) -> None:
    path = _edited(tmp_path, old, new)
    for read in (load_urdf, Robot.from_urdf):
        with pytest.raises(InputError) as caught:
            read(path)
        assert fragment in str(caught.value) and caught.value.path == path, str(caught.value)
        assert caught.value.line == _line_of(path, new)


@pytest.mark.parametrize(("old", "new", "fragment"), CASES[:3])
def test_identify_with_a_bad_limit_gives_one_line(tmp_path, old, new, fragment) -> None:
    """``--urdf`` with ``lower="-inf"`` was an internal error, ``nan`` and lower > upper became +-180 deg."""
    path = _edited(tmp_path, old, new)
    data = tmp_path / "sim.csv"
    assert run("simulate", "--poses", 12, "-o", data, "-q")[0] == 0
    code, _, err = run(
        "identify",
        "--urdf",
        path,
        "--base-frame",
        "base_link",
        "--tip-frame",
        "flange",
        "--data",
        data,
        "--out",
        tmp_path / "out",
        "-q",
    )
    assert code != 0
    one_error_line(err, str(path), fragment)
    assert not (tmp_path / "out").exists()


def test_equal_limits_on_a_chain_joint_are_refused(tmp_path) -> None:
    """Equal limits were replaced by +-180 deg in silence; the chain's joint must move."""
    path = _edited(tmp_path, J2_LIMIT, 'lower="0.5" upper="0.5"')
    with pytest.raises(ModelError, match="joint 'joint_2': limit lower=0.5 is not below upper=0.5"):
        extract_mdh(path, "base_link", "flange")


def test_the_shipped_urdf_and_a_mesh_scale_of_one_number_pass(tmp_path) -> None:
    load_urdf(URDF)
    path = _edited(tmp_path, '<cylinder radius="0.12" length="0.18"/>', '<mesh filename="a.stl" scale="0.001"/>')
    load_urdf(path)
    table = extract_mdh(URDF, "base_link", "flange").table
    assert table.links[1].q_min == pytest.approx(-0.8726646259971648)  # the file's limit, not a default


@pytest.mark.parametrize(("old", "new", "fragment"), [HUGE[0], HUGE[3]], ids=["origin", "limit"])
def test_identify_with_a_huge_urdf_value_gives_one_line_naming_the_urdf(tmp_path, old, new, fragment) -> None:
    path = _edited(tmp_path, old, new)
    data = tmp_path / "sim.csv"
    assert run("simulate", "--poses", 12, "-o", data, "-q")[0] == 0
    argv = ("--urdf", path, "--base-frame", "base_link", "--tip-frame", "flange", "--data", data)
    code, _, err = run("identify", *argv, "--out", tmp_path / "out", "-q", "--no-report")
    assert code == 1
    one_error_line(err, f"{path}, line {_line_of(path, new)}", fragment)
    assert not (tmp_path / "out").exists()


def test_a_urdf_value_at_the_bounds_passes(tmp_path) -> None:
    """100 m and ten turns are within the bounds (the shipped arm, moved, still loads)."""
    path = _edited(
        tmp_path, '<origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>', '<origin xyz="100 0.0 0.0" rpy="62.8 0 0"/>'
    )
    load_urdf(path)
