"""`mdhcal identify --urdf`: any serial robot from its URDF, on the real TIAGo data."""

from __future__ import annotations

import csv
import json
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from mdhcal.calibration.files import load_calibration
from mdhcal.cli import main

from .. import tiago as tiago_data
from ..helpers import run

FRAMES = ["--base-frame", tiago_data.BASE_FRAME, "--tip-frame", tiago_data.TIP_FRAME]


def _prepare(tmp_path):
    from mdhcal.model.extract import extract_mdh

    urdf = tmp_path / "tiago.urdf"
    shutil.copy(tiago_data.DATA / tiago_data.URDF, urdf)
    table = extract_mdh(urdf, tiago_data.BASE_FRAME, tiago_data.TIP_FRAME).table
    data = tiago_data.convert(tiago_data.DATA / tiago_data.TRAIN, tmp_path / "tiago.csv", table.joint_names)
    return urdf, data


def _json_of(argv: list[str]) -> dict:
    """main(argv) with --json: its stdout, parsed."""
    code, out, err = run(*argv, "--json")
    assert code == 0, err
    return json.loads(out)


@pytest.fixture(scope="module")
def tiago_identified(tmp_path_factory) -> tuple[Path, Path, Path, dict]:
    """(URDF, data CSV, output folder, JSON) of one identification of the TIAGo data, read with a 1 mm margin."""
    tmp_path = tmp_path_factory.mktemp("tiago")
    urdf, data = _prepare(tmp_path)
    out = tmp_path / "calib"
    result = _json_of(
        [
            "identify",
            "--urdf",
            str(urdf),
            *FRAMES,
            "--data",
            str(data),
            "--out",
            str(out),
            "-q",
            "--limit-margin-mm",
            "1",
            "--no-report",
        ]
    )
    return urdf, data, out, result


@pytest.fixture(scope="module")
def tiago_calibration(tiago_identified) -> tuple[Path, Path, Path]:
    """(URDF, data CSV, output folder) of :func:`tiago_identified`."""
    return tiago_identified[:3]


def test_identify_from_any_urdf_writes_that_robot_corrected(tiago_calibration) -> None:
    urdf, _, out = tiago_calibration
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
    code = main(
        [
            "identify",
            "--urdf",
            str(urdf),
            "--base-frame",
            "nowhere",
            "--tip-frame",
            tiago_data.TIP_FRAME,
            "--data",
            str(data),
            "--out",
            out,
            "-q",
        ]
    )
    assert code == 1 and "nowhere" in capsys.readouterr().err


# --- the limit margin reads the data and is never stored; compensate keeps the file's columns ---------------


def _urdf_limits(path: Path, joint: str) -> tuple[float, float]:
    """(lower, upper) of a joint, read from the URDF's XML."""
    limit = next(j for j in ET.parse(path).getroot().iter("joint") if j.get("name") == joint).find("limit")
    return float(limit.get("lower")), float(limit.get("upper"))


def test_the_limit_margin_is_not_written_into_the_calibration(tiago_calibration) -> None:
    from mdhcal.model.mdh_yaml import load_mdh_yaml

    urdf, data, out = tiago_calibration
    assert data.read_text().count("0.35018063257809234") == 1  # the data do sit 0.18 mm past the limit
    assert _urdf_limits(urdf, "torso_lift_joint") == (0.0, 0.35)
    tables = {
        "calibration.yaml": load_calibration(out / "calibration.yaml").nominal_table,
        "corrected.mdh.yaml": load_mdh_yaml(out / "corrected.mdh.yaml"),
    }
    for name, table in tables.items():
        for link in table.links:
            assert (link.q_min, link.q_max) == pytest.approx(_urdf_limits(urdf, link.joint_name), abs=1e-12), name
    assert _urdf_limits(out / "corrected.urdf", "torso_lift_joint") == (0.0, 0.35)


def test_validate_on_the_identification_poses_gives_identify_before(tiago_identified, capsys) -> None:
    _, data, out, identified = tiago_identified
    calibration = str(out / "calibration.yaml")
    assert main(["validate", "--calibration", calibration, "--data", str(data)]) == 1  # past the real limit
    assert "0.350181 m is above the upper limit 0.35 m of torso_lift_joint" in capsys.readouterr().err
    validated = _json_of(["validate", "--calibration", calibration, "--data", str(data), "--limit-margin-mm", "1"])
    assert identified["before"]["rmse_mm"] == pytest.approx(4.337, abs=1e-3)
    for stage in ("before", "after"):
        for key in ("mean_mm", "max_mm", "rmse_mm"):
            assert validated[stage][key] == pytest.approx(identified[stage][key], abs=1e-5), (stage, key)


def _tiago_targets(data: Path, path: Path) -> Path:
    """The first 5 poses of the data (pose 02 is 0.18 mm past the torso limit), and pose 00 with the torso at
    349.9 mm, in the data's own joint columns (m, rad)."""
    lines = [line for line in data.read_text().splitlines() if not line.startswith("#")]
    joints = lines[0].split(",")[:9]
    rows = [line.split(",")[:9] for line in lines[1:6]]
    rows.append(["NEAR", "0.3499", *rows[0][2:]])
    path.write_text("\n".join(",".join(r) for r in [joints, *rows]) + "\n")
    return path


@pytest.fixture(scope="module")
def tiago_compensated(tiago_calibration, tmp_path_factory) -> tuple[Path, Path, Path]:
    """(calibration.yaml, targets CSV, corrected CSV) of one compensate run on the TIAGo calibration."""
    _, data, out = tiago_calibration
    tmp_path = tmp_path_factory.mktemp("tiago-compensate")
    targets, corrected = _tiago_targets(data, tmp_path / "targets.csv"), tmp_path / "corrected.csv"
    assert (
        main(
            [
                "compensate",
                "--calibration",
                str(out / "calibration.yaml"),
                "--targets",
                str(targets),
                "-o",
                str(corrected),
            ]
        )
        == 0
    )
    return out / "calibration.yaml", targets, corrected


def _commands(targets: Path, corrected: Path) -> tuple[list[dict], np.ndarray, np.ndarray]:
    """The ok rows, their commands and their nominal targets, in the targets file's columns (m, rad)."""
    columns = targets.read_text().splitlines()[0].split(",")[1:]
    nominal = {line.split(",")[0]: [float(v) for v in line.split(",")[1:]] for line in targets.read_text().split()[1:]}
    ok = [r for r in csv.DictReader(corrected.open()) if r["status"] == "ok"]
    return ok, np.array([[float(r[c]) for c in columns] for r in ok]), np.array([nominal[r["pose"]] for r in ok])


def test_compensate_writes_the_targets_own_joint_columns_and_units(tiago_compensated) -> None:
    calibration_path, targets, corrected = tiago_compensated
    columns = targets.read_text().splitlines()[0].split(",")
    assert columns[1:3] == ["torso_lift_joint_m", "arm_1_joint_rad"]
    assert next(csv.reader(corrected.open()))[:10] == [*columns, "x_mm"]
    ok, q_cmd, q_nom = _commands(targets, corrected)
    assert [r["pose"] for r in ok] == ["2021-11-30-00", "2021-11-30-01", "2021-11-30-03", "2021-11-30-04"]
    calibration = load_calibration(calibration_path)
    reached = calibration.corrected_robot().flange_poses(q_cmd)[:, :3, 3]  # read as m and rad
    np.testing.assert_allclose(reached, calibration.nominal_robot().flange_poses(q_nom)[:, :3, 3], atol=1e-9)


def test_compensate_refuses_targets_and_commands_past_the_real_limits(tiago_compensated) -> None:
    _, targets, corrected = tiago_compensated
    status = {r["pose"]: r["status"] for r in csv.DictReader(corrected.open())}
    assert status["2021-11-30-02"].startswith("target outside joint limits: torso_lift_joint = 350.181 mm > 350.000 mm")
    # pose 00 at 349.9 mm: the correction lifts the torso past the real 350 mm limit (not the 351 mm read margin)
    near = re.fullmatch(r"outside joint limits: torso_lift_joint = (\d+\.\d{3}) mm > 350\.000 mm", status["NEAR"])
    assert near, status["NEAR"]
    _, q_cmd, q_nom = _commands(targets, corrected)
    lift_mm = (q_cmd[0, 0] - q_nom[0, 0]) * 1e3
    assert 1.0 < lift_mm < 50.0
    assert float(near.group(1)) == pytest.approx(349.9 + lift_mm, abs=0.05)


def test_compensate_bounds_a_prismatic_correction_in_mm(tiago_compensated, tmp_path) -> None:
    calibration, targets, corrected = tiago_compensated
    _, q_cmd, q_nom = _commands(targets, corrected)
    move_mm, arm_moves_deg = abs(q_cmd[0, 0] - q_nom[0, 0]) * 1e3, np.degrees(np.abs(q_cmd[0, 1:] - q_nom[0, 1:]))
    assert move_mm > 1.0 and arm_moves_deg.max() > 0.1
    tight = tmp_path / "tight.csv"
    # every torso here moves more than 1 mm: no row is ok
    assert (
        main(
            [
                "compensate",
                "--calibration",
                str(calibration),
                "--targets",
                str(targets),
                "-o",
                str(tight),
                "--max-correction-mm",
                "1",
                "--max-correction-deg",
                "90",
            ]
        )
        == 1
    )
    first = next(csv.DictReader(tight.open()))
    assert first["status"] == f"correction too large (max 1.000 mm): torso_lift_joint moves {move_mm:.3f} mm"
    # the angle bound is for the revolute joints only: the torso's metres are not compared with radians
    assert main(
        [
            "compensate",
            "--calibration",
            str(calibration),
            "--targets",
            str(targets),
            "-o",
            str(tight),
            "--max-correction-deg",
            "0.1",
        ]
    ) in (0, 1)
    first = next(csv.DictReader(tight.open()))
    moved = [f"arm_{j + 1}_joint moves {m:.3f} deg" for j, m in enumerate(arm_moves_deg) if m > 0.1]
    assert first["status"] == "correction too large (max 0.100 deg): " + ", ".join(moved)
