"""Fixtures of the fault tests: a small simulated data set and its calibration, one of each per module.

Both are made once per session and copied into each module's own folder (a file and a folder copied take
milliseconds; ``simulate`` and ``identify`` took about 0.3 s a module): a module that edits its copy
leaves the others' alone.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from ..helpers import run


@pytest.fixture(scope="session")
def _session_data(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "data.csv"
    code, _, err = run("simulate", "--poses", 12, "--split", "--seed", 3, "-o", path, "-q")
    assert code == 0, err
    return path


@pytest.fixture(scope="session")
def _session_calibrated(_session_data: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("calib") / "calib"
    code, _, err = run("identify", "--data", _session_data, "--out", out, "--no-report", "-q")
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def data(_session_data: Path, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sim") / "data.csv"
    shutil.copy2(_session_data, path)
    return path


@pytest.fixture(scope="module")
def calibrated(_session_calibrated: Path, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("calib") / "calib"
    shutil.copytree(_session_calibrated, out)
    return out
