"""validate of points in another unit: identify refuses them (ImpossibleData), validate scored them, a
'Comprehensive RMSE' of 2538189 mm with exit 0 on the command line and a Validation in Python."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import mdhcal
from mdhcal.exceptions import ImpossibleData

from ..helpers import run


def _scaled(data: Path, out: Path, factor: float) -> Path:
    """``data`` with every x, y, z cell times ``factor`` (the x_mm columns hold micrometres for 1000)."""
    lines = data.read_text(encoding="utf-8").splitlines()
    header = next(line for line in lines if not line.startswith("#")).split(",")
    columns = [k for k, name in enumerate(header) if name[:1] in "xyz" and name.endswith("_mm")]
    assert len(columns) == 3
    rows = []
    for line in lines:
        cells = line.split(",")
        if not line.startswith("#") and cells != header:
            for k in columns:
                cells[k] = repr(float(cells[k]) * factor)
        rows.append(",".join(cells))
    out.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return out


@pytest.mark.parametrize("factor", [1000.0, 0.001])
def test_validate_refuses_points_in_another_unit(factor: float, data: Path, calibrated: Path, tmp_path: Path) -> None:
    wrong = _scaled(data, tmp_path / "wrong.csv", factor)
    code, out, err = run("validate", "--calibration", calibrated / "calibration.yaml", "--data", wrong)
    assert code == 1 and out == ""
    assert err.startswith(f"mdhcal: error: {wrong}: the measured points") and err.count("\n") == 1
    assert "another unit" in err or "read as" in err
    robot = mdhcal.load_robot()
    calibration = mdhcal.load_calibration(calibrated / "calibration.yaml")
    measured = mdhcal.load_measurements(data, robot)
    in_mm = dataclasses.replace(measured, points=np.asarray(measured.points) * factor)
    with pytest.raises(ImpossibleData, match="the measured points"):
        mdhcal.validate(calibration, in_mm)
    with pytest.raises(ImpossibleData, match="the measured points"):
        mdhcal.validate(calibration, in_mm, urdf=calibrated / "corrected.urdf")
    assert mdhcal.validate(calibration, measured).after.total.rmse < 1e-4  # the same data in metres: scored
