"""Class B: compensate's Cartesian options (--work, --tool, --path) with joint targets are a usage error,
never ignored unsaid; no output file written."""

from __future__ import annotations

from pathlib import Path

import pytest

from ..helpers import run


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
