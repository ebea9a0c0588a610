"""`mdhcal identify --urdf`: any serial robot from its URDF, on the real TIAGo data."""

from __future__ import annotations

import shutil

import numpy as np
import pinocchio as pin

from mdhcal.calibration.files import load_calibration
from mdhcal.cli import main

from . import tiago as tiago_data

FRAMES = ["--base-frame", tiago_data.BASE_FRAME, "--tip-frame", tiago_data.TIP_FRAME]


def _prepare(tmp_path):
    from mdhcal.model.extract import extract_mdh

    urdf = tmp_path / "tiago.urdf"
    shutil.copy(tiago_data.DATA / tiago_data.URDF, urdf)
    table = extract_mdh(urdf, tiago_data.BASE_FRAME, tiago_data.TIP_FRAME).table
    data = tiago_data.convert(tiago_data.DATA / tiago_data.TRAIN, tmp_path / "tiago.csv", table.joint_names)
    return urdf, data


def test_identify_from_any_urdf_writes_that_robot_corrected(tmp_path, capsys) -> None:
    urdf, data = _prepare(tmp_path)
    out = tmp_path / "calib"
    code = main(["identify", "--urdf", str(urdf), *FRAMES, "--data", str(data), "--out", str(out), "-q",
                 "--limit-margin-mm", "1", "--no-report"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    text = (out / "corrected.urdf").read_text()
    original = urdf.read_text()
    assert text.count("<gazebo") == original.count("<gazebo") > 0  # every other part of the file kept
    calibration = load_calibration(out / "calibration.yaml")
    corrected = pin.buildModelFromXML(text)
    data_model = corrected.createData()
    q = np.array([0.2, 1.0, -0.4, -0.6, 1.9, -0.5, 0.6, -0.5])
    full = pin.neutral(corrected)
    for name, value in zip(calibration.nominal_table.joint_names, q):
        full[corrected.idx_qs[corrected.getJointId(name)]] = value
    pin.framesForwardKinematics(corrected, data_model, full)
    tip = data_model.oMf[corrected.getFrameId(tiago_data.TIP_FRAME)].homogeneous
    np.testing.assert_allclose(tip, calibration.corrected_table.flange_transform(q), atol=1e-9)


def test_urdf_data_past_a_limit_and_usage_errors(tmp_path, capsys) -> None:
    urdf, data = _prepare(tmp_path)
    out = str(tmp_path / "calib")
    code = main(["identify", "--urdf", str(urdf), *FRAMES, "--data", str(data), "--out", out, "-q"])
    err = capsys.readouterr().err
    assert code == 1 and "line 6, field 'torso_lift_joint_m'" in err and "Traceback" not in err
    assert main(["identify", "--urdf", str(urdf), "--data", str(data), "--out", out]) == 2
    assert "needs --base-frame and --tip-frame" in capsys.readouterr().err
    code = main(["identify", "--urdf", str(urdf), "--base-frame", "nowhere", "--tip-frame", tiago_data.TIP_FRAME,
                 "--data", str(data), "--out", out, "-q"])  # fmt: skip
    assert code == 1 and "nowhere" in capsys.readouterr().err
