"""Real data: the TIAGo motion-capture benchmark (FIGAROH's protocol), as a regression guard."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from .. import tiago as tiago_data

pytestmark = pytest.mark.skipif(not tiago_data.available(), reason=f"TIAGo data not found in {tiago_data.DATA}")


@pytest.fixture(scope="module")
def tiago(tmp_path_factory):
    return tiago_data.load(tmp_path_factory.mktemp("tiago"))


def test_the_real_data_load_through_the_csv_reader(tiago) -> None:
    extraction, robot, train, check = tiago
    assert (len(train), len(check)) == (37, 62)
    assert train.frame == "tracker" and train.n_targets == 4
    assert robot.table.links[0].is_prismatic and robot.nq == 8
    # 4 markers of one rigid body: their distances never change
    spread = np.linalg.norm(train.points[:, 0] - train.points[:, 2], axis=1)
    assert np.ptp(spread) < 1e-6  # below a micrometre


def test_beats_figaroh_with_fewer_parameters(tiago, tmp_path: Path) -> None:
    extraction, robot, train, check = tiago
    model = tiago_data.models(robot.table)["cross-validated MD-H subset"]
    row = tiago_data.evaluate(robot, train, check, model)
    # FIGAROH: 30 parameters, 3.22 mm validation RMSE, 12.23 mm max (marker BL)
    assert row["parameters"] < 30
    assert row["rmse"] < 3.05e0  # reached: 3.02 mm
    assert row["max"] < 12.23
    # and the corrected URDF of this robot reproduces the identified model
    from mdhcal.model.robot import Robot
    from mdhcal.model.urdf_correction import corrected_urdf_xml

    text = corrected_urdf_xml(tiago_data.DATA / tiago_data.URDF, extraction, row["result"].corrected_table)
    path = tmp_path / "tiago_corrected.urdf"
    path.write_text(text)
    corrected = Robot.from_urdf(path)
    import pinocchio as pin

    q_model = check.q[:5]
    expected = row["result"].corrected_robot(robot).flange_poses(q_model)
    for qk, pose in zip(q_model, expected):
        full = pin.neutral(corrected.model)
        for name, value in zip(robot.table.joint_names, qk):
            full[corrected.model.idx_qs[corrected.model.getJointId(name)]] = value
        got = corrected.frame_placement(full, tiago_data.TIP_FRAME)
        np.testing.assert_allclose(got, pose, atol=1e-9)


def test_registration_only_and_offsets_are_worse(tiago) -> None:
    _, robot, train, check = tiago
    models = tiago_data.models(robot.table)
    rmse = {name: tiago_data.evaluate(robot, train, check, p)["rmse"] for name, p in models.items()}
    assert rmse["registration only"] > rmse["joint offsets"] > rmse["cross-validated MD-H subset"]


@pytest.mark.slow  # end to end on real data (TIAGo, --select cv, about 8 s): .ci/run runs it after the README's command
def test_identify_select_cv_through_the_cli(tiago, tmp_path: Path) -> None:
    """``mdhcal identify --select cv`` on the 11-30 CSV keeps a few gravity columns; scored on marker BL of 11-26."""
    import json

    from mdhcal.calibration.files import load_calibration
    from mdhcal.identification.cross_validation import gravity_joints
    from mdhcal.units import MM

    from ..helpers import run

    extraction, robot, train, check = tiago
    # the torso lifts along gravity and arm_1 turns about it: the gravity candidates are arm_2 to arm_7
    assert gravity_joints(robot, train.q) == (3, 4, 5, 6, 7, 8)
    csv_path = tiago_data.convert(tiago_data.DATA / tiago_data.TRAIN, tmp_path / "tiago.csv", robot.table.joint_names)
    code, stdout, err = run(
        "identify",
        "--urdf",
        tiago_data.DATA / tiago_data.URDF,
        "--base-frame",
        tiago_data.BASE_FRAME,
        "--tip-frame",
        tiago_data.TIP_FRAME,
        "--data",
        csv_path,
        "--out",
        tmp_path / "calib",
        "--limit-margin-mm",
        1,
        "--select",
        "cv",
        "--no-report",
        "--json",
    )
    assert code == 0, err
    choice = json.loads(stdout)["model_selection"]
    cv = {c["name"]: c for c in choice["candidates"]}
    assert choice["chosen"] == "geometric + gravity, forward subset"
    kept = [n for n in choice["parameters"] if n.startswith("g")]
    offered = cv["geometric + gravity"]["n_parameters"] - cv["geometric"]["n_parameters"]
    assert 0 < len(kept) <= 5 < offered  # a few of the 42 gravity columns of arm_2 to arm_7
    # what the choice saw (11-30 only): below the MD-H subset's CV RMSE by more than one standard error
    md_h = cv["geometric, forward subset"]
    assert choice["predicted_rmse_mm"] < md_h["cv_rmse_mm"] - md_h["cv_rmse_se_mm"]
    assert "the CV estimate rests on extrapolation" in err and "arm_3_joint" in err
    calibration = load_calibration(tmp_path / "calib" / "calibration.yaml")
    marker_bl = np.linalg.norm(calibration.residuals(check)[:, 0], axis=1) / MM
    assert np.sqrt(np.mean(marker_bl**2)) < 2.8  # reached: 2.75 mm (issue 15 asks for 3.0; the MD-H subset: 3.02)
