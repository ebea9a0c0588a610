"""Issue 22's thermal acceptance, fast part: identified at 18-24 deg C, validated at 32 deg C, through the CLI.

The lengths expand at a hidden 8..15 ppm/K, the joint offsets drift at up to +-20 urad/K
(``mdhcal simulate --thermal-ppm-k 8,15 --thermal-urad-k 20``); sigma 0.01 mm, the shipped arm.
The 10-seed ``--select cv`` count is scripts/bench_thermal.py (it takes minutes).
"""

from __future__ import annotations

import json
import re

import pytest

from tests.helpers import run

SIMULATE = ("--temp-range-c", "18,24", "--validation-temp-c", "32", "--thermal-ppm-k", "8,15", "--thermal-urad-k", "20")


def _rmse_mm(text: str) -> float:
    return float(re.search(r"Comprehensive RMSE +[0-9.]+ +([0-9.]+)", text).group(1))


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    folder = tmp_path_factory.mktemp("thermal")
    data = folder / "data.csv"
    code, out, err = run("simulate", "--poses", 250, "--split", "--seed", 5, *SIMULATE, "-o", data)
    assert code == 0, err
    for name, params in (("thermal", "kinematic,thermal"), ("geometric", "kinematic")):
        code, printed, err = run(
            "identify", "--data", data, "--params", params, "--out", folder / name, "-q", "--no-report", "--json"
        )
        assert code == 0, err
        (folder / f"{name}.json").write_text(printed)
    return folder, out


def test_simulate_writes_the_temperatures_and_the_truth(cell):
    folder, out = cell
    text = (folder / "data.csv").read_text()
    assert "temperatures 18..24 deg C (validation at 32 deg C)" in out
    assert "# true thermal drift (ppm/K for lengths, urad/K for joint offsets): thermal_theta1 = " in text
    header = next(line for line in text.splitlines() if line.startswith("pose,"))
    assert header.endswith(",temp_c,sigma_mm")
    rows = [line.split(",") for line in text.splitlines() if line.startswith("V")]
    assert {row[header.split(",").index("temp_c")] for row in rows} == {"32.0"}


def test_with_thermal_the_32_c_poses_are_within_0_03_mm_without_it_the_error_is_printed(cell):
    folder, _ = cell
    code, out, err = run(
        "validate", "--calibration", folder / "thermal" / "calibration.yaml", "--data", folder / "data.csv"
    )
    assert code == 0, err
    with_thermal = _rmse_mm(out)
    code, out, err = run(
        "validate", "--calibration", folder / "geometric" / "calibration.yaml", "--data", folder / "data.csv"
    )
    assert code == 0, err
    without = _rmse_mm(out)
    print(f"validation at 32 deg C, comprehensive RMSE: with thermal {with_thermal} mm, without {without} mm")
    assert with_thermal < 0.03 < without
    text = (folder / "thermal" / "calibration.yaml").read_text()
    assert "thermal: {reference_temperature_c: " in text


def test_rows_without_temperature_are_predicted_at_the_reference_with_a_note(cell):
    folder, _ = cell
    lines = (folder / "data.csv").read_text().splitlines()
    header = lines[[k for k, line in enumerate(lines) if line.startswith("pose,")][0]].split(",")
    column = header.index("temp_c")
    stripped = [
        ",".join(c for k, c in enumerate(line.split(",")) if k != column) if not line.startswith("#") else line
        for line in lines
    ]
    (folder / "no_temperature.csv").write_text("\n".join(stripped) + "\n")
    code, _, err = run(
        "validate", "--calibration", folder / "thermal" / "calibration.yaml", "--data", folder / "no_temperature.csv"
    )
    assert code == 0
    assert "carry no temperature" in err and "reference temperature" in err


def test_export_urdf_at_a_stated_temperature(cell):
    folder, _ = cell
    code, out, err = run(
        "export-urdf",
        "--calibration",
        folder / "thermal" / "calibration.yaml",
        "--temp-c",
        32,
        "-o",
        folder / "r32.urdf",
    )
    assert code == 0, err
    assert "at 32 deg C: the thermal drift folded into the geometry" in out
    assert (folder / "r32.urdf").read_text() != (folder / "thermal" / "corrected.urdf").read_text()
    code, _, err = run(
        "export-urdf",
        "--calibration",
        folder / "geometric" / "calibration.yaml",
        "--temp-c",
        32,
        "-o",
        folder / "g.urdf",
    )
    assert code == 2 and "argument --temp-c: the calibration has no thermal parameters" in err
    code, _, err = run("simulate", "--poses", 5, "--thermal-ppm-k", "8,15", "-o", folder / "x.csv")
    assert code == 2 and "argument --thermal-ppm-k: needs --temp-range-c" in err
    code, _, err = run("simulate", "--poses", 5, "--temp-range-c", "18,400", "-o", folder / "x.csv")
    assert code == 2 and "400 deg C is outside -50..100 deg C" in err


def test_identify_json_carries_the_reference_temperature(cell):
    from mdhcal import load_calibration

    folder, _ = cell
    reference = load_calibration(folder / "thermal" / "calibration.yaml").reference_temperature_c
    payload = json.loads((folder / "thermal.json").read_text())
    assert payload["thermal"] == {"reference_temperature_c": pytest.approx(reference, abs=1e-12)}
    assert 18.0 < reference < 24.0  # the mean of the identification rows' temperatures
    assert json.loads((folder / "geometric.json").read_text())["thermal"] is None
