"""TCP pose CSV files: values, conventions, and one error per bad cell naming file, line and column."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from mdhcal import MdhTable
from mdhcal.exceptions import InputError
from mdhcal.measurements.poses import load_poses, matrix_to_quaternion, quaternion_to_matrix

HEADER_RPY = "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,payload_kg"


def write(tmp_path: Path, *lines: str) -> Path:
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll), written out (independent of the package)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def test_rpy_rows_in_si(tmp_path: Path, table: MdhTable) -> None:
    path = write(tmp_path, "# a program", HEADER_RPY, "A,1000,-200,300,10,20,30,105", "B,1,2,3,180,0,-90,0")
    poses = load_poses(path, table)
    assert poses.pose_ids == ("A", "B") and poses.lines == (3, 4) and poses.orientation == "rpy"
    np.testing.assert_allclose(poses.poses[0, :3, 3], [1.0, -0.2, 0.3])
    np.testing.assert_allclose(poses.poses[0, :3, :3], rpy_matrix(*np.radians([10, 20, 30])), atol=1e-15)
    np.testing.assert_allclose(poses.payload_kg, [105.0, 0.0])
    assert poses.q_guess is None


def test_quaternion_rows_and_guesses(tmp_path: Path, table: MdhTable) -> None:
    h = np.sqrt(0.5)
    header = "x_mm,y_mm,z_mm,qw,qx,qy,qz," + ",".join(f"q{j}_deg" for j in range(1, 7))
    path = write(tmp_path, header, f"0,0,0,{h},0,0,{h},0,10,20,30,40,50", "0,0,0,1,0,0,0,,,,,,")
    poses = load_poses(path, table)
    np.testing.assert_allclose(poses.poses[0, :3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(poses.q_guess[0], np.radians([0, 10, 20, 30, 40, 50]))
    assert np.all(np.isnan(poses.q_guess[1]))  # no guess in that row
    assert poses.pose_ids == ("1", "2") and poses.payload_kg is None


def test_quaternions_round_trip_with_their_sign() -> None:
    rng = np.random.default_rng(0)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    back = matrix_to_quaternion(quaternion_to_matrix(q), like=q)
    np.testing.assert_allclose(back, q, atol=1e-12)


@pytest.mark.parametrize(
    ("lines", "line", "field", "reason"),
    [
        ((HEADER_RPY, "A,1,2,x,0,0,0,0"), 2, "z_mm", "not a number"),
        ((HEADER_RPY, "A,1,2,3,0,,0,0"), 2, "pitch_deg", "empty cell"),
        ((HEADER_RPY, "A,1,2,3,0,0,0,-1"), 2, "payload_kg", "must be >= 0"),
        ((HEADER_RPY, "A,1,2,3,0,0,0,0", "A,1,2,3,0,0,0,0"), 3, "pose", "duplicate pose id"),
        ((HEADER_RPY, "A,1,2,3,0,0"), 2, "yaw_deg", "expected 8 cells"),
        (("x_mm,y_mm,z_mm,roll_deg,pitch_deg", "1,2,3,0,0"), 1, "yaw_deg", "missing required column"),
        (("x_mm,y_mm,roll_deg,pitch_deg,yaw_deg", "1,2,0,0,0"), 1, "z_mm", "missing required column"),
        (("x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,qw,qx,qy,qz",), 1, None, "both rpy and quaternion"),
        (("x_mm,y_mm,z_mm", "1,2,3"), 1, None, "no orientation"),
        (("x_mm,y_mm,z_mm,qw,qx,qy,qz", "1,2,3,0.5,0,0,0"), 2, "qw", "has norm 0.5"),
        (("x_mm,y_mm,z_mm,qw,qx,qy,qz", "1,2,3,0,0,0,0"), 2, "qw", "has norm 0,"),
        (("x_mm,y_mm,z_mm,qw,qx,qy,qz", "1,2,3,1,0,0,0", "1,2,3,0,1e308,1e308,0"), 3, "qw", "has norm inf"),
        (("x_mm,y_mm,z_mm,qw,qx,qy,qz,speed", "1,2,3,1,0,0,0,9"), 1, "speed", "unknown column"),
        (("x_mm,y_mm,z_mm,qw,qx,qy,qz,q1_deg", "1,2,3,1,0,0,0,9"), 1, "q2_deg", "needs every joint"),
        (
            ("x_mm,y_mm,z_mm,qw,qx,qy,qz," + ",".join(f"q{j}_deg" for j in range(1, 7)), "1,2,3,1,0,0,0,1,2,,4,5,6"),
            2,
            "q3_deg",
            "every joint or none",
        ),
    ],
)
def test_one_error_per_bad_cell(tmp_path: Path, table: MdhTable, lines, line, field, reason) -> None:
    path = write(tmp_path, *lines)
    with pytest.raises(InputError, match=reason) as caught, warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow is no warning line before the error
        load_poses(path, table)
    assert caught.value.path == path and caught.value.line == line and caught.value.field == field


def test_no_rows(tmp_path: Path, table: MdhTable) -> None:
    with pytest.raises(InputError, match="no data rows") as caught:
        load_poses(write(tmp_path, "# only", HEADER_RPY), table)
    assert caught.value.line == 2
