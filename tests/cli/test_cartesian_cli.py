"""``mdhcal compensate --poses``: TCP poses in a work frame for a tool, the file written, refused rows."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mdhcal.calibration.files import load_calibration
from mdhcal.model.rotations import transform_from_xyz_rpy

from ..helpers import run

WORK_ARG, TOOL_ARG = "2000,0,200,0,0,10", "50,0,350,0,30,0"  # mm and deg
WORK = transform_from_xyz_rpy([2.0, 0.0, 0.2], np.radians([0.0, 0.0, 10.0]))
TOOL = transform_from_xyz_rpy([0.05, 0.0, 0.35], np.radians([0.0, 30.0, 0.0]))


@pytest.fixture(scope="module")
def calibration_file(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("cart")
    assert run("simulate", "--poses", 30, "--seed", 4, "-o", folder / "data.csv", "-q")[0] == 0
    code, _, err = run("identify", "--data", folder / "data.csv", "--out", folder / "calib", "-q")
    assert code == 0, err
    return folder / "calib" / "calibration.yaml"


def programmed(calibration: Path, q_deg: np.ndarray) -> np.ndarray:
    """TCP poses in the work frame of the nominal model at q (the program a CAM tool would write)."""
    nominal = load_calibration(calibration).nominal_robot()
    return np.linalg.inv(WORK) @ nominal.flange_poses(np.radians(q_deg)) @ TOOL


def test_compensate_poses_writes_the_poses_to_send(calibration_file: Path, tmp_path: Path) -> None:
    q_deg = np.array([[0.0, 20.0, -10.0, 5.0, 60.0, 10.0], [5.0, 25.0, -5.0, -10.0, 50.0, 0.0]])
    program = programmed(calibration_file, q_deg)
    h = np.sqrt(0.5)
    lines = ["pose,x_mm,y_mm,z_mm,qw,qx,qy,qz,payload_kg,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg"]
    for k, pose in enumerate(program):
        x, y, z, w = Rotation.from_matrix(pose[:3, :3]).as_quat()
        cells = [f"P{k}", *(pose[:3, 3] * 1e3), w, x, y, z, 0.0, *(q_deg[k] + 1.0)]
        lines.append(",".join(str(c) for c in cells))
    lines.append(f"FAR,5000,0,0,{h},{h},0,0,0,,,,,,")  # 5 m away: unreachable
    poses = tmp_path / "program.csv"
    poses.write_text("\n".join(lines) + "\n")
    out = tmp_path / "sent.csv"
    argv = ["compensate", "--calibration", calibration_file, "--poses", poses, "--work", WORK_ARG, "--tool", TOOL_ARG]
    code, stdout, err = run(*argv, "-o", out)
    assert code == 0 and "3 poses, 2 ok" in stdout and "1 of 3 poses are not ok (FAR)" in err
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0])[:8] == ["pose", "payload_kg", "x_mm", "y_mm", "z_mm", "qw", "qx", "qy"]
    assert list(rows[0])[-3:] == ["position_error_mm", "orientation_error_deg", "status"]
    assert (
        rows[2]["status"].startswith("unreachable by the nominal model") and rows[2]["x_mm"] == rows[2]["q1_deg"] == ""
    )
    calibration = load_calibration(calibration_file)
    q = np.radians([[float(r[f"q{j}_deg"]) for j in range(1, 7)] for r in rows[:2]])
    np.testing.assert_allclose(q, np.radians(q_deg), atol=np.radians(1.0))  # the guessed branch, corrected a little
    sent = np.linalg.inv(WORK) @ calibration.nominal_robot().flange_poses(q) @ TOOL
    np.testing.assert_allclose(
        [[float(r[c]) for c in ("x_mm", "y_mm", "z_mm")] for r in rows[:2]], sent[:, :3, 3] * 1e3, atol=1e-6
    )
    reached = np.linalg.inv(WORK) @ calibration.corrected_robot().flange_poses(q) @ TOOL  # geometric calibration
    np.testing.assert_allclose(reached[:, :3, 3], program[:, :3, 3], atol=1e-6)
    assert np.abs(sent[:, :3, 3] - program[:, :3, 3]).max() > 1e-4  # the sent poses differ from the program
    programmed_q = np.array([[float(c) for c in line.split(",")[4:8]] for line in lines[1:3]])
    sent_q = np.array([[float(r[c]) for c in ("qw", "qx", "qy", "qz")] for r in rows[:2]])
    assert np.all(np.sum(sent_q * programmed_q, axis=1) > 0.9999)  # within 1.6 deg of the program, with its sign
    w, x, y, z = sent_q.T  # the sent quaternion is the rotation of the sent pose
    rotation = Rotation.from_quat(np.column_stack([x, y, z, w])).as_matrix()
    np.testing.assert_allclose(rotation, sent[:, :3, :3], atol=1e-12)
    code, _, err = run(*argv, "-o", out, "--path")  # as a path, the same file is written again (it is mdhcal's)
    assert code == 0


def test_compensate_a_path_in_rpy(calibration_file: Path, tmp_path: Path) -> None:
    q_deg = np.array([0.0, 20.0, -10.0, 5.0, 60.0, 10.0])
    program = np.repeat(programmed(calibration_file, q_deg[None]), 20, axis=0)
    program[:, 1, 3] += np.arange(20) * 1e-3  # 20 points 1 mm apart along the work y axis
    rpy = np.degrees([Rotation.from_matrix(p[:3, :3]).as_euler("xyz") for p in program])  # URDF rpy: extrinsic xyz
    lines = ["x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg"]
    lines += [",".join(str(c) for c in [*(p[:3, 3] * 1e3), *r, *q_deg]) for p, r in zip(program, rpy, strict=True)]
    poses = tmp_path / "path.csv"
    poses.write_text("\n".join(lines) + "\n")
    argv = ["compensate", "--calibration", calibration_file, "--poses", poses, "--work", WORK_ARG, "--tool", TOOL_ARG]
    code, stdout, _ = run(*argv, "--path", "-o", tmp_path / "sent.csv")
    assert code == 0 and "20 poses, 20 ok" in stdout
    rows = list(csv.DictReader((tmp_path / "sent.csv").open()))
    assert list(rows[0])[:7] == ["pose", "x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"]
    q = np.radians([[float(r[f"q{j}_deg"]) for j in range(1, 7)] for r in rows])
    sent = np.linalg.inv(WORK) @ load_calibration(calibration_file).nominal_robot().flange_poses(q) @ TOOL
    written = np.radians([[float(r[c]) for c in ("roll_deg", "pitch_deg", "yaw_deg")] for r in rows])
    np.testing.assert_allclose(Rotation.from_euler("xyz", written).as_matrix(), sent[:, :3, :3], atol=1e-12)
    assert np.abs(np.diff(q, axis=0)).max() < np.radians(0.2)  # continuous along the path


def test_compensate_needs_targets_or_poses(calibration_file: Path, tmp_path: Path) -> None:
    code, _, err = run("compensate", "--calibration", calibration_file, "-o", tmp_path / "x.csv")
    assert code == 2 and "--targets" in err and "--poses" in err
    code, _, err = run(
        "compensate", "--calibration", calibration_file, "--poses", "p.csv", "--work", "1,2,3", "-o", "x"
    )
    assert code == 2 and "X,Y,Z,ROLL,PITCH,YAW" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n1,2,3,0,zero,0\n")
    code, _, err = run("compensate", "--calibration", calibration_file, "--poses", bad, "-o", tmp_path / "y.csv")
    assert code == 1 and "bad.csv, line 2, field 'pitch_deg': not a number" in err
