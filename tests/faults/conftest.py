"""Fixtures of the fault tests: a small simulated data set and its calibration, one of each per module."""

from __future__ import annotations

from pathlib import Path

import pytest

from ..helpers import run


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "data.csv"
    code, _, err = run("simulate", "--poses", 12, "--split", "--seed", 3, "-o", path, "-q")
    assert code == 0, err
    return path


@pytest.fixture(scope="module")
def calibrated(data: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, _, err = run("identify", "--data", data, "--out", out, "--no-report", "-q")
    assert code == 0, err
    return out
