"""The JSON contract of ``identify --json``: the result in mm and deg, as the calibration file of the same run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mdhcal.calibration.files import load_calibration

from ..helpers import run

KEYS = (
    "method parameters identified held unidentifiable unidentifiable_directions individually_identifiable rank "
    "n_parameters condition_number iterations start_stride converged stop_reason variance_factor sigma_ratio noise_scale history "
    "target_offsets_mm "
    "frame base_transform loss outliers outlier_level warnings problems n_poses before after orientation thermal"
).split()


@pytest.fixture(scope="module")
def tracker_run(tmp_path_factory) -> tuple[dict, Path]:
    """identify --json on 20 + 20 tracker-frame poses with 2 spheres: (the JSON, the calibration file)."""
    folder = tmp_path_factory.mktemp("json")
    data = folder / "cell.csv"
    code, _, err = run(
        "simulate", "--poses", 20, "--split", "--frame", "tracker", "--spheres", 2, "--seed", 5, "-o", data
    )
    assert code == 0, err
    code, out, err = run("identify", "--data", data, "--out", folder / "calib", "--json", "--no-report", "-q")
    assert code == 0, err
    return json.loads(out), folder / "calib" / "calibration.yaml"


def test_the_keys_come_in_the_contract_order(tracker_run) -> None:
    payload, _ = tracker_run
    assert list(payload)[: len(KEYS)] == KEYS
    assert list(payload)[len(KEYS) :] == ["validation", "data", "outputs"]  # added by the command
    assert payload["orientation"] is None and payload["thermal"] is None  # points only, no thermal group
    assert set(payload["parameters"]) == set(payload["identified"])
    assert len(payload["history"]) == payload["iterations"] + 1
    for stage in ("before", "after"):
        assert set(payload[stage]) == {"mean_mm", "max_mm", "rmse_mm", "x", "y", "z"}
        assert set(payload[stage]["x"]) == {"mean_mm", "max_mm", "rmse_mm"}


def test_the_numbers_are_the_calibration_files_in_mm_and_deg(tracker_run) -> None:
    payload, path = tracker_run
    calibration = load_calibration(path)
    for p, value, std in zip(calibration.parameters, calibration.values, calibration.std, strict=True):
        if p.name not in payload["identified"]:
            continue
        entry = payload["parameters"][p.name]
        factor = {"m": 1e3, "rad": np.degrees(1.0)}[p.unit]
        assert entry["unit"] == {"m": "mm", "rad": "deg"}[p.unit]
        assert entry["value"] == pytest.approx(value * factor, rel=1e-9, abs=1e-12)
        assert entry["std"] == pytest.approx(std * factor, rel=1e-9, abs=1e-12)
    registration = calibration.registration
    transform = payload["base_transform"]
    np.testing.assert_allclose(transform["xyz_mm"], registration.xyz * 1e3, rtol=1e-9)
    np.testing.assert_allclose(transform["rpy_deg"], np.degrees(registration.rpy), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(transform["xyz_std_mm"], registration.xyz_std * 1e3, rtol=1e-9)
    np.testing.assert_allclose(transform["rpy_std_deg"], np.degrees(registration.rpy_std), rtol=1e-9)
    assert transform["maps"] == "tracker coordinates to base coordinates: p_base = R p_tracker + t"
    for sphere, row in zip(payload["target_offsets_mm"], calibration.target_offsets, strict=True):
        np.testing.assert_allclose(sphere["xyz_mm"], row * 1e3, rtol=1e-9)
    assert payload["after"]["rmse_mm"] == pytest.approx(calibration.identification.after.total.rmse * 1e3, rel=1e-9)
    assert payload["rank"] == calibration.identification.rank and payload["frame"] == calibration.frame == "tracker"
