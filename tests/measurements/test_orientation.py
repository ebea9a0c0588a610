"""The orientation columns of a measurement CSV: a 6-DoF probe's rotation per pose, its sigma, and bad cells."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_robot
from mdhcal.exceptions import InputError
from mdhcal.measurements import load_measurements, measurements_csv
from mdhcal.model.rotations import rot_x, rot_y, rot_z

HEADER = "pose,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,x_mm,y_mm,z_mm"
JOINTS = "0,10,20,0,30,0,1000,0,1500"


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "data.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_quaternions_mix_with_position_only_rows_and_the_comment_gives_sigma(tmp_path, robot) -> None:
    half = np.sqrt(0.5)
    text = (
        f"# sigma_deg: 0.002\n{HEADER},qw,qx,qy,qz\nP1,{JOINTS},1,0,0,0\nP2,{JOINTS},,,,\n"
        f"P3,{JOINTS},{half:.6f},0,0,{half:.6f}\n"
    )
    data = load_measurements(_write(tmp_path, text), robot)
    assert data.oriented.tolist() == [True, False, True]
    np.testing.assert_allclose(data.orientations[0], np.eye(3))
    assert np.all(np.isnan(data.orientations[1]))
    np.testing.assert_allclose(data.orientations[2], rot_z(np.pi / 2), atol=1e-6)  # qw = qz = sqrt(1/2): 90 deg
    np.testing.assert_allclose(data.orientation_sigma[[0, 2]], np.radians(0.002))
    assert np.isnan(data.orientation_sigma[1])


def test_rpy_columns_follow_urdf_and_sigma_deg_per_row(tmp_path, robot) -> None:
    text = f"{HEADER},roll_deg,pitch_deg,yaw_deg,sigma_deg\nP1,{JOINTS},10,20,30,0.005\n"
    data = load_measurements(_write(tmp_path, text), robot)
    expected = rot_z(np.radians(30)) @ rot_y(np.radians(20)) @ rot_x(np.radians(10))  # R = Rz(yaw) Ry(pitch) Rx(roll)
    np.testing.assert_allclose(data.orientations[0], expected, atol=1e-12)
    np.testing.assert_allclose(data.orientation_sigma, [np.radians(0.005)])


def test_without_sigma_the_default_is_stated(tmp_path, robot) -> None:
    from mdhcal.measurements.orientation import DEFAULT_SIGMA_DEG

    data = load_measurements(_write(tmp_path, f"{HEADER},qw,qx,qy,qz\nP1,{JOINTS},1,0,0,0\n"), robot)
    np.testing.assert_allclose(data.orientation_sigma, [np.radians(DEFAULT_SIGMA_DEG)])


def test_a_written_set_reads_back(tmp_path, robot) -> None:
    text = f"{HEADER},roll_deg,pitch_deg,yaw_deg,sigma_deg\nP1,{JOINTS},10,-20,170,0.005\nP2,{JOINTS},,,,\n"
    data = load_measurements(_write(tmp_path, text), robot)
    again = load_measurements(_write(tmp_path, measurements_csv(data)), robot)
    np.testing.assert_allclose(again.orientations[0], data.orientations[0], atol=1e-14)
    assert np.all(np.isnan(again.orientations[1]))
    np.testing.assert_allclose(again.orientation_sigma[0], data.orientation_sigma[0], rtol=1e-14)


@pytest.mark.parametrize(
    ("columns", "row", "line", "field", "match"),
    [
        ("qw,qx,qy,qz", "1.01,0,0,0", 2, "qw", r"norm 1\.01, not 1"),
        ("qw,qx,qy,qz", "1,0,,0", 2, "qy", "orientation partly empty"),
        ("qw,qx,qy", "1,0,0", 1, "qz", "missing orientation column"),
        ("qw,qx,qy,qz,roll_deg", "1,0,0,0,0", 1, "qw", "not both"),
        ("qw,qx,qy,qz,sigma_deg", "1,0,0,0,0", 2, "sigma_deg", "sigma must be > 0"),
        ("qw,qx,qy,qz,sigma_deg", "1,0,0,0,", 2, "sigma_deg", "empty cell"),
        ("sigma_deg", "0.1", 1, None, "sigma_deg without orientation columns"),
    ],
)
def test_bad_orientation_cells_name_file_line_and_field(tmp_path, robot, columns, row, line, field, match) -> None:
    path = _write(tmp_path, f"{HEADER},{columns}\nP1,{JOINTS},{row}\n")
    with pytest.raises(InputError, match=match) as caught:
        load_measurements(path, robot)
    assert (caught.value.path, caught.value.line, caught.value.field) == (path, line, field)


def test_a_bad_sigma_comment_names_its_line(tmp_path, robot) -> None:
    path = _write(tmp_path, f"{HEADER},qw,qx,qy,qz\n# sigma_deg: fast\nP1,{JOINTS},1,0,0,0\n")
    with pytest.raises(InputError, match="expected a sigma in deg") as caught:
        load_measurements(path, robot)
    assert (caught.value.line, caught.value.field) == (2, "sigma_deg")


def test_orientation_does_not_go_with_numbered_spheres(tmp_path, robot) -> None:
    header = HEADER.replace("x_mm,y_mm,z_mm", "x1_mm,y1_mm,z1_mm")
    path = _write(tmp_path, f"{header},qw,qx,qy,qz\nP1,{JOINTS},1,0,0,0\n")
    with pytest.raises(InputError, match="not numbered spheres"):
        load_measurements(path, robot)


def test_joining_a_points_only_set_adds_position_only_rows(tmp_path, robot) -> None:
    from mdhcal.measurements import concatenate

    oriented = load_measurements(_write(tmp_path, f"{HEADER},qw,qx,qy,qz\nP1,{JOINTS},1,0,0,0\n"), robot)
    plain = load_measurements(_write(tmp_path, f"{HEADER}\nP2,{JOINTS}\n"), robot)
    joined = concatenate(plain, oriented)
    assert joined.oriented.tolist() == [False, True]
    np.testing.assert_allclose(joined.orientations[1], np.eye(3))
    assert plain.orientations is None and concatenate(plain, replace(plain, pose_ids=("P3",))).orientations is None
