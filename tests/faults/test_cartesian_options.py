"""Class B: compensate's Cartesian options (--work, --tool, --path) with joint targets are a usage error,
never ignored unsaid; no output file written."""

from __future__ import annotations

from pathlib import Path

import pytest

from ..helpers import one_error_line, run


@pytest.mark.parametrize("option", [("--work", "0,0,100,0,0,90"), ("--tool", "0,0,150,0,0,0"), ("--path",)])
def test_a_cartesian_option_with_joint_targets_is_a_usage_error(tmp_path: Path, calibrated: Path, option) -> None:
    targets = tmp_path / "program.csv"
    targets.write_text("q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n10,-20,30,40,50,60\n", encoding="utf-8")
    out = tmp_path / "commands.csv"
    argv = ["compensate", "--calibration", calibrated / "calibration.yaml", "--targets", targets, "-o", out, *option]
    code, stdout, err = run(*argv)
    assert code == 2 and stdout == "" and not out.exists()
    assert f"argument {option[0]}: goes with --poses (TCP poses), not with --targets (joint targets)" in err
    assert "Traceback" not in err


# --- far positions in a TCP-pose file and far --work/--tool origins (1e300 overflowed into RuntimeWarning lines) ---

POSES = "pose,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\nP1,1500,300,1200,180,0,0\nP2,{x},300,1200,180,0,0\n"


@pytest.mark.parametrize(("x", "shown"), [("1e300", "1e+300"), ("-10000001", "-1e+07")])
def test_a_tcp_position_beyond_10_km_is_refused_with_file_line_field(tmp_path: Path, calibrated: Path, x, shown):
    poses = tmp_path / "program.csv"
    poses.write_text(POSES.format(x=x), encoding="utf-8")
    out = tmp_path / "commands.csv"
    code, _, err = run("compensate", "--calibration", calibrated / "calibration.yaml", "--poses", poses, "-o", out)
    assert code == 1
    one_error_line(err, f"{poses}, line 3, field 'x_mm': {shown} mm is more than 10000 m from the base")
    assert not out.exists()


@pytest.mark.parametrize("flag", ["--work", "--tool"])
def test_a_frame_origin_beyond_10_km_is_refused_in_one_line(tmp_path: Path, calibrated: Path, flag) -> None:
    poses = tmp_path / "program.csv"
    poses.write_text(POSES.format(x="1500"), encoding="utf-8")
    out = tmp_path / "commands.csv"
    argv = ["compensate", "--calibration", calibrated / "calibration.yaml", "--poses", poses, "-o", out]
    code, _, err = run(*argv, flag, "0,1e300,0,0,0,0")
    assert code == 1
    one_error_line(err, f"the {flag[2:]} frame's origin is 1e+300 mm away, more than 10000 m")
    assert not out.exists()
    code, _, err = run(*argv, flag, "0,9999999,0,0,0,0")  # within 10 km: solved, and each row has its status
    assert code in (0, 1) and "RuntimeWarning" not in err and "frame's origin" not in err
