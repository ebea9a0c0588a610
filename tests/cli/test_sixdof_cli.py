"""A 6-DoF probe on the command line: simulate --sigma-deg, identify, validate (printed and JSON), the file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal import load_calibration, load_measurements, load_robot
from mdhcal.model.rotations import rpy_to_matrix

from ..helpers import run


@pytest.fixture(scope="module")
def six_dof(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("six") / "six.csv"
    code, out, _ = run(
        "simulate", "--poses", 25, "--split", "--frame", "tracker", "--sigma-deg", 0.002, "-o", path, "-q"
    )
    assert code == 0 and "6-DoF probe orientation, noise 0.002 deg" in out
    return path


@pytest.fixture(scope="module")
def calibrated(six_dof: Path, tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, printed, err = run("identify", "--data", six_dof, "--out", out, "-q", "--no-report")
    assert code == 0, err
    return out, printed


def test_simulate_writes_orientation_columns_that_read_back(six_dof: Path) -> None:
    header = next(line for line in six_dof.read_text().splitlines() if line.startswith("pose,"))
    assert header.endswith(",qw,qx,qy,qz,sigma_deg")
    data = load_measurements(six_dof, load_robot())
    assert data.oriented.all()
    np.testing.assert_allclose(data.orientation_sigma, np.radians(0.002))
    rotations = data.orientations
    np.testing.assert_allclose(
        np.einsum("mji,mjk->mik", rotations, rotations), np.tile(np.eye(3), (50, 1, 1)), atol=1e-12
    )


def test_identify_prints_the_orientation_fit_and_records_the_probe(calibrated) -> None:
    out, printed = calibrated
    line = next(line for line in printed.splitlines() if line.startswith("6-DoF probe: orientation RMSE"))
    before, after = (float(v) for v in line.split("poses ")[1].split(" deg")[0].split(" -> "))
    assert after < 2 * np.sqrt(3) * 0.002 < 0.05 < before  # deg: down to the noise (0.002 deg per axis)
    calibration = load_calibration(out / "calibration.yaml")
    assert "probe_rx" in calibration.parameters.names
    rpy = [float(v) for v in line.split("rpy (")[1].split(")")[0].split(", ")]
    np.testing.assert_allclose(calibration.probe_rotation, rpy_to_matrix(np.radians(rpy)), atol=1e-5)


def test_validate_scores_the_orientation_before_and_after(calibrated, six_dof: Path) -> None:
    out, _ = calibrated
    code, printed, err = run("validate", "--calibration", out / "calibration.yaml", "--data", six_dof)
    assert code == 0, err
    assert "6-DoF probe: orientation RMSE on the 25 oriented poses" in printed
    code, printed, _ = run("validate", "--calibration", out / "calibration.yaml", "--data", six_dof, "--json")
    orientation = json.loads(printed)["orientation"]
    assert orientation["n_poses"] == 25
    assert orientation["rmse_after_deg"] < 2 * np.sqrt(3) * 0.002 < orientation["rmse_before_deg"]


def test_simulate_refuses_orientations_of_a_bending_arm(tmp_path: Path) -> None:
    code, _, err = run("simulate", "--poses", 5, "--compliance", "--sigma-deg", 0.002, "-o", tmp_path / "x.csv")
    assert code == 2
    assert err.strip().splitlines() == [
        "mdhcal simulate: error: argument --sigma-deg: must be > 0, and the 6-DoF rotations are simulated for a "
        "rigid arm (no compliance, no scale)"
    ]


def test_identify_json_carries_the_orientation_figures(six_dof: Path, tmp_path: Path) -> None:
    code, printed, err = run("identify", "--data", six_dof, "--out", tmp_path / "c", "-q", "--no-report", "--json")
    assert code == 0, err
    orientation = json.loads(printed)["orientation"]
    calibration = load_calibration(tmp_path / "c" / "calibration.yaml")
    np.testing.assert_allclose(
        rpy_to_matrix(np.radians(orientation["probe_rpy_deg"])), calibration.probe_rotation, atol=1e-12
    )
    assert orientation["n_poses"] == 25 and 0.5 < orientation["sigma_ratio"] < 2.0  # 0.002 deg noise, stated
    assert orientation["rmse_after_deg"] < 2 * np.sqrt(3) * 0.002 < 0.05 < orientation["rmse_before_deg"]
