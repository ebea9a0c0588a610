"""Temperature columns: temp_c (and its older name temperature_c), temp1_c..tempN_c, their bounds, in every row file."""

from __future__ import annotations

import numpy as np
import pytest

from mdhcal.exceptions import InputError
from mdhcal.measurements import load_measurements
from mdhcal.measurements.poses import load_poses
from mdhcal.measurements.targets import load_targets
from mdhcal.measurements.writer import measurements_csv
from mdhcal.resources import load_default_table
from mdhcal.units import check_temperature_c

TABLE = load_default_table()
JOINTS = "q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg"
ROW = "0,10,-20,30,40,50"


def _write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_one_temperature_per_row_and_its_older_name(tmp_path):
    for name in ("temp_c", "temperature_c"):
        path = _write(tmp_path, f"{JOINTS},x_mm,y_mm,z_mm,{name}\n{ROW},1000,0,1500,21.5\n{ROW},1000,0,1500,-3\n")
        np.testing.assert_array_equal(load_measurements(path, TABLE).temperature_c, [21.5, -3.0])


def test_one_temperature_per_joint_and_the_round_trip(tmp_path):
    per_joint = ",".join(f"temp{j}_c" for j in (6, 5, 4, 3, 2, 1))  # any order: the joint number counts
    path = _write(tmp_path, f"{JOINTS},x_mm,y_mm,z_mm,{per_joint}\n{ROW},1000,0,1500,26,25,24,23,22,21\n")
    data = load_measurements(path, TABLE)
    np.testing.assert_array_equal(data.temperature_c, [[21, 22, 23, 24, 25, 26]])
    text = measurements_csv(data, table=TABLE)
    assert text.splitlines()[0].endswith("temp1_c,temp2_c,temp3_c,temp4_c,temp5_c,temp6_c")
    again = load_measurements(_write(tmp_path, text, "again.csv"), TABLE)
    np.testing.assert_array_equal(again.temperature_c, data.temperature_c)


@pytest.mark.parametrize(
    ("cell", "words"),
    [("-60", "outside -50..100 deg C"), ("294.15", "kelvin or Fahrenheit"), ("warm", "not a number")],
)
def test_a_temperature_no_robot_works_at_names_file_line_and_column(tmp_path, cell, words):
    path = _write(
        tmp_path, f"# a comment\n{JOINTS},x_mm,y_mm,z_mm,temp_c\n{ROW},1000,0,1500,20\n{ROW},1000,0,1500,{cell}\n"
    )
    with pytest.raises(InputError, match=words) as err:
        load_measurements(path, TABLE)
    assert (err.value.path, err.value.line, err.value.field) == (path, 4, "temp_c")


@pytest.mark.parametrize(
    ("columns", "cells", "field", "words"),
    [
        ("temp_c,temp1_c", "20,20", "temp1_c", "not both"),
        ("temp_c,temperature_c", "20,20", "temperature_c", "not both"),
        ("temp1_c,temp2_c", "20,20", "temp3_c", "every joint"),
        (",".join(f"temp{j}_c" for j in range(1, 8)), ",".join(["20"] * 7), "temp7_c", "no joint 7"),
    ],
)
def test_a_header_that_does_not_give_one_form_whole(tmp_path, columns, cells, field, words):
    path = _write(tmp_path, f"{JOINTS},x_mm,y_mm,z_mm,{columns}\n{ROW},1000,0,1500,{cells}\n")
    with pytest.raises(InputError, match=words) as err:
        load_measurements(path, TABLE)
    assert (err.value.line, err.value.field) == (1, field)


def test_targets_and_tcp_poses_carry_temperatures(tmp_path):
    targets = load_targets(_write(tmp_path, f"pose,{JOINTS},temp_c\nA,{ROW},31.5\n", "targets.csv"), TABLE)
    np.testing.assert_array_equal(targets.temperature_c, [31.5])
    poses_text = "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg," + ",".join(f"temp{j}_c" for j in range(1, 7))
    poses = load_poses(_write(tmp_path, poses_text + "\nA,1500,0,1200,0,90,0,20,21,22,23,24,25\n", "poses.csv"), TABLE)
    np.testing.assert_array_equal(poses.temperature_c, [[20, 21, 22, 23, 24, 25]])
    with pytest.raises(InputError, match="outside") as err:
        load_targets(_write(tmp_path, f"pose,{JOINTS},temp_c\nA,{ROW},120\n", "hot.csv"), TABLE)
    assert (err.value.line, err.value.field) == (2, "temp_c")


def test_the_one_bound_check():
    assert check_temperature_c(21) == 21.0
    with pytest.raises(InputError, match="-300 deg C is outside") as err:
        check_temperature_c(-300, field="reference_temperature_c", line=7)
    assert (err.value.line, err.value.field) == (7, "reference_temperature_c")
