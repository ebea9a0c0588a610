"""``mdhcal validate --register-poses K | --register-ids | --register FILE``: a new set-up (issue 23).

A calibration from one simulated session; a later session through a tracker 600 mm and 30 deg away
with the probe remounted. The scored numbers are checked against the simulator's truth (the moved
offset it wrote) and against the JSON's own pose lists.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_default_table
from mdhcal.measurements import load_measurements, save_measurements

from ..helpers import one_error_line, run

MOVED_OFFSET_MM = (64.0, 36.0, 105.0)


@pytest.fixture(scope="module")
def setup(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("setup")
    first, later = folder / "first.csv", folder / "later.csv"
    assert run("simulate", "--poses", 40, "--frame", "tracker", "--seed", 1, "-o", first)[0] == 0
    code, _, err = run(
        "simulate",
        "--poses",
        40,
        "--frame",
        "tracker",
        "--seed",
        2,
        "--tracker-mm",
        "-3300,1750,700",
        "--tracker-yaw-deg",
        160,
        "--target-offset-mm",
        ",".join(map(str, MOVED_OFFSET_MM)),
        "-o",
        later,
    )
    assert code == 0, err
    code, _, err = run("identify", "--data", first, "--out", folder / "cal", "--no-report", "-q")
    assert code == 0, err
    return folder / "cal" / "calibration.yaml", later


def test_register_poses_prints_what_was_registered_and_scores_the_rest(setup) -> None:
    calibration, later = setup
    code, stdout, err = run("validate", "--calibration", calibration, "--data", later, "--register-poses", 10)
    assert code == 0, err
    assert "registered on 10 poses" in stdout and "calibration frozen" in stdout
    assert "held (the calibration): kinematic: 25" in stdout
    assert "Errors on the 30 poses of later.csv, through the session's own registration on 10 others" in stdout
    offset = [line for line in stdout.splitlines() if line.strip().startswith("target1 offset_mm")][0]
    values = [float(part.split("+-")[0]) for part in offset.split("offset_mm")[1].split(",")]
    np.testing.assert_allclose(values, MOVED_OFFSET_MM, atol=0.3)  # the calibration's flange is the truth's, nearly


def test_register_poses_json_records_the_registration(setup) -> None:
    calibration, later = setup
    code, stdout, err = run("validate", "--calibration", calibration, "--data", later, "--register-poses", 10, "--json")
    assert code == 0, err
    payload = json.loads(stdout)
    registration = payload["registration"]
    ids = set(load_measurements(later, load_default_table()).pose_ids)
    assert payload["n_poses"] == 30 and registration["n_poses"] == 10 and set(registration["poses"]) <= ids
    assert registration["frame"] == "tracker" and registration["held"] == [] and registration["notes"] == []
    assert payload["after"]["rmse_mm"] < 0.04 < 1.0 < payload["before"]["rmse_mm"]
    assert all(s < 0.05 for s in registration["tracker_to_base"]["xyz_std_mm"])


def test_register_ids_and_register_file_give_the_same_registration(setup, tmp_path: Path) -> None:
    calibration, later = setup
    data = load_measurements(later, load_default_table())
    ids = list(data.pose_ids[:8])
    subset = tmp_path / "registering.csv"
    save_measurements(data.subset(np.arange(8)), subset)
    outputs = []
    for flags in (("--register-ids", ",".join(ids)), ("--register", subset)):
        code, stdout, err = run("validate", "--calibration", calibration, "--data", later, *flags, "--json")
        assert code == 0, err
        outputs.append(json.loads(stdout))
    assert outputs[0]["registration"]["poses"] == ids == outputs[1]["registration"]["poses"]
    assert outputs[0]["n_poses"] == outputs[1]["n_poses"] == 32
    assert outputs[0]["after"]["rmse_mm"] == pytest.approx(outputs[1]["after"]["rmse_mm"], rel=1e-9)


def test_validate_without_registration_says_the_way_out(setup) -> None:
    calibration, later = setup
    code, stdout, err = run("validate", "--calibration", calibration, "--data", later)
    assert code == 0 and "registered on" not in stdout
    assert "if the tracker or the probe moved since the calibration session, --register-poses K" in err
    code, _, err = run("validate", "--calibration", calibration, "--data", later, "--register-poses", 10)
    assert code == 0 and "--register-poses" not in err


def test_register_refusals_are_one_line(setup) -> None:
    calibration, later = setup
    code, _, err = run("validate", "--calibration", calibration, "--data", later, "--register-ids", "P001,nope")
    assert code == 1
    one_error_line(err, "later.csv", "no pose 'nope'")
    code, _, err = run(
        "validate", "--calibration", calibration, "--data", later, "--register-poses", 5, "--register-ids", "P001"
    )
    assert code == 2 and "not allowed with argument" in err
