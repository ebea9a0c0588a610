"""simulate --mass-factor/--scale-ppm, identify --gravity and the scale group, compensate, update: main(argv)."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from mdhcal.calibration.files import load_calibration

from ..helpers import run

MASSES = "1.3,0.7,1.3,0.7,1.3,0.7"


@pytest.fixture(scope="module")
def heavy(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("gravity") / "heavy.csv"
    code, out, _ = run(
        "simulate",
        "--poses",
        40,
        "--split",
        "--payloads",
        "0,210",
        "--compliance",
        "--mass-factor",
        MASSES,
        "--payload-com-mm",
        "50,-30,150",
        "--seed",
        5,
        "-o",
        path,
        "-q",
    )
    assert code == 0 and "true masses x 1.3, 0.7" in out
    assert "# true link masses: the model's times 1.3, 0.7, 1.3, 0.7, 1.3, 0.7" in path.read_text(encoding="utf-8")
    return path


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_identify_gravity_validates_at_the_noise_and_prints_the_payload_com(heavy, tmp_path) -> None:
    code, out, err = run("identify", "--data", heavy, "--out", tmp_path / "calib", "--gravity", "2,3", "--no-report")
    assert code == 0, err
    assert re.search(r"^g3_pm +\d", out, re.M) and re.search(r"^g2_pmz ", out, re.M)
    measured = float(re.search(r"validation RMSE: measured ([\d.]+) mm", out).group(1))
    assert measured < 0.03
    com = re.search(
        r"payload centre of mass, joints combined: \(([-\d.]+) ± ([\d.]+), ([-\d.]+) ± ([\d.]+), "
        r"([-\d.]+) ± ([\d.]+)\) mm",
        out,
    )
    values, stds = np.array(com.groups()[::2], dtype=float), np.array(com.groups()[1::2], dtype=float)
    assert np.all(np.abs(values - (50.0, -30.0, 150.0)) < 4 * stds)
    calibration = load_calibration(tmp_path / "calib" / "calibration.yaml")
    assert {p.group for p in calibration.parameters} >= {"kinematic", "gravity"}


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_compensate_and_update_take_a_gravity_calibration(heavy, tmp_path) -> None:
    assert run("identify", "--data", heavy, "--out", tmp_path / "calib", "--gravity", "2,3", "--no-report")[0] == 0
    targets = tmp_path / "targets.csv"
    rows = [
        r
        for r in csv.reader(line for line in heavy.read_text(encoding="utf-8").splitlines() if not line.startswith("#"))
    ]
    header = rows[0]
    keep = [header.index(c) for c in ("pose", "q1_deg", "q2_deg", "q3_deg", "q4_deg", "q5_deg", "q6_deg", "payload_kg")]
    targets.write_text("\n".join(",".join(r[k] for k in keep) for r in rows[:9]) + "\n", encoding="utf-8")
    code, out, err = run(
        "compensate",
        "--calibration",
        tmp_path / "calib" / "calibration.yaml",
        "--targets",
        targets,
        "-o",
        tmp_path / "commands.csv",
    )
    assert code == 0, err
    assert "joint deflection compensated (gravity of joints 2, 3) at payloads 0, 210 kg" in out
    code, out, err = run(
        "update",
        "--calibration",
        tmp_path / "calib" / "calibration.yaml",
        "--data",
        heavy,
        "--out",
        tmp_path / "updated",
    )
    assert code == 0, err


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
def test_scale_group_in_params(tmp_path) -> None:
    data = tmp_path / "scale.csv"
    code, out, _ = run("simulate", "--poses", 40, "--split", "--scale-ppm", "200,200,200", "-o", data, "-q")
    assert code == 0 and "joint scale errors 200, 200, 200 ppm" in out
    code, out, err = run(
        "identify", "--data", data, "--out", tmp_path / "calib", "--params", "kinematic,scale", "--no-report"
    )
    assert code == 0, err
    for j in (1, 2, 3):
        value = float(re.search(rf"^s{j} +([-\d.]+) +[\d.]+ +ppm", out, re.M).group(1))
        assert value == pytest.approx(200.0, rel=0.05)


@pytest.mark.parametrize(
    ("argv", "fragments"),
    [
        (("simulate", "--poses", 5, "--mass-factor", "1.3", "-o", "x.csv"), ("--mass-factor", "needs --compliance")),
        (("simulate", "--poses", 5, "--compliance", "--mass-factor", "1,2", "-o", "x.csv"), ("one factor or 6",)),
        (("simulate", "--poses", 5, "--scale-ppm", "1,2,3,4,5,6,7", "-o", "x.csv"), ("7 values", "6 joints")),
    ],
)
def test_bad_joint_effects_are_one_line_errors(tmp_path, argv, fragments, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run(*argv)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith("mdhcal simulate: error: argument ") and all(f in err for f in fragments), err
    assert not (tmp_path / "x.csv").exists()


def test_gravity_and_compliance_on_one_joint_is_refused(heavy, tmp_path) -> None:
    code, _, err = run("identify", "--data", heavy, "--out", tmp_path / "x", "--gravity", "2,3", "--compliance", "3")
    assert code == 2 and "joint 3 is also in --compliance" in err


def test_gravity_on_a_vertical_axis_is_refused(heavy, tmp_path) -> None:
    code, _, err = run("identify", "--data", heavy, "--out", tmp_path / "x", "--gravity", "1,2")
    assert code == 2 and "joint 1 carries no gravity torque" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow  # several seconds: the README's command leaves it to .ci/run's slow run
@pytest.mark.parametrize("params", ["kinematic", "kinematic,scale"])
def test_gravity_with_params_keeps_the_gravity_columns(heavy, tmp_path, params) -> None:
    """Issue 20 item 6: --params names the other columns; the --gravity joints' columns join them."""
    code, out, err = run(
        "identify", "--data", heavy, "--out", tmp_path / "g", "--gravity", "2,3", "--params", params, "--no-report"
    )
    assert code == 0, err
    assert "carries no gravity torque" not in err
    measured = float(re.search(r"validation RMSE: measured ([\d.]+) mm", out).group(1))
    assert measured < 0.03  # the deflection is modelled: 0.01 mm noise, not the sag of 210 kg
    chosen = load_calibration(tmp_path / "g" / "calibration.yaml").parameters
    code, _, err = run("identify", "--data", heavy, "--out", tmp_path / "d", "--gravity", "2,3", "--no-report", "-q")
    assert code == 0, err
    default = load_calibration(tmp_path / "d" / "calibration.yaml").parameters
    gravity = [p.name for p in default if p.group == "gravity"]
    assert gravity and [p.name for p in chosen if p.group == "gravity"] == gravity
    assert {p.group for p in chosen} == ({"kinematic", "gravity"} | ({"scale"} if "scale" in params else set()))
